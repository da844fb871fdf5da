#!/bin/sh
# rig_identity.sh -- issue 13: each rig's identity bound to its id.  mkcerts
# --rig a --rig b makes one identity per rig, each granted only its own
# partition (probed.rig.<id>).  The daemon drives rig a (probesim, secure)
# through a campaign while rig b, holding its own credentials (the rogue,
# tests/tools/rogue.c, --as b), forges rig a's rig status, state, force
# (99 N) and displacement: in a's partition, where it may create no writer
# (Not Allowed By Security), and in its own partition with rig_id "a", where
# nothing of it reaches rig a's link.  Nothing of it is recorded: no 99 N
# force, no ROGUE sample, no second writer, no "two rigs" refusal, and
# /status never shows the forged force.  A control with the shared rig
# grant (mkcerts without --rig: any rig identity may use every partition)
# runs the same forgery and it reaches the daemon (the forged rig status is
# seen and refused as a second rig, the forged force may show in /status
# and be recorded: the test prints what), so the test can fail.  DDS domains 222-223, HTTP ports 18642-18643.
# resources: dds 222-223; http 18642-18643
set -eu
. "$(dirname "$0")/lib.sh"
CAMP='{"name":"identity","methods":[{"method":"direct","speed_mm_s":2}],
    "depth_mm":10,"repeats":3,"hold_s":2}'

rogue() { "$BUILD/tools/rogue" --domain "$DOMAIN" "$@"; }
# watch: record /status's force until the file $T/stop exists
watch_force() {
	while [ ! -e "$T/stop" ]; do
		_f=$(status | sed -n 's/.*"last_force_n":\([0-9.e+-][0-9.e+-]*\).*/\1/p')
		[ -z "$_f" ] || printf '%s\n' "$_f"
		sleep 0.1
	done >"$T/forces"
}

# --- per-rig grants -------------------------------------------------------------
echo "== per-rig grants"
SEC="$T/sec"
protocol-defs/security/mkcerts "$SEC" --rig a --rig b >"$T/mkcerts.log" 2>&1 ||
	fail "mkcerts --rig a --rig b"
for f in rig-a/cert.pem rig-a/key.pem rig-b/cert.pem daemon/cert.pem; do
	[ -s "$SEC/$f" ] || fail "mkcerts made no $f"
done
[ ! -e "$SEC/rig" ] || fail "mkcerts --rig made the shared rig identity too"
openssl x509 -in "$SEC/rig-b/cert.pem" -noout -subject | grep -q "CN *= *probed-rig-b" ||
	fail "rig-b's certificate is not CN=probed-rig-b"
grep -q "<partition>probed.rig.b</partition>" "$SEC/permissions.xml" ||
	fail "no grant names the partition probed.rig.b"

DOMAIN=222 PORT=18642
DB="$T/grants/probed.db"; mkdir -p "$T/grants"
start_sim SIM --rig a --dds-security "$SEC"
start_daemon --rig a --dds-security "$SEC"
api POST /campaigns "$CAMP" >/dev/null
[ "$CODE" = 201 ] || [ "$CODE" = 202 ] || fail "POST /campaigns: $CODE"
# both forgeries while the campaign runs (what reaches a daemon is recorded
# as events and sources whether a trial runs or not)
rm -f "$T/stop"; watch_force & WATCH=$!; pids="$pids $WATCH"
rogue --dds-security "$SEC" --as b --rig a --partition b --seconds 6 \
    >"$T/rogue2.log" 2>&1 & R2=$!; pids="$pids $R2"
rogue --dds-security "$SEC" --as b --rig a --seconds 3 >"$T/rogue1.log" 2>&1
wait "$R2" || true
touch "$T/stop"; wait "$WATCH" 2>/dev/null || true
cat "$T/rogue1.log" "$T/rogue2.log"
for t in probe_rig_status probe_force probe_segment_state probe_displacement; do
	grep -q "writer $t: .*Not Allowed" "$T/rogue1.log" ||
		fail "rig b's identity was allowed a $t writer in rig a's partition"
done
grep -q "samples 0 " "$T/rogue1.log" || fail "rig b wrote into rig a's partition"
grep -Eq "samples [1-9]" "$T/rogue2.log" ||
	fail "rig b could not write in its own partition: the second forgery proves nothing"
completes 120
echo "per-rig: $(q "SELECT count(*) FROM force_samples") force rows of rig a recorded," \
    "$(wc -l <"$T/forces") /status readings during the forgery"
[ "$(q "SELECT count(*) FROM trials WHERE status = 'completed' AND rig_id = 'a'")" = 3 ] ||
	fail "want 3 completed trials of rig a"
[ "$(q "SELECT count(*) FROM force_samples WHERE force_n > 14.7")" = 0 ] ||
	fail "a forged 99 N force sample was recorded"
[ "$(q "SELECT count(*) FROM displacement_fields WHERE x_5_3 >= 99")" = 0 ] ||
	fail "a forged displacement field was recorded"
[ "$(q "SELECT count(*) FROM samples WHERE id LIKE 'ROGUE%'")" = 0 ] ||
	fail "the forged sample id reached the database"
[ "$(q "SELECT count(*) FROM events WHERE kind = 'foreign_rig' OR detail LIKE '%ROGUE%'")" = 0 ] ||
	fail "the forgery reached the daemon: $(q "SELECT detail FROM events WHERE kind = 'foreign_rig'")"
[ "$(q "SELECT count(DISTINCT writer) FROM sources")" -le 4 ] ||
	fail "a second writer was recorded for rig a"
awk '$1 + 0 > 14.7 { bad = 1 } END { exit bad }' "$T/forces" ||
	fail "/status showed the forged force"
[ -s "$T/forces" ] || fail "no /status was read during the forgery"
# both end cleanly (a secure participant's teardown once crashed probesim)
kill "$DAEMON" "$SIM" 2>/dev/null || true
exits_with 0 60 "$DAEMON"
exits_with 0 60 "$SIM"

# --- control: the shared rig grant lets the same forgery through ----------------
echo "== control (shared rig grant)"
cleanup; pids=
SEC2="$T/shared"
protocol-defs/security/mkcerts "$SEC2" >"$T/mkcerts2.log" 2>&1 || fail "mkcerts"
DOMAIN=223 PORT=18643
DB="$T/shared-db/probed.db"; mkdir -p "$T/shared-db"
start_sim SIM --rig a --dds-security "$SEC2"
start_daemon --rig a --dds-security "$SEC2"
api POST /campaigns "$CAMP" >/dev/null
rm -f "$T/stop"; watch_force & WATCH=$!; pids="$pids $WATCH"
rogue --dds-security "$SEC2" --rig a --seconds 10 >"$T/rogue3.log" 2>&1	# the handshakes take their time on a busy machine
touch "$T/stop"; wait "$WATCH" 2>/dev/null || true
cat "$T/rogue3.log"
grep -Eq "samples [1-9]" "$T/rogue3.log" ||
	fail "the shared identity could not write in rig a's partition"
# it reached the daemon: the forged status is seen as a second rig "a"
wait_for 30 "SELECT count(*) > 0 FROM events WHERE kind = 'foreign_rig'"
echo "control: $(q "SELECT detail FROM events WHERE kind = 'foreign_rig' LIMIT 1")"
echo "control: /status showed $(awk '$1 + 0 > 14.7' "$T/forces" | wc -l) forged force" \
    "readings; forged force rows recorded: $(q "SELECT count(*) FROM force_samples WHERE force_n > 14.7");" \
    "trials: $(q "SELECT group_concat(status) FROM trials")"
kill "$DAEMON" "$SIM" 2>/dev/null || true
exits_with 0 60 "$DAEMON"
exits_with 0 60 "$SIM"
echo "rig_identity: ok"
