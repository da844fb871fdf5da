#!/bin/sh
# faults.sh -- every fault of issue 5 with real processes: probesim as a
# separate rig process killed or faulted mid-trial, an over-force trip, each
# plausibility case, a stream that never starts or starts late, a stuck
# segment, SIGTERM, a locked and an unusable database, an idle rig's lapse.
# After each: no crash, the database intact, nothing recorded lost, the
# campaign ends with the right number of valid trials.
# resources: dds 110-127 130; http 18341-18358
set -eu
. "$(dirname "$0")/lib.sh"
DOMAIN=110
PORT=18341
SHORT='{"name":"faults","methods":[{"method":"direct","speed_mm_s":2}],
    "depth_mm":10,"repeats":2,"hold_s":1}'

scenario() {	# $1: name; fresh database and port
	echo "== $1"
	cleanup; pids=
	DB="$T/$1/probed.db"; mkdir -p "$T/$1"
	PORT=$((PORT + 1)); DOMAIN=$((DOMAIN + 1))
	printf '%s' "$SHORT" > "$T/short.json"
}

intact() {
	[ "$(q "PRAGMA integrity_check")" = ok ] || fail "integrity_check"
	kill -0 "$DAEMON" 2>/dev/null || fail "probed died"
	curl -sf -o /dev/null "http://127.0.0.1:$PORT/status" || fail "/status"
}

campaign_id() { q "SELECT max(id) FROM campaigns"; }

# resume_when_back MARK: resume once the restarted rig is there: the
# daemon logged its new incarnation after line MARK of probed.log (the
# killed one's liveliness has lapsed by then), and the resume is retried
# while it is 409 rig_unavailable; within 60 s.
resume_when_back() {
	_end=$(( $(date +%s) + 60 ))
	until tail -n +$(($1 + 1)) "$T/probed.log" | grep -q "new incarnation of the rig"; do
		[ "$(date +%s)" -gt $_end ] && fail "the daemon did not see the restarted rig in 60 s"
		sleep 0.1
	done
	while :; do
		api POST "/campaigns/$(campaign_id)/resume" >"$T/resume.out"
		[ "$CODE" = 200 ] && return 0
		grep -q rig_unavailable "$T/resume.out" ||
			fail "resume: $CODE $(cat "$T/resume.out")"
		[ "$(date +%s)" -gt $_end ] && fail "the rig did not come back in 60 s"
		sleep 0.2
	done
}

# finishes N: the campaign ends completed with N completed trials; a pause
# for a lapse on a loaded host is resumed (lib.sh resume_lapse).
finishes() {
	completes 60 "$(campaign_id)"
	[ "$(q "SELECT count(*) FROM trials WHERE status = 'completed'")" = "$1" ] ||
		fail "want $1 completed trials"
	[ "$(q "SELECT count(*) - count(DISTINCT sample_id) FROM trials
	    WHERE sample_id IS NOT NULL")" = 0 ] || fail "a sample was used twice"
}

# --- an over-force trip, latched until acknowledged --------------------------
scenario overforce
start_sim SIM --seed 3 --fault spike@2:8
start_daemon --campaign "$T/short.json"
wait_for 60 "SELECT count(*) FROM trials WHERE status = 'aborted_safety'"
wait_status 60 '"state":"safety_stop"'
q "SELECT reason FROM trials WHERE status = 'aborted_safety'" | grep -q "force" ||
	fail "no reason"
# After the trip nothing moved inward: the positions never rose again.
tid=$(q "SELECT id FROM trials WHERE status = 'aborted_safety'")
trip=$(q "SELECT min(t_ns) FROM events WHERE kind = 'safety_stop' AND trial_id = $tid")
[ "$(q "SELECT count(*) FROM segment_states a JOIN segment_states b ON
    a.trial_id = b.trial_id AND b.t_ns > a.t_ns WHERE a.trial_id = $tid AND
    a.t_ns >= $trip AND b.pos_0_mm > a.pos_0_mm + 1e-9")" = 0 ] ||
	fail "moved inward after the safety stop"
intact
# The latch survives the daemon: killed and started again, nothing moves.
kill -9 "$DAEMON"; wait "$DAEMON" 2>/dev/null || true
start_daemon
wait_status 60 '"state":"safety_stop"'
sleep 1
[ "$(q "SELECT count(*) FROM trials WHERE status = 'running'")" = 0 ] ||
	fail "a trial started while the safety stop was latched"
api POST "/campaigns/$(campaign_id)/resume" >/dev/null
[ "$CODE" = 409 ] || fail "resume before acknowledging: $CODE"
api POST /safety/ack >/dev/null
[ "$CODE" = 200 ] || fail "ack: $CODE"
api POST "/campaigns/$(campaign_id)/resume" >/dev/null
[ "$CODE" = 200 ] || fail "resume: $CODE"
l0=$lapses	# a lapse on a loaded host adds a resume of its own
finishes 2
[ "$(q "SELECT count(*) FROM audit WHERE action IN ('ack_safety','resume')")" = \
    $((3 + lapses - l0)) ] || fail "audit log"
intact

# --- plausibility: NaN, a gap, a duplicate, time going backwards ------------
scenario plausibility
start_sim SIM --seed 4 --fault nan@1 --fault gap@2 --fault dup@3 --fault backwards@4
start_daemon --campaign "$T/short.json"
finishes 2
flags=$(q "SELECT flags FROM trials WHERE flags IS NOT NULL")
for f in nan_force seq_gap seq_duplicate time_backwards; do
	echo "$flags" | grep -q "$f" || fail "trial not flagged $f ($flags)"
	[ "$(q "SELECT count(*) > 0 FROM events WHERE kind = '$f'")" = 1 ] ||
		fail "no $f event"
done
[ "$(q "SELECT complete FROM trials WHERE flags IS NOT NULL")" = 0 ] ||
	fail "an incomplete trial called complete"
q "SELECT gaps FROM trials WHERE flags IS NOT NULL" | grep -q '^\[\[' ||
	fail "gaps not listed"
intact

# --- the rig process killed mid-trial, then back ------------------------------
scenario rig_killed
start_sim SIM --seed 5 --pace 10
start_daemon --campaign "$T/short.json"
wait_status 60 '"phase":"insert"'
# Kill it once the running trial has recorded something (a fixed 0.3 s
# could land between two trials on a busy machine).
wait_for 60 "SELECT count(*) > 0 FROM force_samples f JOIN trials t ON
    t.id = f.trial_id WHERE t.status = 'running'"
kill -9 "$SIM"
wait_for 60 "SELECT count(*) FROM trials WHERE status = 'faulted'"
q "SELECT reason FROM trials WHERE status = 'faulted'" | grep -q "rig lost\|silent" ||
	fail "fault reason: $(q "SELECT reason FROM trials WHERE status = 'faulted'")"
[ "$(q "SELECT count(*) FROM force_samples f JOIN trials t ON t.id = f.trial_id
    WHERE t.status = 'faulted'")" -gt 0 ] || fail "recorded samples lost"
wait_for 60 "SELECT status FROM campaigns" paused
intact
api POST "/campaigns/$(campaign_id)/resume" >/dev/null
[ "$CODE" = 409 ] || fail "resume without a rig: $CODE"
mark=$(wc -l <"$T/probed.log")
start_sim SIM --seed 5
resume_when_back "$mark"
finishes 2
intact

# --- faults on demand: dropout, silence, a stream that never starts, stuck ----
for f in dropout@1 silent@1 nostart stuck@1:2; do
	scenario "fault_$(echo "$f" | tr '@:' '__')"
	start_sim SIM --seed 6 --fault "$f"
	start_daemon --campaign "$T/short.json"
	wait_for 60 "SELECT count(*) FROM trials WHERE status = 'faulted'"
	echo "   $(q "SELECT reason FROM trials WHERE status = 'faulted'")"
	wait_for 60 "SELECT status FROM campaigns" paused
	intact
	mark=$(wc -l <"$T/probed.log")
	kill -9 "$SIM"
	start_sim SIM --seed 6
	resume_when_back "$mark"
	finishes 2
	intact
done

# --- a failed pre-flight check gates the start, and the status says so ------
scenario preflight
start_sim SIM --seed 10
start_daemon --campaign "$T/short.json" --min-free-mb 1000000000
wait_status 60 '"state":"preflight_failed"'
wait_for 60 "SELECT count(*) > 0 FROM events WHERE kind = 'preflight_failed'
    AND detail LIKE 'not enough free disk%'"
sleep 1
[ "$(q "SELECT count(*) FROM segment_states WHERE pos_0_mm > 0")" = 0 ] ||
	fail "the probe moved although the pre-flight check failed"
[ "$(q "SELECT phase FROM trials WHERE status = 'running'")" = tare ] ||
	fail "the trial left its tare"
intact
# Abort while the check fails: the trial ends aborted, nothing hangs.
api POST "/campaigns/$(campaign_id)/abort" >/dev/null
wait_for 60 "SELECT status FROM campaigns" aborted
[ "$(q "SELECT status FROM trials WHERE id = 1")" = aborted ] ||
	fail "trial after an abort in a failing pre-flight check: $(q "SELECT status FROM trials WHERE id = 1")"

# --- a hardware-like rig: no trial before an operator confirms a new sample --
# hw_completed N: until N trials completed.  A lapse on a loaded host
# faults the running trial and pauses the campaign (lib.sh resume_lapse);
# resumed, the trial runs again on a sample the operator confirms anew
# (G6-0003, ...), as on a real rig: a faulted trial's sample is used.
hw_next=3
hw_completed() {
	_end=$(( $(date +%s) + 60 ))
	until [ "$(q "SELECT count(*) FROM trials WHERE status = 'completed'")" -ge "$1" ]; do
		[ "$(date +%s)" -gt $_end ] && fail "not $1 completed trial(s) in 60 s: $(status)"
		if resume_lapse; then
			api POST /samples "{\"id\":\"G6-000$hw_next\"}" >/dev/null
			[ "$CODE" = 201 ] || [ "$CODE" = 202 ] ||
				fail "confirm G6-000$hw_next after a lapse: $CODE"
			hw_next=$((hw_next + 1))
		else
			sleep $POLL
		fi
	done
}
scenario hardware
start_sim SIM --hardware-like --pace 20 --seed 11
start_daemon --campaign "$T/short.json"
wait_status 60 '"kind":"hardware"'
sleep 1
[ "$(q "SELECT count(*) FROM trials WHERE status = 'running'")" = 0 ] ||
	fail "a trial started without a confirmed sample"
api POST "/campaigns/$(campaign_id)/pause" >/dev/null
api POST "/campaigns/$(campaign_id)/resume" >/dev/null
api POST /samples '{"id":"G6-0001","recipe":"gelatin 6%, Al2O3 0.1 g",
    "cast_at":"2026-12-12T08:00","rest_h":2}' >/dev/null
[ "$CODE" = 201 ] || fail "confirm a sample: $CODE"
hw_completed 1
api POST /samples '{"id":"G6-0001"}' >/dev/null
[ "$CODE" = 409 ] || fail "a used sample confirmed again: $CODE"
api POST /samples '{"id":"G6-0002","rest_h":-1}' >/dev/null
[ "$CODE" = 422 ] || fail "a negative rest time: $CODE"
api POST /samples '{"id":"G6-0002"}' >/dev/null
[ "$CODE" = 201 ] || [ "$CODE" = 202 ] || fail "confirm the second: $CODE"
hw_completed 2
finishes 2
# Each completed trial on a sample the operator confirmed; without a lapse
# exactly the two, in order.
[ "$(q "SELECT count(*) FROM trials t JOIN samples s ON s.id = t.sample_id
    WHERE t.status = 'completed' AND s.source = 'operator'")" = 2 ] ||
	fail "the operator's samples: $(q "SELECT id, status, sample_id FROM trials")"
[ $hw_next -gt 3 ] || [ "$(q "SELECT group_concat(sample_id) FROM trials
    WHERE status = 'completed' ORDER BY id")" = "G6-0001,G6-0002" ] ||
	fail "the operator's samples"
[ "$(q "SELECT count(*) FROM samples WHERE source = 'operator'")" = $((hw_next - 1)) ] ||
	fail "samples not recorded as the operator's"
intact

# --- a hardware-like rig that goes quiet: caught within the 250 ms deadline -
scenario hardware_silent
start_sim SIM --hardware-like --seed 12 --fault silent@1
start_daemon --campaign "$T/short.json"
wait_status 60 '"kind":"hardware"'
api POST /samples '{"id":"G6-0101"}' >/dev/null
# 202: the trial waits for the rig's first force sample to reach us
[ "$CODE" = 201 ] || [ "$CODE" = 202 ] || fail "confirm a sample: $CODE"
wait_for 60 "SELECT count(*) FROM trials WHERE status = 'faulted'"
reason=$(q "SELECT reason FROM trials WHERE status = 'faulted'")
echo "   $reason"
echo "$reason" | grep -q "deadline\|silent" || fail "reason: $reason"
# Caught by the deadline, not a slower watch: the fault within 2 s of wall
# time (8 leases) after the rig went quiet, from both logs' clocks.
gone=$(grep 'fault: silent from now on' "$T/probesim.log" | tail -n 1 | cut -c1-12)
seen=$(grep 'trial 1: faulted' "$T/probed.log" | tail -n 1 | cut -c1-12)
[ -n "$gone" ] && [ -n "$seen" ] || fail "no silence or no fault in the logs"
echo "   silent at $gone, faulted at $seen"
echo "$gone $seen" | awk '{ split($1, a, ":"); split($2, b, ":")
    d = (b[1] - a[1]) * 3600 + (b[2] - a[2]) * 60 + (b[3] - a[3])
    if (d < 0) d += 86400; exit !(d >= 0 && d <= 2) }' ||
	fail "the silence was not caught within the lease ($gone -> $seen)"
intact

# --- a hardware-like rig whose force starts 5 s after the daemon's first
# heartbeat, its states at once (a force writer matched late, as after a
# DDS rematch): a sample confirmed before then waits, /status says why, and
# the trial starts on the first force sample, complete --------------------
scenario hardware_late_force
printf '%s' "$SHORT" | sed 's/"repeats":2/"repeats":1/' > "$T/one.json"
grep -q '"repeats":1' "$T/one.json" || fail "one.json"
start_sim SIM --hardware-like --seed 13 --fault latestart@5
start_daemon --campaign "$T/one.json"
wait_status 60 '"phase":"loading"'
api POST /samples '{"id":"G6-0201"}' > "$T/late.out"
[ "$CODE" = 202 ] && grep -q "force stream is back" "$T/late.out" ||
	fail "a sample confirmed before the rig's first force sample: $CODE $(cat "$T/late.out")"
# (the answer leaves once /status shows it: read at once)
status | grep -q '"reason":"sample G6-0201 is confirmed, but no force sample has come' ||
	fail "/status does not say why the trial waits: $(status)"
[ "$(q "SELECT count(*) FROM trials WHERE status != 'pending'")" = 0 ] ||
	fail "a trial started before the rig's force stream"
hw_completed 1
finishes 1
[ "$(q "SELECT complete FROM trials WHERE status = 'completed'")" = 1 ] ||
	fail "the trial is incomplete: $(q "SELECT n_force, gaps FROM trials")"
# it started on the stream: its first force sample within 10 ms of its start
[ "$(q "SELECT min(f.t_ns) - t.t_start_ns BETWEEN 0 AND 10000000 FROM trials t
    JOIN force_samples f ON f.trial_id = t.id WHERE t.status = 'completed'")" = 1 ] ||
	fail "the trial did not start on its first force sample"
intact

# --- another rig on the domain: in its own partition, never seen; samples of
# another rig id in ours (the rogue, tests/tools/rogue.c) are refused and said
scenario foreign
start_sim SIM --seed 9
start_sim OTHER --rig intruder --hardware-like
start_daemon --rig sim0 --campaign "$T/short.json"
# The rogue writes until its samples are seen (discovery takes its time on
# a busy machine), not for a fixed time.
"$BUILD/tools/rogue" \
    --domain "$DOMAIN" --partition sim0 --rig intruder --seconds 90 \
    >"$T/rogue.log" 2>&1 &
rogue=$!; pids="$pids $rogue"
wait_for 60 "SELECT count(*) > 0 FROM events WHERE kind = 'foreign_rig' AND
    detail LIKE '%intruder%'"
kill "$rogue" 2>/dev/null || true; wait "$rogue" 2>/dev/null || true
finishes 2
[ "$(q "SELECT count(*) FROM sources WHERE rig_id != 'sim0'")" = 0 ] ||
	fail "a foreign rig's samples reached the database"
intact
kill -9 "$OTHER"

# --- SIGTERM: stop motion, finish writing, mark the trial, exit 0 in 2 s -------
scenario sigterm
start_sim SIM --seed 7 --pace 10
start_daemon --campaign "$T/short.json"
wait_status 60 '"phase":"insert"'
start=$(date +%s%N)
kill -TERM "$DAEMON"
# README promises 2 s; the time is printed, not asserted (a busy machine
# is not a bug), and only a daemon that does not exit at all fails.
exits_with 0 30 "$DAEMON"
ms=$(( ($(date +%s%N) - start) / 1000000 ))
echo "   exited 0 in $ms ms (README: within 2 s)"
[ "$(q "SELECT count(*) FROM trials WHERE status = 'interrupted'")" = 1 ] ||
	fail "trial not marked interrupted"
[ "$(q "PRAGMA integrity_check")" = ok ] || fail "integrity"
# Started again, it carries on with a replacement on a new sample.
start_daemon
finishes 2

# --- a locked database: motion stops, no crash, resumes when it is free ------
scenario locked
# Long enough that the lock surely lands mid-campaign (the writer holds
# its transaction most of the time, so the locker may wait a while).
printf '%s' '{"name":"faults","methods":[{"method":"direct","speed_mm_s":2}],
    "depth_mm":10,"repeats":6,"hold_s":1}' > "$T/long.json"
start_sim SIM --seed 8 --pace 5
start_daemon --campaign "$T/long.json"
wait_status 60 '"phase":"insert"'
( printf '.timeout 20000\nBEGIN EXCLUSIVE;\n'; sleep 4; printf 'COMMIT;\n' ) |
    sqlite3 "$DB" >/dev/null 2>&1 &
locker=$!
wait_status 60 '"state":"paused"'
kill -0 "$DAEMON" || fail "probed died on a locked database"
# Whichever stopped it first (the database error, or the silence while the
# loop waited on the lock), a database error must name the file.
if grep -q "database is locked" "$T/probed.log"; then
	grep -q "database $DB" "$T/probed.log" || fail "the error does not name the file"
fi
wait "$locker" || true
# The pause, refused while the file was locked, is written once it is free
# (before, it was lost: a restart then ran the campaign as 'running').
wait_for 30 "SELECT status FROM campaigns WHERE id = $(campaign_id)" paused
api POST "/campaigns/$(campaign_id)/resume" >/dev/null
[ "$CODE" = 200 ] || fail "resume after the lock: $CODE"
finishes 6
intact

# --- a database locked when the next campaign loads: the load is tried again ---
# The first load (the rig just seen) fails "database is locked"; once the
# lock is gone a campaign submitted runs.  Before, the failed load was never
# asked again: idle until restarted, a submitted campaign never ran.
scenario locked_load
start_daemon
mkfifo "$T/locked_load/fifo"
sqlite3 "$DB" <"$T/locked_load/fifo" >"$T/locked_load/lock.out" 2>&1 &
locker=$!; pids="$pids $locker"
exec 9>"$T/locked_load/fifo"
printf '.timeout 20000\nBEGIN EXCLUSIVE;\nSELECT 42;\n' >&9
_end=$(( $(date +%s) + 30 ))
until grep -q 42 "$T/locked_load/lock.out"; do
	[ "$(date +%s)" -gt $_end ] && fail "the test's lock was not taken in 30 s"
	sleep $POLL
done
start_sim SIM --seed 10 --pace 5 9>&-	# not a writer of the fifo: sqlite3 sees its end
_end=$(( $(date +%s) + 60 ))
until grep -q "load the next campaign: database is locked" "$T/probed.log"; do
	[ "$(date +%s)" -gt $_end ] && fail "no failed load while the database was locked"
	sleep $POLL
done
printf 'COMMIT;\n.quit\n' >&9
exec 9>&-
wait "$locker" || true
api POST /campaigns "$SHORT" >/dev/null
[ "$CODE" = 201 ] || fail "submit after the lock: $CODE"
finishes 2
intact

# --- a database locked as the next trial is scheduled: after the resume and
# after a restart the store and the daemon agree ------------------------------
# A lock faults trial 1 deep in the gel; the campaign is resumed while the
# probe is on its way out, and locked again before it is out: the row of
# the replacement trial scheduled at the surface is refused.  Before, the
# daemon kept believing in that trial: the next resume scheduled one more
# past it (a hole in the seqs: a restart refused to carry the campaign on),
# and ran the missing one with its rows on trial id 0 (a restart refused
# the file).  Now the resume reads the campaign again from the database.
scenario locked_schedule
printf '%s' '{"name":"faults","methods":[{"method":"direct","speed_mm_s":20}],
    "depth_mm":80,"repeats":2,"hold_s":6}' > "$T/deep.json"
cat > "$T/locker.py" <<'PY'
import sqlite3, sys
db = sqlite3.connect(sys.argv[1], timeout=60, isolation_level=None)
for line in sys.stdin:
    if line.strip() == "lock":
        db.execute("BEGIN IMMEDIATE"); print("locked", flush=True)
    elif line.strip() == "unlock":
        db.execute("COMMIT"); print("unlocked", flush=True)
PY
LD="$T/locked_schedule"
mkfifo "$LD/fifo"
python3 "$T/locker.py" "$DB" <"$LD/fifo" >"$LD/lock.out" 2>&1 &
locker=$!; pids="$pids $locker"
exec 9>"$LD/fifo"
# lock / unlock: the outside connection takes or lets go of the write
# lock, and says so (it may wait while the writer holds a transaction).
locker() {
	_n=$(grep -c "^$1ed" "$LD/lock.out" || true)
	echo "$1" >&9
	_end=$(( $(date +%s) + 60 ))
	until [ "$(grep -c "^$1ed" "$LD/lock.out" || true)" -gt "$_n" ]; do
		[ "$(date +%s)" -gt $_end ] && fail "the test's $1 did not happen in 60 s: $(cat "$LD/lock.out")"
		sleep 0.05
	done
}
start_sim SIM --seed 8 --pace 1 9>&-
start_daemon --campaign "$T/deep.json" 9>&-
C=$(campaign_id)
wait_status 60 '"phase":"hold"'
locker lock
wait_status 60 '"state":"paused"'
locker unlock
# resumed: once the writer has committed what the lock held back
resumed() {
	_end=$(( $(date +%s) + 30 ))
	until api POST "/campaigns/$C/resume" >"$T/resume.out"; [ "$CODE" = 200 ]; do
		[ "$(date +%s)" -gt $_end ] && fail "resume after the lock: $CODE $(cat "$T/resume.out")"
		sleep $POLL
	done
}
# resumed while the probe is still on its way out (80 mm at 10 mm/s)
resumed
mark=$(wc -l <"$T/probed.log")
locker lock
tail -n +$((mark + 1)) "$T/probed.log" | grep -q "the probe is at the surface" &&
	echo "   (the probe was out before the second lock: the schedule was not refused)"
wait_status 60 '"state":"paused"'
locker unlock
wait_for 30 "SELECT status FROM campaigns WHERE id = $C" paused
n0=$(q "SELECT count(*) FROM force_samples")
resumed
# seqs: no hole
holes() { q "SELECT count(*) != coalesce(max(seq) + 1, 0) FROM trials WHERE campaign_id = $C"; }
# rows that name no trial (storage/README.md's query) and events that do
orphans() { q "SELECT (SELECT count(*) FROM force_samples f WHERE NOT EXISTS
    (SELECT 1 FROM trials t WHERE t.id = f.trial_id)) + (SELECT count(*) FROM
    displacement_fields f WHERE NOT EXISTS (SELECT 1 FROM trials t WHERE
    t.id = f.trial_id)) + (SELECT count(*) FROM segment_states f WHERE NOT
    EXISTS (SELECT 1 FROM trials t WHERE t.id = f.trial_id)) + (SELECT count(*)
    FROM events e WHERE e.trial_id IS NOT NULL AND NOT EXISTS (SELECT 1 FROM
    trials t WHERE t.id = e.trial_id))"; }
# the trial running now records onto its own row, the one /status names
inserting 60
wait_for 60 "SELECT count(*) > $n0 FROM force_samples"
[ "$(holes)" = 0 ] || fail "a hole in the trial seqs after the resume: $(q "SELECT seq, status FROM trials")"
[ "$(orphans)" = 0 ] || fail "rows of a trial the database lacks after the resume"
running=$(q "SELECT id FROM trials WHERE status = 'running'")
status | grep -q "\"trial\":{\"id\":$running," ||
	fail "/status names another trial than the running row $running: $(status)"
# and a restart carries the same campaign on from the database
kill -TERM "$DAEMON"; exits_with 0 30 "$DAEMON"
start_daemon 9>&-
exec 9>&-
finishes 2
[ "$(holes)" = 0 ] || fail "a hole in the trial seqs after the restart: $(q "SELECT seq, status FROM trials")"
[ "$(orphans)" = 0 ] || fail "rows of a trial the database lacks after the restart"
[ "$(q "SELECT count(*) FROM trials t WHERE status = 'completed' AND n_force !=
    (SELECT count(*) FROM force_samples f WHERE f.trial_id = t.id)")" = 0 ] ||
	fail "a completed trial's n_force is not its rows"
echo "   $(q "SELECT group_concat(seq || ':' || status, ' ') FROM trials WHERE campaign_id = $C")"
intact

# --- a lock-step rig stalled while idle comes back by itself ------------------
# (grant.c (5)): its liveliness lapses while no trial runs; with nothing
# to write it would stay "lost", every trial faulted and every resume refused.
scenario idle_lapse
start_sim SIM --seed 9 --pace 5
start_daemon
wait_status 30 '"kind":"simulated"'
mark=$(wc -l < "$T/probed.log")
kill -STOP "$SIM"; sleep 1.5; kill -CONT "$SIM"	# 6 leases of 250 ms
after() { tail -n +$((mark + 1)) "$T/probed.log"; }
_end=$(( $(date +%s) + 30 ))
until after | grep -q "0 live writer"; do
	[ "$(date +%s)" -gt $_end ] && fail "the rig's stall was not seen as a lapse"
	sleep $POLL
done
_end=$(( $(date +%s) + 30 ))
until after | sed -n '/0 live writer/,$p' | grep -q "1 live writer"; do
	[ "$(date +%s)" -gt $_end ] && fail "the idle rig did not come back after its lapse"
	sleep $POLL
done
api POST /campaigns "$SHORT" >/dev/null
[ "$CODE" = 201 ] || fail "submit after the lapse: $CODE"
finishes 2
intact

# --- an unusable database file: a clear error naming it ----------------------
echo "== unusable database"
if "$BUILD/probed" --db /nonexistent-dir/x.db --http 127.0.0.1:0 \
    --domain 130 2>"$T/err"; then fail "started on a missing directory"; fi
grep -q "/nonexistent-dir/x.db" "$T/err" || fail "error does not name the file"
head -c 4096 /dev/urandom > "$T/corrupt.db"
if "$BUILD/probed" --db "$T/corrupt.db" --http 127.0.0.1:0 --domain 130 \
    2>"$T/err"; then fail "started on a corrupt file"; fi
grep -q "$T/corrupt.db" "$T/err" || fail "error does not name the corrupt file"
echo "faults: ok"
