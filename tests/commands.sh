#!/bin/sh
# commands.sh -- operator commands and the experiment core's words, with
# real processes (issue 10): commands sent before a rig appears are
# answered, not parked; /status counts the queued campaigns; every state
# the core can be in has its gauge in /metrics; a pause shows as pausing;
# writes held up by a locked database never keep /status from answering,
# and each write is carried out once or not at all.  A pause for a lapse
# of the rig on a loaded host (lib.sh resume_lapse) is resumed where it
# would hide the operator's pause.
# resources: dds 171; http 18611
set -eu
. "$(dirname "$0")/lib.sh"
DOMAIN=171
PORT=18611
DB="$T/commands/probed.db"; mkdir -p "$T/commands"
SHORT='{"name":"cmds","methods":[{"method":"direct","speed_mm_s":2}],
    "depth_mm":10,"repeats":2,"hold_s":1}'

echo "== before a rig"
start_daemon --pace 2
wait_status 60 '"state":"waiting_rig"'
status | grep -q '"next_action":"start the rig' || fail "no next step: $(status)"
api POST /campaigns "$SHORT" >/dev/null
[ "$CODE" = 201 ] || fail "a campaign submitted before a rig: $CODE"
api POST /campaigns "$SHORT" >/dev/null
[ "$CODE" = 201 ] || fail "a second campaign: $CODE"
[ "$(q "SELECT count(*) FROM campaigns WHERE status = 'queued'")" = 2 ] ||
	fail "queued once each"
wait_status 60 '"campaigns_queued":2'

echo "== metrics know every state"
m=$(curl -s "http://127.0.0.1:$PORT/metrics")
for s in starting waiting_rig idle running pausing paused stopping \
    preflight_failed safety_stop; do
	printf '%s\n' "$m" | grep -q "probed_state{rig=\"[^\"]*\",state=\"$s\"}" ||
		fail "/metrics lacks state $s"
done
printf '%s\n' "$m" | grep -q 'probed_state{rig="[^"]*",state="waiting_rig"} 1' ||
	fail "/metrics: waiting_rig is not the current state"

# pause_seen: campaign 1 is paused during a trial and /status shows it
# pausing, with why: 0.  A lapse of the rig on a loaded host before that
# is seen faults the trial and pauses the campaign itself: it is resumed
# (lib.sh resume_lapse) and 1 returned, to ask again in the next trial.
pause_seen() {
	api POST /campaigns/1/pause >/dev/null
	if [ "$CODE" != 202 ]; then
		resume_lapse 1 && return 1
		fail "pause during a trial: $CODE"
	fi
	# The answer leaves once /status shows the command's effect (loop.c),
	# so the first read already says pausing; state and reason are read
	# from one snapshot.
	_end=$(( $(date +%s) + 60 ))
	until _s=$(status); case "$_s" in *'"state":"pausing"'*) true ;; *) false ;; esac; do
		resume_lapse 1 && return 1
		[ "$(date +%s)" -gt $_end ] && fail "not pausing in 60 s: $_s"
		sleep $POLL
	done
	case "$_s" in *'"reason":"pausing after the current trial"'*) return ;; esac
	resume_lapse 1 && return 1
	fail "pausing says why: $_s"
}

echo "== a rig: the first runs, one stays queued"
start_sim SIM --pace 2 --seed 3
inserting 30 1
wait_status 60 '"campaigns_queued":1'
until pause_seen; do inserting 30 1; done
api POST /campaigns/1/pause >/dev/null
[ "$CODE" = 409 ] || fail "pause twice: $CODE"
wait_status 60 '"state":"paused"'

echo "== writes held up by a locked database"
# Hold the write lock: the loop's next write waits for it, and so do the
# commands behind it; /status is served from the snapshot meanwhile.
sqlite3 "$DB" "PRAGMA busy_timeout=100; BEGIN IMMEDIATE; SELECT 1;" \
    ".shell sleep 4" "COMMIT;" >/dev/null 2>&1 &
LOCK=$!; pids="$pids $LOCK"
sleep 0.3
writers=
for i in 1 2 3 4 5 6; do
	( api POST /campaigns "$SHORT" > "$T/w$i.out"; echo "$CODE" > "$T/w$i.code" ) &
	writers="$writers $!"
done
ok=0
for i in 1 2 3 4 5 6 7 8 9 10; do
	curl -s -m 30 -o /dev/null -w '%{http_code}\n' \
	    "http://127.0.0.1:$PORT/status" | grep -q 200 && ok=$((ok + 1))
done
[ "$ok" = 10 ] || fail "/status answered $ok of 10 times while writes waited"
for w in $writers; do wait "$w"; done
for i in 1 2 3 4 5 6; do
	c=$(cat "$T/w$i.code")
	case $c in
	201|503) ;;
	*) fail "write $i: $c" ;;
	esac
done
# Exactly once or not at all: every 201 is one campaign, every 503 none.
n201=$(cat "$T"/w*.code | grep -c 201 || true)
[ "$(q "SELECT count(*) FROM campaigns")" = $((2 + n201)) ] ||
	fail "$n201 writes answered 201, $(q "SELECT count(*) FROM campaigns") campaigns"
# Every submission is audited, refused ones too (deferred while locked).
wait_for 60 "SELECT count(*) FROM audit WHERE action = 'submit'" 8
echo "   $n201 of 6 writes carried out; the others: $(cat "$T"/w*.out | grep -v "\"id\"" | sort | uniq -c | head -3)"
kill "$DAEMON"; wait "$DAEMON" 2>/dev/null || true
echo "commands: ok"
