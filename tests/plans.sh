#!/bin/sh
# plans.sh -- plans checked against the rig and motion as planned, with
# real processes (issue 16): a rig states its limits and a campaign it
# cannot run is refused at submission (422 naming the limit); 1 mm strokes
# at 4 mm/s insert 70 mm in 70 s of rig time (+- 1%); an unnamed campaign
# is named after what it runs; a paced simulator keeps its pace after the
# daemon idled and after a pause (it never runs flat out to catch up).
# resources: dds 172-173; http 18621-18622
set -eu
. "$(dirname "$0")/lib.sh"
DOMAIN=172
PORT=18621
DB="$T/plans/probed.db"; mkdir -p "$T/plans"

echo "== limits: a stroke beyond the rig's lead limit"
start_sim SIM --max-lead 3 --seed 2
start_daemon
wait_status 60 '"kind":"simulated"'
api POST /campaigns '{"methods":[{"method":"reciprocal","speed_mm_s":4,
    "stroke_mm":5}],"repeats":1}' > "$T/out"
[ "$CODE" = 422 ] || fail "a 5 mm stroke on a 3 mm rig: $CODE $(cat "$T/out")"
grep -q '3.0 mm lead limit' "$T/out" || fail "the 422 names the limit: $(cat "$T/out")"
[ "$(q "SELECT count(*) FROM campaigns")" = 0 ] || fail "refused, yet queued"

echo "== 1 mm strokes at 4 mm/s: 70 mm in 70 s"
api POST /campaigns '{"methods":[{"method":"reciprocal","speed_mm_s":4,
    "stroke_mm":1}],"repeats":1,"hold_s":1}' >/dev/null
[ "$CODE" = 201 ] || fail "submit: $CODE"
[ "$(q "SELECT name FROM campaigns")" = "reciprocal 4 mm/s x 1 mm, 70 mm" ] ||
	fail "an unnamed campaign's name: $(q "SELECT name FROM campaigns")"
completes 120
s=$(q "SELECT (t_hold_ns - t_insert_ns) / 1e9 FROM trials")
echo "   inserted in $s s of rig time"
awk -v s="$s" 'BEGIN { exit !(s >= 69.3 && s <= 70.7) }' ||
	fail "70 mm at 4 mm/s in 1 mm strokes took $s s (70 +- 1%)"
kill "$DAEMON" "$SIM"; wait "$DAEMON" 2>/dev/null || true
cleanup; pids=

echo "== pace after idle and after a pause"
DB="$T/pace/probed.db"; mkdir -p "$T/pace"
PORT=$((PORT + 1)); DOMAIN=$((DOMAIN + 1))
start_sim SIM --pace 5 --seed 2
start_daemon
wait_status 60 '"kind":"simulated"'
LONG='{"methods":[{"method":"direct","speed_mm_s":1}],"depth_mm":20,
    "repeats":2,"hold_s":5}'
# the highest pace /status reports while the rig moves, over $1 s
max_pace() {
	_end=$(( $(date +%s) + $1 )); _max=0
	while [ "$(date +%s)" -lt $_end ]; do
		_p=$(status | sed -n 's/.*"pace":\([0-9.e+-]*\).*/\1/p')
		[ -n "$_p" ] && _max=$(awk -v a="$_max" -v b="$_p" \
		    'BEGIN { print (b > a ? b : a) }')
		sleep 0.2
	done
	echo "$_max"
}
echo "   idle 20 s"
sleep 20
api POST /campaigns "$LONG" >/dev/null
wait_status 60 '"phase":"insert"'
p=$(max_pace 3)
echo "   pace after idle: up to $p"
awk -v p="$p" 'BEGIN { exit !(p > 0 && p <= 7.5) }' ||
	fail "after 20 s idle the simulator ran at pace $p, not 5"
api POST /campaigns/1/pause >/dev/null
wait_status 60 '"state":"paused"'
sleep 5
api POST /campaigns/1/resume >/dev/null
[ "$CODE" = 200 ] || fail "resume: $CODE"
wait_status 60 '"phase":"insert"'
p=$(max_pace 3)
echo "   pace after a pause: up to $p"
awk -v p="$p" 'BEGIN { exit !(p > 0 && p <= 7.5) }' ||
	fail "after a pause the simulator ran at pace $p, not 5"
echo "plans: ok"
