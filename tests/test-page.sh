#!/bin/sh
# test-page.sh -- the monitoring page in headless Chromium against a real
# daemon (tests/api/page.mjs, playwright-core driving /usr/bin/chromium):
# the finished campaign's plots and summary have data, and the live force
# plot fills from GET /events while a campaign runs.  DDS domain 48, port
# 18148.  PAGE_SHOT=file.png keeps a screenshot.
set -eu
. "$(dirname "$0")/api/daemon.sh"

command -v chromium >/dev/null || api_fail "chromium is not installed (.ci/install-deps)"
api_npm
api_start 18148 48
cd "$API_TOP/tests/api"
# shellcheck disable=SC2086
node page.mjs --url "$API_URL" --token-file "$API_TOKEN_FILE" \
    ${PAGE_SHOT:+--shot "$PAGE_SHOT"} || api_fail "the page"
echo "ok"
