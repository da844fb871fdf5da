#!/bin/sh
# test-metrics.sh -- GET /metrics passes `promtool check metrics` (Debian's
# prometheus package) while idle and while a campaign records, and carries
# each family the issue names: trials by method and status, samples,
# samples recorded and lost, the current force, the phase, HTTP requests.
# DDS domain 46, port 18146.
# resources: dds 46; http 18146
set -eu
. "$(dirname "$0")/api/daemon.sh"

command -v promtool >/dev/null || api_fail "promtool is not installed (.ci/install-deps: prometheus)"
api_start 18146 46
M="$API_DIR/metrics.txt"

check() {	# $1: what
	curl -fs "$API_URL/metrics" > "$M" || api_fail "$1: GET /metrics"
	promtool check metrics < "$M" || api_fail "$1: promtool check metrics"
	for f in probed_trials probed_samples probed_force_samples_recorded_total \
	    probed_force_samples_lost probed_force_newtons probed_phase \
	    probed_state probed_http_requests_total; do
		grep -q "^# TYPE $f " "$M" || api_fail "$1: no $f"
	done
}

check idle
grep -q '^probed_trials{method="direct",status="completed"} 2$' "$M" ||
	api_fail "trials by method and status"
grep -q '^probed_phase{rig="[^"]*",phase="idle"} 1$' "$M" || api_fail "idle phase"
grep -q '^probed_force_samples_lost 0$' "$M" || api_fail "samples lost"

AUTH="Authorization: Bearer $(cat "$API_TOKEN_FILE")"
id=$(curl -fs -H "$AUTH" -H 'Content-Type: application/json' -X POST \
    -d '{"name":"metrics","repeats":1,"hold_s":1200,"depth_mm":10}' \
    "$API_URL/campaigns" | sed 's/.*"id":\([0-9]*\).*/\1/')
[ -n "$id" ] || api_fail "submit"
wait_up "$API_URL/status" '"state":"running"' 60 "the campaign did not start"
# running, and a trial under way: its phase is no longer idle (the trial
# row exists a moment after the campaign starts)
wait_up "$API_URL/metrics" '^probed_phase{rig="[^"]*",phase="idle"} 0$' 60 \
    "no trial under way"
check running
grep -q '^probed_state{rig="[^"]*",state="running"} 1$' "$M" || api_fail "running state"
grep -q '^probed_phase{rig="[^"]*",phase="idle"} 0$' "$M" || api_fail "a phase while running"
grep -Eq '^probed_http_requests_total\{route="POST /campaigns",code="201"\} 1$' "$M" ||
	api_fail "HTTP requests by route and code"
curl -fs -H "$AUTH" -X POST "$API_URL/campaigns/$id/abort" > /dev/null || api_fail "abort"
echo "ok"
