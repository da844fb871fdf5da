#!/bin/sh
# rig_campaigns.sh -- whole campaigns on a rig in real time (issue 11's
# done-when items), read back from the database:
# 1. probesim --hardware-like at the contract's minimum state rate (10 Hz of
#    rig time, in real time) runs the paper's three methods (direct,
#    reciprocal 4 mm/s, reciprocal 1 mm/s) with no pre-flight failure, and
#    every completed trial is complete with consistent counts (a trial a
#    loaded host faults is replaced, as any is): n_force ==
#    expected_samples == its force rows, one per ms of (t_start_ns,
#    t_end_ns], seq without a gap, the phases in order.
# 2. The rig stalled for 5 s (SIGSTOP/SIGCONT of probesim) while a trial
#    waits for its sample, and again in mid-insertion: the same probed
#    (never restarted) completes the campaign, no trial faults as "stuck".
# 3. The rig's data arrive 0.8 s of rig time after the states that count
#    them (probesim --data-late), its clock from the Unix epoch
#    (--clock-origin now): every trial complete up to its end.
# 4. A bridge whose states count data that never come (--break
#    overcount): the campaign completes all the same, and an event says
#    why its clock went on.
# resources: dds 207; http 18600
set -eu
. "$(dirname "$0")/lib.sh"
DOMAIN=207
PORT=18600
DB="$T/campaigns/probed.db"; mkdir -p "$T/campaigns"
METHODS='{"name":"methods","methods":[{"method":"direct","speed_mm_s":2},
    {"method":"reciprocal","speed_mm_s":4,"stroke_mm":5},
    {"method":"reciprocal","speed_mm_s":1,"stroke_mm":5}],
    "depth_mm":8,"repeats":1,"hold_s":1,"retry_limit":12}'
STALL='{"name":"stall","methods":[{"method":"direct","speed_mm_s":2}],
    "depth_mm":8,"repeats":2,"hold_s":1,"retry_limit":12}'

# consistent ID: every completed trial of campaign ID complete, its counts
# and times agreeing with each other and with its rows
consistent() {
	bad=$(q "SELECT t.id || ': n_force ' || t.n_force || ', expected ' ||
	    t.expected_samples || ', rows ' || count(f.seq) || ', span ' ||
	    ((t.t_end_ns - t.t_start_ns) / 1000000) || ', seq ' ||
	    (max(f.seq) - min(f.seq) + 1) || ', complete ' || t.complete ||
	    ', first ' || (min(f.t_ns) - t.t_start_ns) || ' ns after t_start'
	    FROM trials t LEFT JOIN force_samples f ON f.trial_id = t.id
	    WHERE t.campaign_id = $1 AND t.status = 'completed' GROUP BY t.id
	    HAVING t.complete != 1 OR t.n_force != t.expected_samples OR
	    count(f.seq) != t.n_force OR
	    t.expected_samples != (t.t_end_ns - t.t_start_ns) / 1000000 OR
	    max(f.seq) - min(f.seq) + 1 != t.n_force OR
	    min(f.t_ns) <= t.t_start_ns OR max(f.t_ns) > t.t_end_ns OR
	    coalesce(t.gaps, '[]') != '[]' OR t.flags IS NOT NULL OR
	    NOT (t.t_start_ns < t.t_insert_ns AND t.t_insert_ns < t.t_hold_ns
	    AND t.t_hold_ns <= t.t_retract_ns AND t.t_retract_ns < t.t_end_ns)")
	[ -z "$bad" ] || fail "campaign $1: inconsistent trial(s): $bad"
}

start_sim SIM --hardware-like --seed 31
start_daemon
wait_status 30 '"kind":"hardware"'
daemon0=$DAEMON

echo "== the paper's three methods, states at 10 Hz of rig time"
api POST /campaigns "$METHODS" >/dev/null
[ "$CODE" = 201 ] || fail "submit: $CODE"
hw_run_campaign 1 240
[ "$(q "SELECT count(*) FROM events WHERE kind = 'preflight_failed'")" = 0 ] ||
	fail "pre-flight failures: $(q "SELECT group_concat(detail, '; ') FROM
	    events WHERE kind = 'preflight_failed'")"
[ "$(q "SELECT group_concat(method || ' ' || speed_mm_s, ', ') FROM (SELECT
    DISTINCT method, speed_mm_s FROM trials WHERE campaign_id = 1 AND
    status = 'completed' ORDER BY method, speed_mm_s)")" = \
    "direct 2.0, reciprocal 1.0, reciprocal 4.0" ] ||
	fail "not every method completed: $(q "SELECT group_concat(method ||
	    speed_mm_s || ' ' || status, ', ') FROM trials")"
# a loaded host may fault a trial (a deadline missed) and it is replaced; say so
q "SELECT '   (trial ' || id || ' ' || status || ': ' || reason || ')' FROM
    trials WHERE campaign_id = 1 AND status NOT IN ('completed', 'pending')"
consistent 1

echo "== the rig stalled for 5 s, waiting for a sample and in mid-insertion"
# a rig at 4 x real time: 5 s of the stall would be 20 s of rig time
kill "$SIM"; wait "$SIM" 2>/dev/null || true
start_sim SIM --hardware-like --pace 4 --seed 32
api POST /campaigns "$STALL" >/dev/null
[ "$CODE" = 201 ] || fail "submit: $CODE"
# moved INSERT_ID: did the rig move the probe within 1 s of rig time after
# the trial's first move?  Prints yes, no, or "?" (the trial ended sooner).
moved() {
	q "SELECT CASE WHEN max(s.t_ns) < t.t_insert_ns + 1000000000 THEN '?'
	    WHEN max(CASE WHEN s.t_ns <= t.t_insert_ns + 1000000000 THEN
	    max(s.pos_0_mm, s.pos_1_mm, s.pos_2_mm, s.pos_3_mm) END) >= 0.1
	    THEN 'yes' ELSE 'no' END FROM trials t JOIN segment_states s ON
	    s.trial_id = t.id WHERE t.id = $1"
}
for try in 1 2 3; do
	_end=$(( $(date +%s) + 60 ))
	until status | grep -q '"phase":"loading"'; do
		[ "$(date +%s)" -gt $_end ] && fail "no trial waits for a sample"
		[ "$(camp_status 2)" = paused ] && api POST /campaigns/2/resume >/dev/null
		sleep 0.1
	done
	last=$(q "SELECT coalesce(max(id), 0) FROM trials WHERE t_insert_ns
	    IS NOT NULL")
	kill -STOP "$SIM"; sleep 5; kill -CONT "$SIM"
	# at once: a resume (if the lapse paused it) and a sample, so that the
	# first move comes right after the stall (it did nothing for the
	# stall's length, and faulted "stuck", while probesim ran the lost time)
	_end=$(( $(date +%s) + 60 ))
	until [ "$(q "SELECT count(*) FROM trials WHERE id > $last AND
	    t_insert_ns IS NOT NULL")" -gt 0 ]; do
		[ "$(date +%s)" -gt $_end ] && fail "no trial began after the stall"
		[ "$(camp_status 2)" = paused ] && api POST /campaigns/2/resume >/dev/null
		status | grep -q '"phase":"loading"' && hw_sample
		sleep 0.1
	done
	first=$(q "SELECT min(id) FROM trials WHERE id > $last AND
	    t_insert_ns IS NOT NULL")
	wait_for 120 "SELECT status != 'running' FROM trials WHERE id = $first"
	m=$(moved "$first")
	[ "$m" = no ] && fail "trial $first: the rig did not move within 1 s of \
rig time after the stall ($(q "SELECT status || ': ' || coalesce(reason, '')
	    FROM trials WHERE id = $first"))"
	[ "$m" = yes ] && break
	# the trial ended within 1 s (a fault of the DDS rediscovery after the
	# stall): the campaign goes on, and the stall is tried again
	echo "   (trial $first ended early: $(q "SELECT reason FROM trials WHERE
	    id = $first"); again)"
done
[ "$m" = yes ] || fail "no trial after a stall lasted 1 s of rig time"
# the next one is stalled in mid-insertion
_end=$(( $(date +%s) + 60 ))
until status | grep -q '"phase":"insert"'; do
	[ "$(date +%s)" -gt $_end ] && fail "no second trial: $(status)"
	status | grep -q '"phase":"loading"' && hw_sample
	sleep 0.1
done
kill -STOP "$SIM"; sleep 5; kill -CONT "$SIM"
hw_run_campaign 2 240
running "$daemon0" && [ "$DAEMON" = "$daemon0" ] || fail "probed was restarted"
stuck=$(q "SELECT group_concat(id || ': ' || reason, '; ') FROM trials WHERE
    status != 'completed' AND (reason LIKE '%stuck%' OR
    reason LIKE '%retract%')")
[ -z "$stuck" ] || fail "trials faulted after the stall: $stuck"
[ "$(q "SELECT count(*) FROM events WHERE kind = 'retract_failed'")" = 0 ] ||
	fail "a retract failed"
[ "$(q "SELECT count(*) FROM trials WHERE campaign_id = 2 AND
    status = 'completed'")" = 2 ] || fail "campaign 2: not 2 completed trials"
consistent 2

echo "== the rig's data come 200 ms after the states that count them"
# a slow link: at pace 4 that is 0.8 s of rig time (R21 allows 1 s); each
# trial must still hold every sample up to its end, and the clock go on;
# and the rig's clock counts from the Unix epoch, as a bridge's may
mark=$(wc -l < "$T/probed.log")
kill "$SIM"; wait "$SIM" 2>/dev/null || true
start_sim SIM --hardware-like --pace 4 --data-late 200 --clock-origin now \
    --seed 33
# Until the daemon has seen the new rig (the killed one's lease runs out
# first), a trial would start on the old one and fault there, on its clock.
_end=$(( $(date +%s) + 60 ))
until tail -n +$((mark + 1)) "$T/probed.log" | grep -Eq "rig, clock at 1[0-9]{9}\."; do
	[ "$(date +%s)" -gt $_end ] && fail "the daemon did not see the restarted rig in 60 s"
	sleep $POLL
done
api POST /campaigns "$STALL" >/dev/null
[ "$CODE" = 201 ] || fail "submit: $CODE"
hw_run_campaign 3 240
[ "$(q "SELECT count(*) FROM trials WHERE campaign_id = 3 AND
    status = 'completed'")" = 2 ] || fail "campaign 3: not 2 completed trials"
consistent 3
[ "$(q "SELECT min(t_start_ns) > 1000000000000000000 FROM trials WHERE
    campaign_id = 3")" = 1 ] || fail "campaign 3: not on the epoch clock"

echo "== a bridge whose states count data that never come (--break overcount)"
# waiting for them would stop the daemon's clock, and the trial with it,
# for good: time goes on after 1.5 s of rig time, and the daemon says why
kill "$SIM"; wait "$SIM" 2>/dev/null || true
start_sim SIM --hardware-like --pace 4 --break overcount --seed 34
api POST /campaigns "$STALL" >/dev/null
[ "$CODE" = 201 ] || fail "submit: $CODE"
hw_run_campaign 4 240
[ "$(q "SELECT count(*) FROM events WHERE kind = 'force_gap' AND
    detail LIKE '%contract R21%'")" -gt 0 ] ||
	fail "no event says the rig's states count data that never came"
echo "rig_campaigns: ok"
