# lib.sh -- shell helpers for the test scripts (sourced, not run): start and
# stop real probesim and probed processes on loopback, query the database,
# call the HTTP API with the bearer token.
BUILD=${BUILD:-build}
T=${TEST_TMP:-$(mktemp -d)}
pids=

fail() { echo "FAIL: $*"; for f in "$T"/*.log; do [ -f "$f" ] &&
	{ echo "--- $f"; tail -n 15 "$f"; }; done; exit 1; }
cleanup() { for p in $pids; do kill -9 "$p" 2>/dev/null || true; done; }
trap cleanup EXIT

q() { sqlite3 -batch -noheader "$DB" "$1"; }

# start_sim NAME ARGS...: a probesim in the background; its pid in $NAME.
start_sim() {
	_n=$1; shift
	"$BUILD/probesim" --domain "$DOMAIN" "$@" >>"$T/probesim.log" 2>&1 &
	eval "$_n=$!"; pids="$pids $!"
}

# start_daemon ARGS...: probed on $DB, $PORT, $DOMAIN; pid in $DAEMON.
start_daemon() {
	"$BUILD/probed" --domain "$DOMAIN" --db "$DB" \
	    --http "127.0.0.1:$PORT" --rig-timeout 20 "$@" \
	    >>"$T/probed.out" 2>>"$T/probed.log" &
	DAEMON=$!; pids="$pids $DAEMON"
	_i=0
	until curl -s -o /dev/null "http://127.0.0.1:$PORT/status"; do
		_i=$((_i + 1)); [ $_i -gt 200 ] && fail "probed did not start"
		kill -0 "$DAEMON" 2>/dev/null || fail "probed exited"
		sleep 0.05
	done
	TOKEN=$(cat "$(dirname "$DB")/probed.token")
}

# api METHOD PATH [BODY]: prints the body, sets $CODE.
api() {
	_out=$(curl -s -w '\n%{http_code}' -X "$1" -H "X-Operator: tests" \
	    -H "Authorization: Bearer $TOKEN" -H 'Content-Type: application/json' \
	    ${3:+--data "$3"} "http://127.0.0.1:$PORT$2")
	CODE=$(printf '%s\n' "$_out" | tail -n 1)
	printf '%s\n' "$_out" | sed '$d'
}

status() { curl -s "http://127.0.0.1:$PORT/status"; }

# wait_for SECONDS SQL [VALUE]: until the query prints VALUE (default 1).
wait_for() {
	_end=$(( $(date +%s) + $1 ))
	while [ "$(q "$2" 2>/dev/null)" != "${3:-1}" ]; do
		[ "$(date +%s)" -gt $_end ] && fail "timed out waiting for: $2 = ${3:-1} (got $(q "$2" 2>/dev/null))"
		sleep 0.05
	done
}

# wait_status SECONDS PATTERN: until /status matches the grep pattern.
wait_status() {
	_end=$(( $(date +%s) + $1 ))
	until status | grep -q "$2"; do
		[ "$(date +%s)" -gt $_end ] && fail "timed out waiting for /status ~ $2 ($(status))"
		sleep 0.05
	done
}
