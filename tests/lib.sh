# lib.sh -- shell helpers for the test scripts (sourced, not run): start and
# stop real probesim and probed processes on loopback, query the database,
# call the HTTP API with the bearer token.
BUILD=${BUILD:-build}
T=${TEST_TMP:-$(mktemp -d)}
pids=
# Seconds between two looks in every wait.  Each look starts processes
# (curl 20 ms of CPU, sqlite3 8 ms): at 20 looks a second a waiting script
# took half a core from the rigs and daemons of the tests beside it.
POLL=0.2

fail() { echo "FAIL: $*"; for f in "$T"/*.log; do [ -f "$f" ] &&
	{ echo "--- $f"; tail -n 15 "$f"; }; done; exit 1; }
# mine PID: PID is still a child of this script.  Tests run side by side
# and the machine's pids wrap (pid_max 32768) within a suite: a pid of ours
# that ended long ago may be another test's rig by now.
mine() {
	[ -r "/proc/$1/stat" ] &&
	    [ "$(sed 's/.*) //' "/proc/$1/stat" | cut -d' ' -f2)" = "$$" ]
}
cleanup() { for p in $pids; do mine "$p" && kill -9 "$p" 2>/dev/null || true; done; }
trap cleanup EXIT

q() { sqlite3 -batch -noheader "$DB" "$1"; }

# start_sim NAME ARGS...: a probesim in the background; its pid in $NAME.
start_sim() {
	_n=$1; shift
	"$BUILD/probesim" --domain "$DOMAIN" "$@" >>"$T/probesim.log" 2>&1 &
	eval "$_n=$!"; pids="$pids $!"
}

# running PID: the process exists and has not exited (a zombie has).
running() {
	[ -r "/proc/$1/stat" ] && [ "$(sed 's/.*) //' "/proc/$1/stat" | cut -c1)" != Z ]
}

# start_daemon ARGS...: probed on $DB, $PORT, $DOMAIN; pid in $DAEMON.
start_daemon() {
	"$BUILD/probed" --domain "$DOMAIN" --db "$DB" \
	    --http "127.0.0.1:$PORT" --rig-timeout 20 "$@" \
	    >>"$T/probed.out" 2>>"$T/probed.log" &
	DAEMON=$!; pids="$pids $DAEMON"
	_end=$(( $(date +%s) + 60 ))	# a busy machine: see run-tests --burn
	until curl -s -o /dev/null "http://127.0.0.1:$PORT/status"; do
		[ "$(date +%s)" -gt $_end ] && fail "probed did not start in 60 s"
		running "$DAEMON" || fail "probed exited"
		sleep 0.1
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
		sleep $POLL
	done
}

# wait_status SECONDS TEXT: until /status contains TEXT (a fixed string).
wait_status() {
	_end=$(( $(date +%s) + $1 ))
	until case "$(status)" in *"$2"*) true ;; *) false ;; esac; do
		[ "$(date +%s)" -gt $_end ] && fail "timed out waiting for /status ~ $2 ($(status))"
		sleep $POLL
	done
}

# start_daemon_any ARGS...: as start_daemon, but on a port the kernel picks
# (no clash with a test running beside this one); sets $PORT and $DAEMON.
start_daemon_any() {
	_l=$(cat "$T/probed.log" 2>/dev/null | wc -l)
	"$BUILD/probed" --domain "$DOMAIN" --db "$DB" \
	    --http 127.0.0.1:0 --rig-timeout 60 "$@" \
	    >>"$T/probed.out" 2>>"$T/probed.log" &
	DAEMON=$!; pids="$pids $DAEMON"
	_end=$(( $(date +%s) + 60 ))
	PORT=
	while [ -z "$PORT" ]; do
		[ "$(date +%s)" -gt $_end ] && fail "probed did not start in 60 s"
		running "$DAEMON" || fail "probed exited"
		PORT=$(tail -n +$((_l + 1)) "$T/probed.log" | sed -n \
		    's|.*serving http://127.0.0.1:\([0-9]*\)/.*|\1|p' | head -n 1)
		[ -n "$PORT" ] || sleep 0.1
	done
	TOKEN=$(cat "$(dirname "$DB")/probed.token")
}

# exits_with CODE SECONDS PID: wait for PID (a child) and check its exit code.
exits_with() {
	_end=$(( $(date +%s) + $2 ))
	while running "$3"; do
		[ "$(date +%s)" -gt $_end ] && fail "pid $3 still running after $2 s"
		sleep 0.1
	done
	_rc=0; wait "$3" || _rc=$?
	[ "$_rc" = "$1" ] || fail "pid $3 exited $_rc, want $1"
}

# resume_lapse [ID]: campaign ID (default the newest) paused because its
# rig fell silent or its liveliness lapsed is resumed, said, and 0 returned;
# otherwise 1.  Both are real-time rules (250 ms of wall time): right
# against a real rig, and a loaded test host can trip them in a sanitizer
# build.  The daemon did what it must (the trial faulted, the probe came
# out, the campaign paused); for a test about something else the faulted
# trial is run again.  More than three in one script is not load: it fails.
# LAPSE is the SQL for a campaign's or trial's reason being such a lapse.
lapses=0
LAPSE="(reason LIKE 'rig silent%' OR reason LIKE 'rig lost%')"
resume_lapse() {
	_lc=${1:-$(q "SELECT max(id) FROM campaigns")}
	_why=$(q "SELECT reason FROM campaigns WHERE id = ${_lc:-0} AND
	    status = 'paused' AND $LAPSE")
	[ -n "$_why" ] || return 1
	api POST "/campaigns/$_lc/resume" >"$T/resume.out"
	[ "$CODE" = 200 ] || return 1
	lapses=$((lapses + 1))
	[ $lapses -le 3 ] || fail "$lapses lapses of the rig: more than load ($_why)"
	echo "   (campaign $_lc paused on a loaded host, \"$_why\": resumed)"
}

# completes SECONDS [ID]: until campaign ID (default the newest) is
# completed, resuming a pause for a lapse on a loaded host (resume_lapse);
# a campaign split over rigs: of a share, one that waits paused on its rig
# because no other rig was clear to take it over (daemon/lab.c (4)).
completes() {
	_cc=${2:-$(q "SELECT max(id) FROM campaigns")}
	_end=$(( $(date +%s) + $1 ))
	until [ "$(q "SELECT status FROM campaigns WHERE id = $_cc")" = completed ]; do
		[ "$(date +%s)" -gt $_end ] && fail "campaign $_cc not completed in $1 s: \
$(q "SELECT status || ': ' || coalesce(reason, '') FROM campaigns WHERE id = $_cc")"
		resume_lapse "$_cc" || resume_lapse "$(q "SELECT coalesce(min(id), 0)
		    FROM campaigns WHERE parent_id = $_cc AND status = 'paused' AND
		    $LAPSE")" || sleep $POLL
	done
}

# inserting SECONDS [ID]: until /status shows a trial inserting, resuming
# a pause of campaign ID (default the newest) for a lapse (resume_lapse).
inserting() {
	_end=$(( $(date +%s) + $1 ))
	until case "$(status)" in *'"phase":"insert"'*) true ;; *) false ;; esac; do
		[ "$(date +%s)" -gt $_end ] && fail "no trial inserting in $1 s: $(status)"
		resume_lapse ${2:-} || sleep $POLL
	done
}

# hw_sample: offer a new sample to the trial that waits for one (a
# hardware rig's samples are the operator's to confirm); $CODE says
# whether it was taken.
nsample=0
hw_sample() {
	nsample=$((nsample + 1))
	api POST /samples "{\"id\":\"S-$$-$nsample\"}" >/dev/null
}
camp_status() { q "SELECT status FROM campaigns WHERE id = $1"; }

# hw_run_campaign ID SECONDS: confirm samples (and resume a pause) until
# campaign ID completes, on a hardware rig; fail if it fails or aborts.
hw_run_campaign() {
	_end=$(( $(date +%s) + $2 ))
	until [ "$(camp_status "$1")" = completed ]; do
		[ "$(date +%s)" -gt $_end ] && fail "campaign $1 not completed in \
$2 s: $(camp_status "$1"), $(q "SELECT group_concat(id || ' ' || status || ' ' ||
		    coalesce(reason, ''), '; ') FROM trials WHERE campaign_id = $1")"
		case $(camp_status "$1") in
		paused) api POST "/campaigns/$1/resume" >/dev/null ;;
		failed|aborted) fail "campaign $1: $(camp_status "$1")" ;;
		esac
		# a sample only for a trial waiting for one (none left over)
		status | grep -q '"phase":"loading"' && hw_sample
		sleep 0.3
	done
}
