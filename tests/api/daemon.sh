# daemon.sh -- sourced by the HTTP test scripts (tests/test-api.sh,
# test-metrics.sh, test-summary.sh, test-page.sh): start a real
# build/probed --sim on a scratch database filled by a short campaign, stop
# it on exit, and install the Node packages of tests/api when needed.
#
#   api_start PORT DOMAIN [CAMPAIGN_JSON]   sets API_URL, API_DIR, API_TOKEN_FILE
#   api_npm                                 npm ci in tests/api if needed
#   wait_up URL PATTERN SECONDS WHAT        until URL's body matches PATTERN
#
# Expects BUILD (the build directory) and TEST_TMP (a scratch directory) as
# tests/run-tests sets them; defaults otherwise.

BUILD=$(cd "${BUILD:-build}" && pwd)
API_TOP=$(cd "$(dirname "$0")/.." && pwd)
API_DIR=${TEST_TMP:-$(mktemp -d "${TMPDIR:-/tmp}/probed-api.XXXXXX")}
API_PIDS=
API_SHORT='{"name":"api test","repeats":2,"hold_s":2,"depth_mm":10}'

api_fail() { echo "FAIL: $*"; exit 1; }

# wait_up URL PATTERN SECONDS WHAT: until URL's body matches PATTERN
# (polled 0.1 s apart), failing with WHAT after SECONDS.
wait_up() {
	_end=$(( $(date +%s) + $3 ))
	while ! curl -fs "$1" 2>/dev/null | grep -q "$2"; do
		[ "$(date +%s)" -gt $_end ] && api_fail "$4 (in $3 s)"
		sleep 0.1
	done
}

api_cleanup() {
	rc=$?
	for p in $API_PIDS; do
		{ kill "$p" && wait "$p"; } 2>/dev/null || true
	done
	API_PIDS=
	exit $rc	# the script's status, not the daemon's
}
trap api_cleanup EXIT
trap 'exit 1' INT TERM

api_start() {	# $1 port, $2 DDS domain, $3 campaign document (optional)
	API_URL="http://127.0.0.1:$1"
	API_TOKEN_FILE="$API_DIR/token"
	printf '%s\n' "${3:-$API_SHORT}" > "$API_DIR/campaign.json"
	"$BUILD/probed" --sim --once --campaign "$API_DIR/campaign.json" \
	    --db "$API_DIR/p.db" --http 127.0.0.1:0 --domain "$2" \
	    --token-file "$API_TOKEN_FILE" > "$API_DIR/populate.log" 2>&1 ||
		api_fail "populating the database (see $API_DIR/populate.log)"
	"$BUILD/probed" --sim --db "$API_DIR/p.db" --http "127.0.0.1:$1" \
	    --domain "$2" --token-file "$API_TOKEN_FILE" \
	    > "$API_DIR/probed.log" 2>&1 &
	API_PIDS="$API_PIDS $!"
	# 60 s: a busy machine, a sanitizer build
	wait_up "$API_URL/status" '"idle"' 60 \
	    "the daemon did not come up (see $API_DIR/probed.log)"
}

api_npm() {
	command -v node >/dev/null || api_fail "node is not installed (.ci/install-deps)"
	command -v npm >/dev/null || api_fail "npm is not installed"
	d="$API_TOP/tests/api"
	# one at a time: test programs that run side by side (run-tests -j)
	# would each install, and read the others' half-installed tree
	exec 9>"$d/.npm.lock"
	flock 9 || api_fail "flock $d/.npm.lock"
	if [ ! -d "$d/node_modules" ] || [ "$d/package-lock.json" -nt "$d/node_modules" ]; then
		(cd "$d" && npm ci --no-audit --no-fund --loglevel=error) ||
			api_fail "npm ci in tests/api"
		touch "$d/node_modules"
	fi
	exec 9>&-
}
