#!/bin/sh
# lab.sh -- a lab, not a bench (issue 13): three probesim processes (rigs a,
# b, c) on one DDS domain, one probed driving them at once (--rig a,b,c).
#  1. One campaign of the paper's methods is split over the three rigs:
#     every trial on a new sample of its rig, each method spread evenly (two
#     of each on every rig), the parent campaign completed.  The same
#     campaign on one rig runs first; both wall times and their ratio are
#     printed (measured, not asserted: speed belongs in make bench).
#  2. A safety stop on one rig (a force spike on b) stops b only: the rest
#     of b's share is handed to a and c, which complete the campaign; b's
#     latch is acknowledged on b alone.
#  3. The lab-wide stop (POST /stop-all) stops all three in mid-insertion
#     and retracts each: every probe back at the surface, every share and
#     the parent aborted.
#  4. --rig '*' finds every rig on the domain (by its partition) and
#     splits a campaign over the rigs it found.
#  5. A split campaign whose end the database did not take (left running
#     with every share ended, as a refused write leaves it) is summed up
#     when probed starts again (lab.c (5)).
# Every wait is for a condition, with a generous bound.  A rig whose
# liveliness lapses on a loaded host (a lease of 250 ms of wall time, lib.sh
# resume_lapse) faults its trial, and the lab hands its share over (lab.c
# (4)): 1 and 4 account for it; 2 and 3, whose subject such a handover
# would hide, run once more after one, and say so.
# resources: dds 228
set -eu
. "$(dirname "$0")/lib.sh"
DOMAIN=228
PACE=100		# rig seconds per wall second: the paper's 3060 s in ~31 s on one rig

now_ms() { date +%s%3N; }

# submit DOC: POST /campaigns; the new campaign's id in $id.
submit() {
	api POST /campaigns "$1" >"$T/submit.json"
	[ "$CODE" = 201 ] || fail "submit: $CODE $(cat "$T/submit.json")"
	id=$(sed -n 's/.*"id":\([0-9]*\).*/\1/p' "$T/submit.json")
}

# rig_field RIG FIELD: a rig's field from GET /rigs.
rig_field() {
	curl -s "http://127.0.0.1:$PORT/rigs" | python3 -c '
import json, sys
for r in json.load(sys.stdin)["rigs"]:
    if r["id"] == sys.argv[1]:
        print(r[sys.argv[2]])' "$1" "$2"
}

# rigs_are PYTHON-CONDITION-ON-rigs: GET /rigs says so.
rigs_are() {
	curl -s "http://127.0.0.1:$PORT/rigs" | python3 -c '
import json, sys
rigs = {r["id"]: r for r in json.load(sys.stdin)["rigs"]}
sys.exit(0 if eval(sys.argv[1]) else 1)' "$1" 2>/dev/null
}

# q_is SQL VALUE: the query prints VALUE.
q_is() { [ "$(q "$1")" = "$2" ]; }

# until_lapse SECONDS RIGS COMMAND...: until COMMAND succeeds (0), or one
# of RIGS (ids, "abc"; "" none) lapsed (1, see lapsed); fails at the bound.
until_lapse() {
	_end=$(( $(date +%s) + $1 )) _r=$2; shift 2
	until "$@"; do
		[ "$(date +%s)" -gt $_end ] && fail "timed out waiting for: $* ($(curl -s "http://127.0.0.1:$PORT/rigs"))"
		[ -n "$_r" ] && lapsed "$_r" && return 1
		sleep $POLL
	done
}

# wait_rigs SECONDS PYTHON-CONDITION-ON-rigs: until GET /rigs says so.
wait_rigs() { until_lapse "$1" "" rigs_are "$2"; }

# lapsed RIGS: one of RIGS (ids, "abc") has a trial faulted for a lapse
# (lib.sh LAPSE); their ids in $lapsed.
lapsed() {
	lapsed=$(q "SELECT group_concat(DISTINCT rig_id) FROM trials WHERE
	    status = 'faulted' AND instr('$1', rig_id) > 0 AND $LAPSE")
	[ -n "$lapsed" ]
}

# again PART: say that PART runs once more after a lapse of rig(s) $lapsed,
# counted with lib.sh's lapses (more than three fail).
again() {
	lapses=$((lapses + 1))
	[ $lapses -le 3 ] || fail "$lapses lapses of the rigs: more than load"
	echo "   (rig(s) $lapsed lapsed on a loaded host in $1: it runs once more)"
	stop_all_procs
}

stop_all_procs() {
	for p in $pids; do mine "$p" && kill "$p" 2>/dev/null || true; done
	for p in $pids; do wait "$p" 2>/dev/null || true; done
	pids=
}

# --- 1a: the campaign on one rig, for the wall time -------------------------
# (not under the sanitizers, make test-asan: a time measured there says nothing)
mkdir -p "$T/one" "$T/lab"
one_ms=
if [ -z "${PROBED_TEST_SANITIZERS:-}" ]; then
	DB="$T/one/probed.db"
	start_sim SA --rig a --seed 11 --pace $PACE
	start_daemon_any --rig a
	t0=$(now_ms)
	submit '{"name":"one rig"}'
	wait_for 120 "SELECT status FROM campaigns WHERE id = $id" completed
	one_ms=$(( $(now_ms) - t0 ))
	stop_all_procs
fi

# --- 1b: the same campaign over three rigs ----------------------------------
DB="$T/lab/probed.db"
start_sim SA --rig a --seed 11 --pace $PACE
start_sim SB --rig b --seed 12 --pace $PACE
start_sim SC --rig c --seed 13 --pace $PACE
start_daemon_any --rig a,b,c
wait_rigs 60 'all(r["kind"] == "simulated" for r in rigs.values()) and len(rigs) == 3'
t0=$(now_ms)
submit '{"name":"three rigs"}'
completes 120 "$id"
lab_ms=$(( $(now_ms) - t0 ))
# A rig whose liveliness lapsed on a loaded host (a lease of 250 ms of wall
# time, lib.sh resume_lapse) faulted its trial and handed its share over,
# as the lab must (2 below); then the spread is the handover's, said here.
if lapsed abc; then
	echo "   (rig(s) $lapsed lapsed on a loaded host: the share handed over)"
	[ "$(q "SELECT count(*) FROM campaigns WHERE parent_id = $id AND
	    status <> 'completed' AND rig_id NOT IN (SELECT rig_id FROM trials
	    WHERE status = 'faulted')")" = 0 ] ||
		fail "a share not completed without a lapse: $(q "SELECT id, rig_id, status FROM campaigns")"
	[ "$(q "SELECT count(*) FROM (SELECT method, speed_mm_s, count(*) n
	    FROM trials WHERE status = 'completed' GROUP BY 1, 2) WHERE n = 6")" = 3 ] ||
		fail "methods short: $(q "SELECT rig_id, method, speed_mm_s, status, count(*) FROM trials GROUP BY 1,2,3,4")"
else
	[ "$(q "SELECT count(*) FROM campaigns WHERE parent_id = $id AND status = 'completed'")" = 3 ] ||
		fail "not three completed shares: $(q "SELECT id, rig_id, status FROM campaigns")"
	# Methods spread evenly: two completed trials of every method on every rig.
	[ "$(q "SELECT count(*) FROM (SELECT t.rig_id, t.method, t.speed_mm_s, count(*) n
	    FROM trials t JOIN campaigns c ON c.id = t.campaign_id
	    WHERE c.parent_id = $id AND t.status = 'completed'
	    GROUP BY 1, 2, 3) WHERE n = 2")" = 9 ] ||
		fail "methods not spread evenly: $(q "SELECT rig_id, method, speed_mm_s, status, count(*) FROM trials GROUP BY 1,2,3,4")"
fi
# Every trial on a new sample, of its own rig.
[ "$(q "SELECT count(DISTINCT sample_id) FROM trials WHERE status = 'completed'")" = 18 ] ||
	fail "a sample was used twice"
[ "$(q "SELECT count(*) FROM trials t JOIN samples s ON s.id = t.sample_id
    WHERE s.rig_id <> t.rig_id")" = 0 ] || fail "a trial on another rig's sample"
[ "$(q "SELECT count(*) FROM trials WHERE complete = 1 AND status = 'completed'")" = 18 ] ||
	fail "a completed trial is not complete"
# /metrics has a rig label per rig.
curl -s "http://127.0.0.1:$PORT/metrics" | grep -q '^probed_state{rig="c",state="idle"} 1$' ||
	fail "/metrics: no rig label"
if [ -n "$one_ms" ]; then
	walls="wall $one_ms ms on one rig, $lab_ms ms on three (x$(python3 -c "print(round($lab_ms / $one_ms, 2))"), pace $PACE)"
else
	walls="wall $lab_ms ms on three rigs (pace $PACE; the one-rig run is skipped under the sanitizers)"
fi
echo "ok: the paper's campaign over 3 rigs: 18 trials on 18 samples, 2 of each method per rig; $walls"
stop_all_procs

# --- 2: a safety stop on one rig leaves the other two running ----------------
# b trips (a force spike): its trial aborted_safety, b latched and retracted;
# the rest of b's share goes to a and c (lab.c (4)), the campaign completes
# without b; b is acknowledged alone (the only latched rig).
# part_safety DIR: part 2 on a database in DIR; 1 if a rig lapsed before b had
# tripped (b's spike, 30 s of rig time after its first move, passed with
# no trial to see it, or a share went to b and waits behind its latch).
part_safety() {
	DB="$1/probed.db"; mkdir -p "$1"
	start_sim SA --rig a --seed 21 --pace $PACE
	start_sim SB --rig b --seed 22 --pace $PACE --fault spike@30:9
	start_sim SC --rig c --seed 23 --pace $PACE
	start_daemon_any --rig a,b,c
	wait_rigs 60 'len(rigs) == 3 and all(r["kind"] for r in rigs.values())'
	submit '{"name":"safety","repeats":3}'
	until_lapse 120 abc rigs_are 'rigs["b"]["safety_latched"] and rigs["b"]["probe_mm"] < 0.1' ||
		return 1
	! lapsed abc || return 1
	wait_for 60 "SELECT count(*) FROM trials WHERE rig_id = 'b' AND status = 'aborted_safety'"
	[ "$(rig_field a safety_latched)" = False ] || fail "rig a latched too"
	completes 180 "$id"
	q "SELECT reason FROM campaigns WHERE parent_id = $id AND rig_id = 'b' AND
	    name NOT LIKE '%from rig%'" | grep -q "handed over" ||
		fail "b's share was not handed over: $(q "SELECT id, rig_id, status, reason FROM campaigns")"
	[ "$(q "SELECT count(*) FROM campaigns WHERE parent_id = $id AND name LIKE '%from rig b%'
	    AND rig_id IN ('a','c') AND status = 'completed'")" -ge 1 ] ||
		fail "no other rig took b's trials: $(q "SELECT id, name, rig_id, status FROM campaigns")"
	# Every method still has its 3 completed trials, each on its own sample.
	[ "$(q "SELECT count(*) FROM (SELECT method, speed_mm_s, count(*) n FROM trials
	    WHERE status = 'completed' GROUP BY 1, 2) WHERE n = 3")" = 3 ] ||
		fail "methods short: $(q "SELECT rig_id, method, speed_mm_s, status FROM trials")"
	[ "$(q "SELECT count(*) - count(DISTINCT sample_id) FROM trials WHERE sample_id IS NOT NULL")" = 0 ] ||
		fail "a sample was used twice"
	[ "$(q "SELECT count(*) FROM safety_stops WHERE rig_id = 'b' AND acked_at IS NULL")" = 1 ] ||
		fail "the safety stop does not name rig b: $(q "SELECT * FROM safety_stops")"
	api POST /safety/ack >/dev/null
	[ "$CODE" = 200 ] || fail "ack (the only latched rig): $CODE"
	wait_rigs 60 'not rigs["b"]["safety_latched"]'
	[ "$(q "SELECT count(*) FROM audit WHERE action = 'ack_safety' AND rig_id = 'b'")" = 1 ] ||
		fail "the audit log does not name rig b"
	echo "ok: a safety stop on rig b: its share handed to a and c ($(q "SELECT group_concat(rig_id || ':' || count, ' ') FROM (SELECT rig_id, count(*) count FROM trials WHERE status = 'completed' GROUP BY 1)")), the campaign completed; b acknowledged alone"
	stop_all_procs
}
part_safety "$T/safety" || { again "part 2"; part_safety "$T/safety2" ||
	fail "rig(s) $lapsed lapsed in part 2 again"; }

# --- 3: the lab-wide stop stops and retracts all three -----------------------
# part_stop DIR: part 3 on a database in DIR; 1 if a rig lapsed before the
# stop was seen through (its share handed over: not three aborted).
part_stop() {
	DB="$1/probed.db"; mkdir -p "$1"
	start_sim SA --rig a --seed 31 --pace 20
	start_sim SB --rig b --seed 32 --pace 20
	start_sim SC --rig c --seed 33 --pace 20
	start_daemon_any --rig a,b,c
	wait_rigs 60 'len(rigs) == 3 and all(r["kind"] for r in rigs.values())'
	# 10 trials a rig (about 55 s each at pace 20): every rig is still
	# inserting when the slowest to be found starts, however late a
	# loaded host makes it
	submit '{"name":"stop","methods":[{"method":"direct","speed_mm_s":1}],"repeats":30}'
	until_lapse 120 abc rigs_are 'all(r["phase"] == "insert" and r["probe_mm"] > 5 for r in rigs.values())' ||
		return 1
	# The submitted campaign's pause and resume reach every rig's share.
	api POST "/campaigns/$id/pause" >"$T/pause.json"
	[ "$CODE" = 202 ] || fail "pause through the parent: $CODE $(cat "$T/pause.json")"
	[ "$(grep -o 'rig [abc]: ' "$T/pause.json" | wc -l)" = 3 ] ||
		{ lapsed abc && return 1; fail "pause: not every rig: $(cat "$T/pause.json")"; }
	api POST "/campaigns/$id/resume" >/dev/null
	[ "$CODE" = 200 ] || fail "resume through the parent: $CODE"
	api POST /stop-all >/dev/null
	[ "$CODE" = 202 ] || fail "stop-all: $CODE"
	wait_rigs 120 'all(r["probe_mm"] < 0.1 and r["state"] == "idle" for r in rigs.values())'
	until_lapse 60 abc q_is "SELECT count(*) FROM campaigns WHERE parent_id = $id AND status = 'aborted'" 3 ||
		return 1
	wait_for 60 "SELECT status FROM campaigns WHERE id = $id" aborted
	! lapsed abc || return 1
	[ "$(q "SELECT count(*) FROM trials WHERE status = 'aborted'")" = 3 ] ||
		fail "not one aborted trial per rig: $(q "SELECT rig_id, status FROM trials")"
	echo "ok: the lab-wide stop stopped all three rigs in mid-insertion and retracted each"
	stop_all_procs
}
part_stop "$T/stop" || { again "part 3"; part_stop "$T/stop2" ||
	fail "rig(s) $lapsed lapsed in part 3 again"; }

# --- 4: --rig '*' finds every rig on the domain ------------------------------------
mkdir -p "$T/find"
DB="$T/find/probed.db"
start_sim SA --rig x1 --seed 41
start_sim SB --rig x2 --seed 42
start_daemon_any --rig '*'
wait_rigs 60 'set(rigs) == {"x1", "x2"} and all(r["kind"] for r in rigs.values())'
submit '{"name":"found","methods":[{"method":"direct","speed_mm_s":2}],"depth_mm":10,"hold_s":1,"repeats":2}'
completes 120 "$id"
[ "$(q "SELECT group_concat(rig_id, ',') FROM (SELECT rig_id FROM campaigns WHERE parent_id = $id
    AND name NOT LIKE '%from rig%' ORDER BY rig_id)")" = x1,x2 ] ||
	fail "not split over the rigs found: $(q "SELECT id, rig_id, status FROM campaigns")"
# A share handed over only after a lapse (lab.c (4)), said.
if lapsed x1x2; then
	echo "   (rig(s) $lapsed lapsed on a loaded host: its share handed over)"
else
	[ "$(q "SELECT count(*) FROM campaigns WHERE parent_id = $id")" = 2 ] ||
		fail "a share handed over without a lapse: $(q "SELECT id, name, rig_id, status FROM campaigns")"
fi
echo "ok: --rig '*' found rigs x1 and x2 and split the campaign over them"

# --- 5: a parent left running with every share ended is summed up --------------
kill "$DAEMON"; wait "$DAEMON" 2>/dev/null || true
q "UPDATE campaigns SET status = 'running', reason = NULL, ended_at = NULL
    WHERE id = $id"
start_daemon_any --rig '*'
_end=$(( $(date +%s) + 60 ))
until [ "$(q "SELECT status FROM campaigns WHERE id = $id")" = completed ]; do
	[ "$(date +%s)" -gt $_end ] && fail "campaign $id not summed up in 60 s: \
$(q "SELECT status || ' ' || coalesce(reason, '') FROM campaigns WHERE id = $id")"
	sleep $POLL
done
q "SELECT reason FROM campaigns WHERE id = $id" | grep -q "shares completed" ||
	fail "campaign $id: no reason counting its shares"
echo "ok: a parent left running with its shares ended is summed up at start-up"
