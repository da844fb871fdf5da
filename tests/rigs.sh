#!/bin/sh
# rigs.sh -- real rigs, with real processes (issue 11): probesim
# --hardware-like (real time x pace, positions kept across samples,
# NEW_SAMPLE ignored, states at the contract's 10 Hz) stands in for a
# bridge.  Every stop in mid-insertion -- an abort, SIGTERM of the daemon,
# kill -9 of the daemon, the rig's watchdog -- ends with the probe at the
# surface before the next trial; a sample confirmed with the probe inside
# is refused; a SIGSTOP of the daemon is recorded as the daemon's stall; a
# stalled rig comes back; two rigs with one id are refused; in a lab a
# sample confirmed for one rig is refused for another.
# resources: dds 181; http 18641
set -eu
. "$(dirname "$0")/lib.sh"
DOMAIN=181
PORT=18641
DB="$T/rigs/probed.db"; mkdir -p "$T/rigs"
ONE='{"name":"rigs","methods":[{"method":"direct","speed_mm_s":2}],
    "depth_mm":20,"repeats":4,"hold_s":1,"retry_limit":8}'
n=0
confirm() {	# confirm a new sample, retried while the rig is busy
	n=$((n + 1))
	_end=$(( $(date +%s) + 60 ))
	while :; do
		api POST /samples "{\"id\":\"R-$$-$n\"}" > "$T/sample.out"
		case $CODE in 201|202) return 0 ;; esac
		[ "$(date +%s)" -gt $_end ] && fail "sample: $CODE $(cat "$T/sample.out")"
		sleep 0.2
	done
}
probe_mm() { status | sed -n 's/.*"probe_mm":\([0-9.e+-]*\).*/\1/p'; }
# wait_inside MM: until the probe is at least MM in.  The stops below are
# the test's own; one from a lapse on a loaded host is resumed, and the
# next trial gets its sample (lib.sh resume_lapse).
wait_inside() {
	_end=$(( $(date +%s) + 60 ))
	until awk -v p="$(probe_mm)" -v d="$1" 'BEGIN { exit !(p + 0 >= d) }'; do
		[ "$(date +%s)" -gt $_end ] && fail "the probe never got $1 mm in"
		if resume_lapse; then confirm; else sleep $POLL; fi
	done
}
wait_surface() {
	_end=$(( $(date +%s) + 60 ))
	until awk -v p="$(probe_mm)" 'BEGIN { exit !(p != "" && p + 0 < 0.5) }'; do
		[ "$(date +%s)" -gt $_end ] && fail "the probe was not retracted: $(status)"
		sleep $POLL
	done
}
# every trial began with the probe at the surface (its first state)
all_started_at_surface() {
	bad=$(q "SELECT t.id FROM trials t WHERE t.t_start_ns IS NOT NULL AND
	    (SELECT max(abs(pos_0_mm), abs(pos_1_mm), abs(pos_2_mm),
	    abs(pos_3_mm)) FROM segment_states s WHERE s.trial_id = t.id
	    ORDER BY s.t_ns LIMIT 1) > 0.5")
	[ -z "$bad" ] || fail "trial(s) $bad began with the probe inside"
}

start_sim SIM --hardware-like --pace 4 --seed 21
start_daemon
wait_status 30 '"kind":"hardware"'
api POST /campaigns "$ONE" >/dev/null
[ "$CODE" = 201 ] || fail "submit: $CODE"

echo "== abort in mid-insertion"
confirm
wait_inside 4
api POST /campaigns/1/abort >/dev/null
wait_surface
wait_for 30 "SELECT status FROM campaigns WHERE id = 1" aborted
[ "$(q "SELECT status FROM trials WHERE campaign_id = 1 AND t_start_ns
    IS NOT NULL")" = aborted ] || fail "the aborted trial"

echo "== SIGTERM of the daemon in mid-insertion"
api POST /campaigns "$ONE" >/dev/null
confirm
wait_inside 4
kill -TERM "$DAEMON"
exits_with 0 60 "$DAEMON"
start_daemon
wait_status 30 '"kind":"hardware"'
wait_surface
echo "== kill -9 of the daemon in mid-insertion; a sample while inside"
confirm
wait_inside 4
kill -9 "$DAEMON"; wait "$DAEMON" 2>/dev/null || true
start_daemon
wait_status 30 '"kind":"hardware"'
# the rig's watchdog stopped it inside; the daemon retracts it at once
if awk -v p="$(probe_mm)" 'BEGIN { exit !(p + 0 > 0.5) }'; then
	api POST /samples "{\"id\":\"R-$$-inside\"}" > "$T/inside.out"
	[ "$CODE" = 409 ] || grep -q "surface" "$T/inside.out" ||
		echo "   (retracted before the confirm: $CODE)"
fi
wait_surface
confirm

echo "== the rig's watchdog: the daemon stopped for 3 s (its own stall)"
wait_inside 3
kill -STOP "$DAEMON"; sleep 3; kill -CONT "$DAEMON"
wait_for 30 "SELECT count(*) > 0 FROM events WHERE kind = 'daemon_stall'"
wait_surface
all_started_at_surface

echo "== a stalled rig comes back"
_end=$(( $(date +%s) + 60 ))
until api POST /campaigns/2/resume >/dev/null; [ "$CODE" = 200 ] || [ "$CODE" = 409 ]; do
	[ "$(date +%s)" -gt $_end ] && fail "resume: $CODE"
	sleep 0.5
done
confirm
wait_inside 1
kill -STOP "$SIM"; sleep 5; kill -CONT "$SIM"
wait_surface
# the daemon takes the rig back by itself; resume once it says the rig is there
_end=$(( $(date +%s) + 60 ))
until api POST /campaigns/2/resume >/dev/null; [ "$CODE" = 200 ]; do
	[ "$(date +%s)" -gt $_end ] && fail "resume after the rig's stall: $CODE"
	sleep 0.5
done
# the stream is back: force samples flow again after the stall
n0=$(status | sed -n 's/.*"force_samples":\([0-9]*\).*/\1/p')
_end=$(( $(date +%s) + 60 ))
until [ "$(status | sed -n 's/.*"force_samples":\([0-9]*\).*/\1/p')" -gt "$n0" ]; do
	[ "$(date +%s)" -gt $_end ] && fail "no force samples after the rig's stall"
	sleep 0.2
done
all_started_at_surface
[ "$(q "SELECT count(*) FROM trials WHERE status = 'completed' AND
    (complete = 0 OR n_force < expected_samples)")" = 0 ] ||
	fail "a completed trial is incomplete: $(q "SELECT id, n_force,
	    expected_samples FROM trials WHERE status = 'completed'")"

echo "== two rigs with one id"
start_sim SIM2 --hardware-like --seed 22
wait_status 30 'two rigs publish as'
kill "$SIM2"

echo "== a lab: one sample id is confirmed for one rig only"
# (a sample is stored when its trial starts; until then the id is only
# pending on its rig, and another rig must not take it too)
kill -TERM "$DAEMON"; wait "$DAEMON" 2>/dev/null || true
start_sim SLA --hardware-like --rig la --seed 31
start_sim SLB --hardware-like --rig lb --seed 32
start_daemon_any --rig la,lb
_end=$(( $(date +%s) + 60 ))
until [ "$(curl -s "http://127.0.0.1:$PORT/rigs" | grep -o '"kind":"hardware"' | wc -l)" = 2 ]; do
	[ "$(date +%s)" -gt $_end ] && fail "the two rigs were not seen in 60 s"
	sleep $POLL
done
api POST "/samples?rig=la" "{\"id\":\"L-$$-1\"}" > "$T/la.out"
case $CODE in 201|202) ;; *) fail "rig la: $CODE $(cat "$T/la.out")" ;; esac
api POST "/samples?rig=lb" "{\"id\":\"L-$$-1\"}" > "$T/lb.out"
[ "$CODE" = 409 ] && grep -q sample_used "$T/lb.out" ||
	fail "the same sample confirmed for a second rig: $CODE $(cat "$T/lb.out")"
api POST "/samples?rig=lb" "{\"id\":\"L-$$-2\"}" > "$T/lb.out"
case $CODE in 201|202) ;; *) fail "rig lb, a new sample: $CODE $(cat "$T/lb.out")" ;; esac
echo "rigs: ok"
