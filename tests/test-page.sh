#!/bin/sh
# test-page.sh -- the operator console in headless Chromium against real
# daemons (playwright-core driving /usr/bin/chromium):
#  - tests/api/page.mjs: the finished campaign's plots and summary have
#    data, and the live force plot fills from GET /events while a campaign
#    runs (DDS domain 48, port 18148);
#  - tests/api/console.mjs: a campaign submitted, paused, resumed, a safety
#    stop acknowledged and the campaign aborted, all by clicks in the page,
#    on a second daemon running the simulator in real time with a 0.09 N
#    force limit that the direct trial exceeds (DDS domain 58, port 18158);
#    then a hardware-like rig (probesim --hardware-like --pace 20): its
#    loading phase is a prompt and the page's sample form confirms the
#    sample, and probectl status asks for it too (DDS domain 68, port
#    18168);
#  - tests/api/lab.mjs: a lab of three rigs (--sim --rig a,b,c, paced): one
#    row per rig, a campaign on every rig, the lab-wide stop clicked (DDS
#    domain 229, port 18670).
# PAGE_SHOT=prefix keeps screenshots (prefix.png, prefix-alarm.png,
# prefix-end.png, prefix-loading.png).
# resources: dds 48 58 68 229; http 18148 18158 18168 18670
set -eu
. "$(dirname "$0")/api/daemon.sh"

command -v chromium >/dev/null || api_fail "chromium is not installed (.ci/install-deps)"
api_npm
api_start 18148 48
cd "$API_TOP/tests/api"
# shellcheck disable=SC2086
node page.mjs --url "$API_URL" --token-file "$API_TOKEN_FILE" \
    ${PAGE_SHOT:+--shot "$PAGE_SHOT.png"} || api_fail "the page"

# The console: its own daemon, paced, with a low force limit.
C="$API_DIR/console"
mkdir -p "$C"
"$BUILD/probed" --sim --realtime --force-limit 0.09 --db "$C/p.db" \
    --http 127.0.0.1:18158 --domain 58 --token-file "$C/token" \
    > "$C/probed.log" 2>&1 &
API_PIDS="$API_PIDS $!"
wait_up http://127.0.0.1:18158/status '"idle"' 60 \
    "the console's daemon did not come up (see $C/probed.log)"
H="$API_DIR/hardware"
mkdir -p "$H"
"$BUILD/probesim" --hardware-like --pace 20 --seed 11 --domain 68 \
    > "$H/probesim.log" 2>&1 &
API_PIDS="$API_PIDS $!"
"$BUILD/probed" --db "$H/p.db" --http 127.0.0.1:18168 --domain 68 \
    --token-file "$H/token" > "$H/probed.log" 2>&1 &
API_PIDS="$API_PIDS $!"
wait_up http://127.0.0.1:18168/status '"hardware"' 60 \
    "the hardware-like rig did not come up (see $H)"
# probectl says the same: the loading phase asks for a sample
ctl() { "$BUILD/probectl" --url http://127.0.0.1:18168 --token-file "$H/token" "$@"; }
echo '{"name":"ctl hw","repeats":1,"hold_s":1,"depth_mm":5,"methods":[{"method":"direct"}]}' |
    ctl campaign submit - > /dev/null || api_fail "probectl campaign submit (hardware)"
end=$(( $(date +%s) + 60 ))
until ctl status > "$H/status.txt" && grep -q 'loading' "$H/status.txt"; do
	[ "$(date +%s)" -gt $end ] && { cat "$H/status.txt"; api_fail "probectl: no loading phase in 60 s"; }
	sleep 0.1
done
for w in 'why: trial 1 waits for a new sample' \
    'next: put a fresh sample in the box, then probectl sample confirm'; do
	grep -q "$w" "$H/status.txt" ||
		{ cat "$H/status.txt"; api_fail "probectl status: no sample prompt"; }
done
ctl campaign abort 1 > /dev/null || api_fail "probectl campaign abort (hardware)"
end=$(( $(date +%s) + 60 ))
until ctl status | grep -q '^idle'; do
	[ "$(date +%s)" -gt $end ] && api_fail "hardware daemon not idle 60 s after the abort"
	sleep 0.1
done
# shellcheck disable=SC2086
node console.mjs --url http://127.0.0.1:18158 --token-file "$C/token" \
    --hw-url http://127.0.0.1:18168 --hw-token-file "$H/token" \
    ${PAGE_SHOT:+--shot "$PAGE_SHOT"} || api_fail "the console (see $C and $H)"

# A lab: three rigs in one daemon.
L="$API_DIR/lab"
mkdir -p "$L"
"$BUILD/probed" --sim --pace 20 --rig a,b,c --db "$L/p.db" \
    --http 127.0.0.1:18670 --domain 229 --token-file "$L/token" \
    > "$L/probed.log" 2>&1 &
API_PIDS="$API_PIDS $!"
wait_up http://127.0.0.1:18670/rigs '"id":"c","kind":"simulated"' 60 \
    "the lab's daemon did not come up (see $L/probed.log)"
# shellcheck disable=SC2086
node lab.mjs --url http://127.0.0.1:18670 --token-file "$L/token" \
    ${PAGE_SHOT:+--shot "$PAGE_SHOT-lab.png"} || api_fail "the lab's console (see $L)"
echo "ok"
