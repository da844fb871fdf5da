#!/bin/sh
# vanish.sh -- issue 12, files that vanish or rot, with real processes and
# real files: the database deleted, then replaced, mid-campaign (motion
# stops, the campaign pauses, the error names the file, nothing more
# "completes", commands are refused); a file with 4 bytes flipped (refused
# at start, exit 2); a full disk (a small tmpfs: "disk full" and the path,
# a resume refused with 503 and audited once there is space again, then
# the campaign completes); ids never reused after queued campaigns are
# deleted.
# resources: dds 175
set -eu
. "$(dirname "$0")/lib.sh"
DOMAIN=175
LONG='{"name":"vanish","methods":[{"method":"direct","speed_mm_s":2}],
    "depth_mm":10,"repeats":6,"hold_s":1}'
printf '%s' "$LONG" > "$T/long.json"
MNT=
trap 'cleanup; [ -z "$MNT" ] || umount "$MNT" 2>/dev/null || umount -l "$MNT" 2>/dev/null || true' EXIT

# completed_after LINE: trials the log says completed after its line LINE.
completed_after() { tail -n +$(($1 + 1)) "$T/probed.log" | grep -c ": completed, " || true; }

for how in deleted replaced; do
	echo "== the database $how mid-campaign"
	DB="$T/$how/probed.db"; mkdir -p "$T/$how"
	start_daemon_any --sim --pace 5 --campaign "$T/long.json"
	wait_status 60 '"phase":"insert"'
	mark=$(wc -l <"$T/probed.log")
	if [ $how = deleted ]; then
		rm -f "$DB" "$DB-wal" "$DB-shm"
	else
		sqlite3 "$DB" "VACUUM INTO '$T/$how/copy.db'"
		mv "$T/$how/copy.db" "$DB"
	fi
	wait_status 60 '"state":"paused"'
	status | grep -q "database $DB" || fail "/status does not name the file: $(status)"
	tail -n +$((mark + 1)) "$T/probed.log" | grep "database $DB" | grep -q "$how" ||
		fail "no error naming the file and saying it was $how"
	echo "   $(tail -n +$((mark + 1)) "$T/probed.log" | grep -m 1 "database $DB")"
	sleep 3		# a window for the bug: trials "completing" into a dead file
	[ "$(completed_after "$mark")" = 0 ] || fail "trials completed after the file was $how"
	api POST "/campaigns/1/resume" >/dev/null
	[ "$CODE" = 503 ] || fail "resume on a $how database: $CODE"
	api POST /campaigns "$LONG" >/dev/null
	[ "$CODE" = 503 ] || fail "a submission on a $how database: $CODE"
	kill -TERM "$DAEMON"; exits_with 0 30 "$DAEMON"
done

echo "== a corrupt database (4 bytes flipped)"
DB="$T/rot/probed.db"; mkdir -p "$T/rot"
printf '{"methods":[{"method":"direct","speed_mm_s":20}],"depth_mm":5,"repeats":3,"hold_s":0}' > "$T/short.json"
"$BUILD/probed" --sim --once --db "$DB" --campaign "$T/short.json" --domain $DOMAIN \
    --http 127.0.0.1:0 >/dev/null 2>"$T/rot.log" || fail "the run that makes the file"
sqlite3 "$DB" "PRAGMA wal_checkpoint(TRUNCATE)" >/dev/null
root=$(q "SELECT rootpage FROM sqlite_master WHERE name = 'force_samples'")
psize=$(q "PRAGMA page_size")
python3 - "$DB" $(( (root - 1) * psize )) <<'PY'
import sys
f = open(sys.argv[1], "r+b"); f.seek(int(sys.argv[2])); b = f.read(4)
f.seek(int(sys.argv[2])); f.write(bytes(x ^ 0xFF for x in b)); f.close()
PY
rc=0; timeout 60 "$BUILD/probed" --sim --db "$DB" --domain $DOMAIN --http 127.0.0.1:0 \
    >/dev/null 2>"$T/err" || rc=$?
[ $rc = 2 ] || fail "a corrupt database: exit $rc, want 2 ($(cat "$T/err"))"
grep -q "$DB" "$T/err" && grep -q corrupt "$T/err" || fail "no clear message: $(cat "$T/err")"
[ "$(wc -l <"$T/err")" -le 3 ] || fail "the log grows on a corrupt file"
echo "   $(tail -n 1 "$T/err")"

echo "== ids never reused"
DB="$T/ids/probed.db"; mkdir -p "$T/ids"
start_daemon_any --sim --pace 1 --campaign "$T/long.json"
wait_status 60 '"phase":"insert"'
for i in 2 3 4; do
	api POST /campaigns '{"name":"q'$i'","repeats":2,"methods":[{"method":"direct","speed_mm_s":20}],"depth_mm":5,"hold_s":0}' >/dev/null
	[ "$CODE" = 201 ] || fail "queue $i: $CODE"
done
tmax=$(q "SELECT max(id) FROM trials"); emax=$(q "SELECT max(id) FROM events")
api DELETE /campaigns/4 >/dev/null; [ "$CODE" = 200 ] || fail "delete 4: $CODE"
api DELETE /campaigns/3 >/dev/null; [ "$CODE" = 200 ] || fail "delete 3: $CODE"
api POST /campaigns '{"name":"new","repeats":1,"methods":[{"method":"direct","speed_mm_s":20}],"depth_mm":5,"hold_s":0}' >"$T/new"
[ "$CODE" = 201 ] || fail "queue new: $CODE"
out=$(cat "$T/new")
echo "$out" | grep -q '"id": *5' || fail "a deleted id was reused: $out"
[ "$(q "SELECT coalesce(min(id) > $tmax, 1) FROM trials WHERE campaign_id = 5")" = 1 ] ||
	fail "trial ids of deleted campaigns were reused"
[ "$(q "SELECT coalesce(min(id) > $emax, 1) FROM events WHERE campaign_id = 5")" = 1 ] ||
	fail "event ids reused"
[ "$(q "SELECT count(*) FROM audit WHERE action = 'submit' AND campaign_id = 5")" = 1 ] ||
	fail "the new campaign's audit row"
[ "$(q "SELECT count(*) FROM audit WHERE action = 'submit' AND campaign_id IN (3, 4)")" = 0 ] ||
	fail "old audit rows point at a live campaign"
kill -TERM "$DAEMON"; exits_with 0 30 "$DAEMON"
# And across a restart: the sequence is in the file.
start_daemon_any --sim
api POST /campaigns '{"name":"after","repeats":1,"methods":[{"method":"direct","speed_mm_s":20}],"depth_mm":5,"hold_s":0}' >/dev/null
[ "$(q "SELECT max(id) FROM campaigns")" = 6 ] || fail "ids after a restart"
kill -TERM "$DAEMON"; exits_with 0 30 "$DAEMON"

echo "== a full disk (tmpfs)"
MNT="$T/small"; mkdir -p "$MNT"
mount -t tmpfs -o size=24m tmpfs "$MNT" || fail "cannot mount a tmpfs (root needed)"
DB="$MNT/probed.db"
start_daemon_any --sim --pace 5 --min-free-mb 0 --campaign "$T/long.json"
wait_status 60 '"phase":"insert"'
mark=$(wc -l <"$T/probed.log")
dd if=/dev/zero of="$MNT/fill" bs=64k >/dev/null 2>&1 || true	# until ENOSPC
wait_status 60 '"state":"paused"'
tail -n +$((mark + 1)) "$T/probed.log" | grep "database $DB" | grep -q "disk full" ||
	fail "no 'disk full' naming the file: $(tail -n +$((mark + 1)) "$T/probed.log" | grep -m 3 database)"
tail -n +$((mark + 1)) "$T/probed.log" | grep -q "cannot rollback" && fail "cannot rollback"
echo "   $(tail -n +$((mark + 1)) "$T/probed.log" | grep -m 1 "disk full")"
api POST /campaigns/1/resume >"$T/resume" 
echo "   resume while full: $CODE $(cat "$T/resume")"
[ "$CODE" = 503 ] || fail "a resume while the disk is full: $CODE, want 503"
grep -q "disk full" "$T/resume" || fail "the 503 does not say disk full"
rm -f "$MNT/fill"
wait_for 60 "SELECT count(*) FROM audit WHERE action = 'resume' AND result LIKE '503%'"
api POST /campaigns/1/resume >/dev/null
[ "$CODE" = 200 ] || fail "resume once there is space: $CODE"
completes 120 1
[ "$(q "SELECT count(*) FROM trials WHERE status = 'completed'")" = 6 ] || fail "6 completed trials"
[ "$(q "SELECT count(*) FROM audit WHERE action = 'resume'")" = $((2 + lapses)) ] || fail "both resumes audited"
[ "$(q "PRAGMA integrity_check")" = ok ] || fail "integrity"
kill -TERM "$DAEMON"; exits_with 0 30 "$DAEMON"
cleanup; pids=
umount "$MNT" && MNT=
echo "vanish: ok"
