#!/bin/sh
# rig_faults.sh -- what a real rig does wrong, end to end: probesim
# --hardware-like (real time, its own clock, states at the contract's
# minimum of 10 Hz) with a fault a bridge written from protocol-defs/
# README.md can show, under one probed that is never restarted:
# 1. an encoder that reads NaN for a second in mid-insertion
#    (--fault nanpos): the trial faults, says why, the probe comes out;
# 2. the rig's clock set back 0.5 s (--fault clockback): said once, no
#    fault; set back 3 s: the trial faults, says why, the probe comes out;
# 3. the force counter starting again at 0 (--fault seqreset): the trial
#    faults, says why, the probe comes out;
# 4. a rig slower than the contract's 10 mm/s retract speed
#    (--max-speed 5): an abort in mid-insertion retracts at the rig's own
#    top speed, and nothing is refused;
# 5. the database locked for 6 s by an outside connection in mid-insertion:
#    the probe comes out in one retraction, which the failures of the
#    turns that follow do not stop.
# After each fault the campaign goes on with a new sample and completes
# (the faulted trial is replaced), its completed trials consistent.
# resources: dds 216; http 18650
set -eu
. "$(dirname "$0")/lib.sh"
DOMAIN=216
PORT=18650
DB="$T/rig_faults/probed.db"; mkdir -p "$T/rig_faults"
# A direct insertion of 8 mm at 2 mm/s: the faults at 2 s of rig time
# after the first move land in mid-insertion.
ONE='{"name":"one","methods":[{"method":"direct","speed_mm_s":2}],
    "depth_mm":8,"repeats":1,"hold_s":1,"retry_limit":6}'
LONG='{"name":"long","methods":[{"method":"direct","speed_mm_s":2}],
    "depth_mm":40,"repeats":1,"hold_s":1,"retry_limit":6}'

# new_rig ARGS...: a fresh probesim --hardware-like (the old one killed),
# and wait until the daemon has taken its new incarnation
new_rig() {
	mark=$(wc -l < "$T/probed.log")
	mark0=$(cat "$T/probesim.log" 2>/dev/null | wc -l)
	[ -n "${SIM:-}" ] && { kill "$SIM"; wait "$SIM" 2>/dev/null || true; }
	start_sim SIM --hardware-like "$@"
	_end=$(( $(date +%s) + 60 ))
	until tail -n +$((mark + 1)) "$T/probed.log" | grep -q "new incarnation of the rig\|rig, clock at"; do
		[ "$(date +%s)" -gt $_end ] && fail "the daemon did not see the new rig in 60 s"
		sleep $POLL
	done
}

# faulted_out ID PATTERN: campaign ID has a faulted trial whose reason
# matches the LIKE PATTERN, said by a fault event, and after it (in the
# order of the events: the rig's clock may have gone back) the daemon
# said the probe was at the surface before any trial started again
faulted_out() {
	_t=$(q "SELECT min(id) FROM trials WHERE campaign_id = $1 AND
	    status = 'faulted' AND reason LIKE '$2'")
	[ -n "$_t" ] || fail "campaign $1: no trial faulted for '$2': $(q "SELECT
	    group_concat(id || ' ' || status || ' ' || coalesce(reason, ''), '; ')
	    FROM trials WHERE campaign_id = $1")"
	_f=$(q "SELECT min(id) FROM events WHERE trial_id = $_t AND kind = 'fault'
	    AND detail LIKE '$2'")
	[ -n "$_f" ] || fail "trial $_t: no fault event says '$2'"
	_s=$(q "SELECT coalesce(min(id), 1 << 62) FROM events WHERE id > $_f AND
	    kind = 'trial_start'")
	[ "$(q "SELECT count(*) > 0 FROM events WHERE id > $_f AND id < $_s AND
	    kind = 'retract' AND detail LIKE '%at the surface%'")" = 1 ] ||
		fail "trial $_t ($2): the probe not said out before the next \
trial: $(q "SELECT group_concat(kind || ' ' || coalesce(detail, ''), '; ') FROM
		    events WHERE id > $_f AND id < $_s")"
}

# done_one ID: campaign ID ended with one completed trial, complete
done_one() {
	[ "$(q "SELECT count(*) FROM trials WHERE campaign_id = $1 AND
	    status = 'completed' AND complete = 1")" = 1 ] ||
		fail "campaign $1: not one complete trial: $(q "SELECT group_concat(
		    id || ' ' || status || ' complete ' || complete, '; ') FROM
		    trials WHERE campaign_id = $1")"
}

# on_rig SPEC ARGS...: campaign SPEC submitted to a new rig of probesim
# ARGS (at twice real time)
on_rig() {
	_spec=$1; shift
	new_rig --pace 2 "$@"
	api POST /campaigns "$_spec" >/dev/null
	[ "$CODE" = 201 ] || fail "submit: $CODE"
}

# deeper_than ID MM: confirm a sample, and wait until campaign ID's probe
# is deeper than MM
deeper_than() {
	_end=$(( $(date +%s) + 120 ))
	until [ "$(q "SELECT count(*) FROM segment_states s JOIN trials t ON
	    t.id = s.trial_id WHERE t.campaign_id = $1 AND s.pos_0_mm > $2")" -gt 0 ]; do
		[ "$(date +%s)" -gt $_end ] && fail "the probe did not reach $2 mm"
		status | grep -q '"phase":"loading"' && hw_sample
		sleep $POLL
	done
}

SIM=
start_daemon

echo "== an encoder that reads NaN for a second in mid-insertion"
on_rig "$ONE" --seed 41 --fault nanpos@2:1
hw_run_campaign 1 180
faulted_out 1 '%is not known%'
done_one 1

echo "== the rig's clock set back 0.5 s: said once, no fault"
on_rig "$ONE" --seed 42 --fault clockback@2:0.5
hw_run_campaign 2 180
[ "$(q "SELECT count(*) FROM events WHERE kind = 'time_backwards' AND
    detail LIKE 'rig time went back 0.%'")" = 1 ] ||
	fail "the step back not said once: $(q "SELECT group_concat(detail, '; ')
	    FROM events WHERE kind = 'time_backwards'")"
[ "$(q "SELECT count(*) FROM trials WHERE campaign_id = 2 AND
    reason LIKE 'rig time went back%'")" = 0 ] || fail "a step of 0.5 s faulted"
# the trial the step fell in is flagged, and its figures come from the
# samples on one clock: not lost to the step
[ "$(q "SELECT count(*) FROM trials WHERE campaign_id = 2 AND
    status = 'completed' AND flags LIKE '%time_backwards%' AND
    peak_force_n > 0 AND work_mj > 0")" = 1 ] ||
	fail "the trial of the step: $(q "SELECT group_concat(status || ' ' ||
	    coalesce(flags, '-') || ' peak ' || coalesce(peak_force_n, 'NULL') ||
	    ' work ' || coalesce(work_mj, 'NULL'), '; ') FROM trials WHERE
	    campaign_id = 2")"

echo "== the rig's clock set back 3 s: the trial faults"
on_rig "$ONE" --seed 43 --fault clockback@2:3
hw_run_campaign 3 180
faulted_out 3 'rig time went back%set back%'
done_one 3
# one sample lost to the step, not one per trial until the old clock is
# caught up (the daemon's time goes on from the rig's new clock)
[ "$(q "SELECT count(*) FROM trials WHERE campaign_id = 3 AND
    status = 'faulted'")" = 1 ] || fail "campaign 3: more than one trial \
faulted: $(q "SELECT group_concat(id || ' ' || reason, '; ') FROM trials
    WHERE campaign_id = 3 AND status = 'faulted'")"

echo "== the force counter starts again at 0"
on_rig "$ONE" --seed 44 --fault seqreset@2
hw_run_campaign 4 180
faulted_out 4 '%counter went back%'
done_one 4

echo "== a rig slower than 10 mm/s: an abort retracts at its top speed"
on_rig "$LONG" --seed 45 --max-speed 5
deeper_than 5 10
api POST /campaigns/5/abort >/dev/null
[ "$CODE" = 202 ] || fail "abort: $CODE"
wait_for 60 "SELECT status FROM campaigns WHERE id = 5" aborted
t5=$(q "SELECT max(id) FROM trials WHERE campaign_id = 5")
wait_for 60 "SELECT max(abs(pos_0_mm), abs(pos_1_mm), abs(pos_2_mm),
    abs(pos_3_mm)) <= 0.5 FROM segment_states WHERE trial_id = $t5 AND
    t_ns = (SELECT max(t_ns) FROM segment_states WHERE trial_id = $t5)"
[ "$(q "SELECT max(abs(vel_0_mm_s)) <= 5.01 AND min(vel_0_mm_s) < -4 FROM
    segment_states WHERE trial_id = $t5")" = 1 ] ||
	fail "the retract not at the rig's 5 mm/s: $(q "SELECT min(vel_0_mm_s),
	    max(vel_0_mm_s) FROM segment_states WHERE trial_id = $t5")"
grep -q "refuse" "$T/probesim.log" && fail "the rig refused a command: \
$(grep refuse "$T/probesim.log" | head -n 3)"
[ "$(q "SELECT count(*) FROM events WHERE trial_id = $t5 AND
    kind = 'fault'")" = 0 ] || fail "the abort's retract faulted"
echo "== the database locked for 6 s in mid-insertion: one retract, not stopped"
# A database that stays locked fails every turn: the retraction the first
# failure starts must not be stopped by the next ones.
on_rig "$LONG" --seed 46 --verbose
simlog=$mark0
deeper_than 6 20
python3 -c 'import sqlite3, sys, time
c = sqlite3.connect(sys.argv[1], timeout=30, isolation_level=None)
c.execute("BEGIN IMMEDIATE"); time.sleep(6); c.execute("COMMIT")' "$DB" &
locker=$!; pids="$pids $locker"
wait "$locker" || fail "the test's lock"
wait_for 60 "SELECT status FROM campaigns WHERE id = 6" paused
cmds=$(tail -n +$((simlog + 1)) "$T/probesim.log" | sed -n 's/.*simnode: command [0-9]*: //p' |
    sed -n '/retract/,$p' | tr '\n' ',')
case $cmds in
retract,) ;;
*) fail "the rig's commands from the retract on: $cmds (want one retract)" ;;
esac
_f=$(q "SELECT max(id) FROM events WHERE kind = 'retract' AND detail LIKE
    'the probe was left inside%'")
[ "$(q "SELECT count(*) FROM events WHERE id > ${_f:-0} AND kind = 'retract' AND
    detail LIKE '%at the surface%'")" = 1 ] || fail "the probe not said out"
[ "$(q "SELECT count(*) FROM events WHERE kind = 'retract_failed'")" = 0 ] ||
	fail "a retract failed: $(q "SELECT detail FROM events WHERE kind = 'retract_failed'")"
hw_run_campaign 6 180
kill -0 "$DAEMON" || fail "probed died"
[ "$(q "PRAGMA integrity_check")" = ok ] || fail "integrity_check"
echo "rig_faults: ok"
