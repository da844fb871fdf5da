#!/bin/sh
# netns.sh -- issue 13: a rig on another host.  Two network namespaces
# joined by a veth pair stand for the daemon's host and a rig's host, each
# with its own address in the benchmarking range (198.18.0.0/15, inside the
# namespaces only); no loopback is shared.  probed runs in one with
# --dds-interface/--dds-peer (the shipped configuration with the interface
# and the peer replaced, no CYCLONEDDS_URI), probesim in the other, both
# with --dds-security and per-rig certificates (mkcerts --rig n1), and a
# short campaign runs across the link to completion (the database says so,
# and the rig side's veth counted the traffic).  The namespaces are removed
# whatever happens (trap), every wait is bounded.  Needs root and ip(8)
# (iproute2, `make deps-test`); without them it says so and exits 77 (a
# skip for tests/run-tests).  Namespaces probed-t-*, DDS domain 224.
set -eu
. "$(dirname "$0")/lib.sh"
if [ "$(id -u)" -ne 0 ] || ! command -v ip >/dev/null 2>&1; then
	echo "SKIP: netns.sh needs root and ip(8) (iproute2) to make network namespaces"
	exit 77
fi
NS_D=probed-t-d$$ NS_R=probed-t-r$$
ADDR_D=198.18.13.1 ADDR_R=198.18.13.2
DOMAIN=224 PORT=18644
nsclean() {
	cleanup
	ip netns del "$NS_D" 2>/dev/null || true
	ip netns del "$NS_R" 2>/dev/null || true
}
trap nsclean EXIT
trap 'exit 1' INT TERM

# --- two hosts and a wire ----------------------------------------------------------
ip netns add "$NS_D" || fail "ip netns add $NS_D"
ip netns add "$NS_R" || fail "ip netns add $NS_R"
ip link add "vd$$" netns "$NS_D" type veth peer name "vr$$" netns "$NS_R" ||
	fail "ip link add veth"
ip -n "$NS_D" addr add "$ADDR_D/24" dev "vd$$"
ip -n "$NS_R" addr add "$ADDR_R/24" dev "vr$$"
for ns in "$NS_D" "$NS_R"; do ip -n "$ns" link set lo up; done
ip -n "$NS_D" link set "vd$$" up
ip -n "$NS_R" link set "vr$$" up
_end=$(( $(date +%s) + 20 ))
until ip -n "$NS_D" link show "vd$$" | grep -q LOWER_UP &&
    ip -n "$NS_R" link show "vr$$" | grep -q LOWER_UP; do
	[ "$(date +%s)" -gt $_end ] && fail "the veth pair did not come up"
	sleep 0.2
done

# The HTTP API is on 127.0.0.1 of the daemon's host: lib.sh's curl goes there.
curl() { ip netns exec "$NS_D" curl "$@"; }

SEC="$T/sec"
protocol-defs/security/mkcerts "$SEC" --rig n1 >"$T/mkcerts.log" 2>&1 || fail "mkcerts"
unset CYCLONEDDS_URI || true

# --- the rig's host ---------------------------------------------------------------
ip netns exec "$NS_R" "$BUILD/probesim" --domain "$DOMAIN" --rig n1 \
    --dds-security "$SEC" --dds-interface "$ADDR_R" --dds-peer "$ADDR_D" \
    >>"$T/probesim.log" 2>&1 &
SIM=$!; pids="$pids $SIM"

# --- the daemon's host ------------------------------------------------------------
DB="$T/d/probed.db"; mkdir -p "$T/d"
ip netns exec "$NS_D" "$BUILD/probed" --domain "$DOMAIN" --db "$DB" \
    --http "127.0.0.1:$PORT" --rig-timeout 60 --rig n1 \
    --dds-security "$SEC" --dds-interface "$ADDR_D" --dds-peer "$ADDR_R" \
    >>"$T/probed.out" 2>>"$T/probed.log" &
DAEMON=$!; pids="$pids $DAEMON"
_end=$(( $(date +%s) + 60 ))
until curl -s -o /dev/null "http://127.0.0.1:$PORT/status"; do
	[ "$(date +%s)" -gt $_end ] && fail "probed did not start in 60 s"
	running "$DAEMON" || fail "probed exited"
	sleep 0.1
done
TOKEN=$(cat "$T/d/probed.token")
wait_status 60 '"rig":{"id":"n1"'

api POST /campaigns '{"name":"netns","methods":[{"method":"direct","speed_mm_s":2}],
    "depth_mm":10,"repeats":2,"hold_s":1}' >/dev/null
[ "$CODE" = 201 ] || [ "$CODE" = 202 ] || fail "POST /campaigns: $CODE"
wait_for 120 "SELECT status FROM campaigns ORDER BY id DESC LIMIT 1" completed
[ "$(q "SELECT count(*) FROM trials WHERE status = 'completed' AND rig_id = 'n1'")" = 2 ] ||
	fail "want 2 completed trials of rig n1: $(q "SELECT group_concat(status) FROM trials")"
[ "$(q "SELECT count(*) > 1000 FROM force_samples")" = 1 ] || fail "too few force samples"
rx=$(ip -n "$NS_R" -s -j link show "vr$$" | sed -n 's/.*"tx":{"bytes":\([0-9]*\).*/\1/p')
echo "netns: the rig's host sent ${rx:-?} bytes over the veth pair"
[ "${rx:-0}" -gt 100000 ] || fail "the rig's data did not cross the veth pair (${rx:-?} bytes)"
grep -q "talking to rig \"n1\"" "$T/probed.log" || fail "no rig n1 in the daemon's log"
echo "netns: ok"
