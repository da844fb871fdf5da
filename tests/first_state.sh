#!/bin/sh
# first_state.sh -- a lock-step rig whose first state the daemon never got
# (a state is volatile: one written before the daemon's reader matched the
# rig's writer is lost) still runs a campaign: the daemon grants it 1 ms
# to state its clock (daemon/grant.c (4)).  probesim --break announce
# writes no state at start nor at a new session, so only that grant can
# bring one.  DDS domain 197, HTTP port 18697.
# resources: dds 197; http 18697
set -eu
. "$(dirname "$0")/lib.sh"
DOMAIN=197
PORT=18697
DB="$T/probed.db"
printf '%s' '{"name":"first state","methods":[{"method":"direct",
    "speed_mm_s":2}],"depth_mm":5,"repeats":1,"hold_s":1}' > "$T/camp.json"
start_sim SIM --seed 5 --break announce
start_daemon --campaign "$T/camp.json"
wait_for 120 "SELECT count(*) FROM trials WHERE status = 'completed'" 1
grep -q "no state from the rig yet: 1 ms of time granted" "$T/probed.log" ||
	fail "the campaign ran, but not through the daemon's 1 ms grant"
echo "first_state: ok"
