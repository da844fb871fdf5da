#!/bin/sh
# test-api.sh -- the OpenAPI document against a real validator and a real
# daemon: `redocly lint` (tests/api's own @redocly/cli, from npm ci), then
# tests/api/check.mjs sends every request of the API (reads, the bad-input
# table, control) and checks each answer's status, Content-Type and JSON
# body against daemon/http/openapi.json with ajv.  DDS domain 45, port 18145.
# resources: dds 45; http 18145
set -eu
. "$(dirname "$0")/api/daemon.sh"

api_npm
cd "$API_TOP/tests/api"
npx --no-install redocly lint --format=stylish ../../daemon/http/openapi.json ||
	api_fail "redocly lint"
# what the daemon serves is the file that was linted
api_start 18145 45
curl -fs "$API_URL/openapi.json" | cmp -s - ../../daemon/http/openapi.json ||
	api_fail "GET /openapi.json differs from daemon/http/openapi.json (rebuild)"
node check.mjs --url "$API_URL" --token-file "$API_TOKEN_FILE" ||
	api_fail "answers that do not match the document"
echo "ok"
