#!/bin/sh
# security.sh -- issue 7, DDS: the secure mode (--dds-security DIR) with
# real processes.  protocol-defs/security/mkcerts makes a CA, the daemon's
# and a rig's identities and the signed documents; probesim and probed run a
# short campaign in secure mode while a rogue participant (tests/tools/
# rogue.c), first without credentials, then with the rig's identity, tries
# to steer the rig and (without credentials) to inject samples.  The rig never moves for it (no
# segment beyond the campaign's depth + 2 mm), none of its samples reaches
# the database (no 99 N force, no ROGUE sample, one writer per topic), and
# the campaign completes.  A control run without security shows the rogue
# can do harm there (it reads the heartbeats and writes commands), so the
# test can fail.
# resources: dds 150-151; http 18510-18511
set -eu
. "$(dirname "$0")/lib.sh"
DOMAIN=150
PORT=18510
SEC="$T/sec"
CAMP='{"name":"secure","methods":[{"method":"direct","speed_mm_s":2}],
    "depth_mm":10,"repeats":3,"hold_s":2}'

rogue() { "$BUILD/tools/rogue" "$@"; }

protocol-defs/security/mkcerts "$SEC" >"$T/mkcerts.log" 2>&1 || fail "mkcerts"
for f in ca.pem governance.p7s permissions.p7s daemon/cert.pem rig/key.pem; do
	[ -s "$SEC/$f" ] || fail "mkcerts made no $f"
done
openssl smime -verify -in "$SEC/permissions.p7s" -CAfile "$SEC/ca.pem" \
    -out /dev/null 2>/dev/null || fail "permissions.p7s does not verify"

# --- a bad option is a one-line error ----------------------------------------
"$BUILD/probed" --dds-security "$T/none" --db "$T/x.db" 2>"$T/err" &&
	fail "probed accepted a missing security dir"
grep -q "missing" "$T/err" || fail "no reason for a missing dir: $(cat "$T/err")"

# --- secure mode: a campaign while rogues attack -------------------------------
echo "== secure"
DB="$T/secure/probed.db"; mkdir -p "$T/secure"
start_sim SIM --dds-security "$SEC"
start_daemon --dds-security "$SEC"
printf '%s' "$CAMP" > "$T/c.json"
api POST /campaigns "$CAMP" >/dev/null
[ "$CODE" = 201 ] || [ "$CODE" = 202 ] || fail "POST /campaigns: $CODE"
rogue --domain "$DOMAIN" --seconds 4 >"$T/rogue1.log" 2>&1
rogue --domain "$DOMAIN" --seconds 4 \
    --dds-security "$SEC" --commands-only >"$T/rogue2.log" 2>&1
cat "$T/rogue1.log" "$T/rogue2.log"
grep -q "heartbeats 0 " "$T/rogue1.log" ||
	fail "the rogue without credentials read the daemon's heartbeats"
grep -q "writer probe_segment_command: .*Not Allowed" "$T/rogue2.log" ||
	fail "the rig's identity was allowed a command writer"
completes 90
[ "$(q "SELECT count(*) FROM trials WHERE status = 'completed'")" = 3 ] ||
	fail "want 3 completed trials"
q "SELECT max(max(pos_0_mm), max(pos_1_mm), max(pos_2_mm), max(pos_3_mm))
    FROM segment_states" >"$T/maxpos"
awk '{ exit !($1 <= 12.0) }' "$T/maxpos" || fail "a segment moved to $(cat "$T/maxpos") mm"
[ "$(q "SELECT count(*) FROM force_samples WHERE force_n > 14.7")" = 0 ] ||
	fail "a forged 99 N force sample was recorded"
[ "$(q "SELECT count(*) FROM displacement_fields WHERE x_5_3 >= 99")" = 0 ] ||
	fail "a forged displacement field was recorded"
[ "$(q "SELECT count(*) FROM samples WHERE id LIKE 'ROGUE%'")" = 0 ] ||
	fail "the rogue's sample id reached the database"
[ "$(q "SELECT count(*) FROM events WHERE detail LIKE '%ROGUE%'")" = 0 ] ||
	fail "the rogue's sample id reached the events"
q "SELECT count(DISTINCT writer) FROM sources" >"$T/nsrc"
[ "$(cat "$T/nsrc")" -le 4 ] || fail "$(cat "$T/nsrc") writers recorded: a rogue's among them"
# both end cleanly (a secure participant's teardown once crashed probesim)
kill "$DAEMON" "$SIM" 2>/dev/null || true
exits_with 0 60 "$DAEMON"
exits_with 0 60 "$SIM"

# --- control: without security the same rogue reaches the rig -------------------
echo "== control (no security)"
cleanup; pids=
DOMAIN=151 PORT=18511
DB="$T/plain/probed.db"; mkdir -p "$T/plain"
start_sim SIM
start_daemon
wait_status 60 '"rig":{"id":"sim0"'
rogue --domain "$DOMAIN" --seconds 8 >"$T/rogue3.log" 2>&1	# discovery takes its time on a busy machine
cat "$T/rogue3.log"
grep -Eq "heartbeats [1-9][0-9]* commands [1-9]" "$T/rogue3.log" ||
	fail "the control rogue could not read heartbeats: the test proves nothing"
echo "ok"
