#!/bin/sh
# netns.sh -- issue 13: rigs on other hosts.  Three network namespaces
# stand for the daemon's host and two rigs' hosts, each with its own
# address in the benchmarking range (198.18.0.0/15, inside the namespaces
# only), joined by veth pairs on a bridge in the daemon's namespace (a lab
# switch); no loopback is shared.  probed runs in one with
# --dds-interface/--dds-peer (the shipped configuration with the interface
# and the peers replaced, no CYCLONEDDS_URI), one probesim in each of the
# others, all with --dds-security and per-rig certificates (mkcerts --rig
# n1 --rig n2), and a short campaign split over both rigs runs across the
# links to completion (the database says so, and each rig's veth counted
# its traffic).  The namespaces are removed
# whatever happens (trap), every wait is bounded.  Needs root and ip(8)
# (iproute2, `make deps-test`); without them it says so and exits 77 (a
# skip for tests/run-tests).  Namespaces probed-t-*, DDS domain 224.
# resources: dds 224; http 18644
set -eu
. "$(dirname "$0")/lib.sh"
if [ "$(id -u)" -ne 0 ] || ! command -v ip >/dev/null 2>&1; then
	echo "SKIP: netns.sh needs root and ip(8) (iproute2) to make network namespaces"
	exit 77
fi
# Root in a container without CAP_NET_ADMIN cannot make namespaces: say so.
if ! ip netns add "probed-t-p$$" 2>"${TMPDIR:-/tmp}/netns-probe.$$"; then
	echo "SKIP: netns.sh cannot create a network namespace here:" \
	    "$(cat "${TMPDIR:-/tmp}/netns-probe.$$")"
	rm -f "${TMPDIR:-/tmp}/netns-probe.$$"
	exit 77
fi
ip netns del "probed-t-p$$"
rm -f "${TMPDIR:-/tmp}/netns-probe.$$"
NS_D=probed-t-d$$ NS_R=probed-t-r$$ NS_R2=probed-t-s$$
ADDR_D=198.18.13.1 ADDR_R=198.18.13.2 ADDR_R2=198.18.13.3
DOMAIN=224 PORT=18644
nsclean() {
	cleanup
	ip netns del "$NS_D" 2>/dev/null || true
	ip netns del "$NS_R" 2>/dev/null || true
	ip netns del "$NS_R2" 2>/dev/null || true
}
trap nsclean EXIT
trap 'exit 1' INT TERM

# --- three hosts and a switch ------------------------------------------------------
for ns in "$NS_D" "$NS_R" "$NS_R2"; do ip netns add "$ns" || fail "ip netns add $ns"; done
ip -n "$NS_D" link add "br$$" type bridge || fail "ip link add bridge"
ip -n "$NS_D" addr add "$ADDR_D/24" dev "br$$"
ip link add "vd$$" netns "$NS_D" type veth peer name "vr$$" netns "$NS_R" ||
	fail "ip link add veth"
ip link add "ve$$" netns "$NS_D" type veth peer name "vs$$" netns "$NS_R2" ||
	fail "ip link add veth"
ip -n "$NS_R" addr add "$ADDR_R/24" dev "vr$$"
ip -n "$NS_R2" addr add "$ADDR_R2/24" dev "vs$$"
for ns in "$NS_D" "$NS_R" "$NS_R2"; do ip -n "$ns" link set lo up; done
for v in "vd$$" "ve$$"; do
	ip -n "$NS_D" link set "$v" master "br$$"
	ip -n "$NS_D" link set "$v" up
done
ip -n "$NS_D" link set "br$$" up
ip -n "$NS_R" link set "vr$$" up
ip -n "$NS_R2" link set "vs$$" up
_end=$(( $(date +%s) + 20 ))
until ip -n "$NS_R" link show "vr$$" | grep -q LOWER_UP &&
    ip -n "$NS_R2" link show "vs$$" | grep -q LOWER_UP &&
    ip -n "$NS_D" link show "br$$" | grep -q LOWER_UP; do
	[ "$(date +%s)" -gt $_end ] && fail "the links did not come up"
	sleep 0.2
done

# The HTTP API is on 127.0.0.1 of the daemon's host: lib.sh's curl goes there.
curl() { ip netns exec "$NS_D" curl "$@"; }

SEC="$T/sec"
protocol-defs/security/mkcerts "$SEC" --rig n1 --rig n2 >"$T/mkcerts.log" 2>&1 || fail "mkcerts"
unset CYCLONEDDS_URI || true

# --- the rigs' hosts ---------------------------------------------------------------
ip netns exec "$NS_R" "$BUILD/probesim" --domain "$DOMAIN" --rig n1 --seed 1 \
    --dds-security "$SEC" --dds-interface "$ADDR_R" --dds-peer "$ADDR_D" \
    >>"$T/probesim.log" 2>&1 &
pids="$pids $!"
ip netns exec "$NS_R2" "$BUILD/probesim" --domain "$DOMAIN" --rig n2 --seed 2 \
    --dds-security "$SEC" --dds-interface "$ADDR_R2" --dds-peer "$ADDR_D" \
    >>"$T/probesim.log" 2>&1 &
pids="$pids $!"

# --- the daemon's host ------------------------------------------------------------
DB="$T/d/probed.db"; mkdir -p "$T/d"
ip netns exec "$NS_D" "$BUILD/probed" --domain "$DOMAIN" --db "$DB" \
    --http "127.0.0.1:$PORT" --rig-timeout 60 --rig n1,n2 \
    --dds-security "$SEC" --dds-interface "$ADDR_D" --dds-peer "$ADDR_R" \
    --dds-peer "$ADDR_R2" \
    >>"$T/probed.out" 2>>"$T/probed.log" &
DAEMON=$!; pids="$pids $DAEMON"
_end=$(( $(date +%s) + 60 ))
until curl -s -o /dev/null "http://127.0.0.1:$PORT/status"; do
	[ "$(date +%s)" -gt $_end ] && fail "probed did not start in 60 s"
	running "$DAEMON" || fail "probed exited"
	sleep 0.1
done
TOKEN=$(cat "$T/d/probed.token")
_end=$(( $(date +%s) + 60 ))
until curl -s "http://127.0.0.1:$PORT/rigs" | grep -q '"id":"n2","kind":"simulated"' &&
    curl -s "http://127.0.0.1:$PORT/rigs" | grep -q '"id":"n1","kind":"simulated"'; do
	[ "$(date +%s)" -gt $_end ] && fail "the rigs did not report: $(curl -s "http://127.0.0.1:$PORT/rigs")"
	sleep 0.2
done

api POST /campaigns '{"name":"netns","methods":[{"method":"direct","speed_mm_s":2}],
    "depth_mm":10,"repeats":4,"hold_s":1}' >/dev/null
[ "$CODE" = 201 ] || [ "$CODE" = 202 ] || fail "POST /campaigns: $CODE"
wait_for 120 "SELECT status FROM campaigns WHERE parent_id IS NULL ORDER BY id DESC LIMIT 1" completed
for r in n1 n2; do
	[ "$(q "SELECT count(*) FROM trials WHERE status = 'completed' AND rig_id = '$r'")" = 2 ] ||
		fail "want 2 completed trials of rig $r: $(q "SELECT group_concat(rig_id || ':' || status) FROM trials")"
done
[ "$(q "SELECT count(*) > 1000 FROM force_samples")" = 1 ] || fail "too few force samples"
for side in "$NS_R vr$$" "$NS_R2 vs$$"; do
	set -- $side
	rx=$(ip -n "$1" -s -j link show "$2" | sed -n 's/.*"tx":{"bytes":\([0-9]*\).*/\1/p')
	echo "netns: the rig host $1 sent ${rx:-?} bytes over its veth"
	[ "${rx:-0}" -gt 100000 ] || fail "the rig's data did not cross its veth (${rx:-?} bytes)"
done
echo "netns: ok: a campaign split over two rigs on two other hosts, secure, completed"
