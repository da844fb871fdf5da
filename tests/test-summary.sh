#!/bin/sh
# test-summary.sh -- the summary of the default campaign (the paper's 18
# trials, "{}") agrees with an independent computation from the exported
# CSVs (tests/api/summary_check.py: peak force, work = sum F dx from the
# force and segment exports, X at [5,3]).  DDS domain 47, port 18147.
# resources: dds 47; http 18147
set -eu
. "$(dirname "$0")/api/daemon.sh"

command -v python3 >/dev/null || api_fail "python3 is not installed"
api_start 18147 47 '{}'
python3 "$API_TOP/tests/api/summary_check.py" "$API_URL" 1 ||
	api_fail "the summary disagrees with the CSV exports"
echo "ok"
