#!/bin/sh
# crash.sh -- kill -9 the daemon at random points, many times over: after
# every restart the database passes integrity_check, every force sample
# that was committed before the kill is still there, the interrupted trial
# is marked and its sample never used again, and in the end the campaign
# completes with each method's valid repeats.
# resources: dds 131; http 18431
set -eu
. "$(dirname "$0")/lib.sh"
DOMAIN=131
PORT=18431
DB="$T/crash.db"
KILLS=${KILLS:-12}
cat > "$T/c.json" <<'JSON'
{"name": "crash", "methods": [{"method": "direct", "speed_mm_s": 2},
 {"method": "reciprocal", "speed_mm_s": 4, "stroke_mm": 5}],
 "depth_mm": 10, "repeats": 3, "hold_s": 1, "order": "interleaved",
 "retry_limit": 40}
JSON

snapshot() { q "SELECT trial_id || ':' || count(*) FROM force_samples GROUP BY trial_id" 2>/dev/null || true; }

i=0
first="--campaign $T/c.json"
seed=$$
while [ $i -lt "$KILLS" ]; do
	# shellcheck disable=SC2086
	start_daemon --sim --pace 10 $first
	first=
	# Every other kill waits for a trial to be under way first: on a busy
	# machine (a sanitizer build) the daemon's first trial after a start
	# can begin later than the longest random delay, and the check below
	# wants at least one kill inside a trial.
	[ $((i % 2)) = 1 ] || wait_for 60 "SELECT (SELECT count(*) FROM trials
	    WHERE status = 'running') = 1 OR (SELECT status FROM campaigns) =
	    'completed'"
	seed=$(( (seed * 1103515245 + 12345) % 2147483648 ))
	sleep "$(awk -v s=$seed 'BEGIN { srand(s); printf "%.2f", 0.1 + rand() * 0.9 }')"
	[ "$(q "SELECT status FROM campaigns")" = completed ] && break
	before=$(snapshot)
	kill -9 "$DAEMON"
	wait "$DAEMON" 2>/dev/null || true
	[ "$(q "PRAGMA integrity_check")" = ok ] || fail "integrity after kill $i"
	for tc in $before; do
		tid=${tc%%:*}; n=${tc##*:}
		[ "$(q "SELECT count(*) FROM force_samples WHERE trial_id = $tid")" -ge "$n" ] ||
			fail "kill $i: trial $tid lost committed samples"
	done
	i=$((i + 1))
done
echo "killed $i times"
# Now let it finish.
start_daemon --sim --pace 20
completes 120
kill -TERM "$DAEMON"; wait "$DAEMON" || fail "exit code on SIGTERM"
[ "$(q "PRAGMA integrity_check")" = ok ] || fail "integrity at the end"
[ "$(q "SELECT group_concat(n) FROM (SELECT count(*) n FROM trials WHERE
    status = 'completed' GROUP BY method_idx ORDER BY method_idx)")" = "3,3" ] ||
	fail "want 3 completed trials per method"
[ "$(q "SELECT count(*) - count(DISTINCT sample_id) FROM trials WHERE
    sample_id IS NOT NULL")" = 0 ] || fail "a sample was used twice"
[ "$(q "SELECT count(*) FROM trials WHERE status = 'running'")" = 0 ] ||
	fail "a trial left running"
echo "   $(q "SELECT count(*) FROM trials WHERE status = 'interrupted'") interrupted, $(q "SELECT count(*) FROM trials WHERE status = 'completed'") completed"
[ "$(q "SELECT count(*) FROM trials WHERE status = 'interrupted'")" -ge 1 ] ||
	fail "no kill landed in a trial"
echo "crash: ok"
