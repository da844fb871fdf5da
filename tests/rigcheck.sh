#!/bin/sh
# rigcheck.sh -- the conformance kit against real rig processes: rigcheck
# passes against probesim --hardware-like (its force limit at 1 N, so that
# the latch clause R14 sees the interlock trip in the gel), and against
# probesim breaking the contract (--break) it fails, naming the clause each
# break violates.  Three checks run at a time, each on its own DDS domain
# (200-206, 208 and 209, this test's range).  A run whose failures are all
# void (exit 3: rigcheck itself stalled on a loaded host), or that found no
# rig at all (R1: no writer matched, every other clause skipped), is run
# once more.
# resources: dds 200-206 208-209
set -eu
. "$(dirname "$0")/lib.sh"

# check DOMAIN CLAUSE [BREAK]: rigcheck against a probesim on DOMAIN; CLAUSE
# "" must pass as a whole, else CLAUSE must FAIL (not void).  The verdict
# goes to $T/check-DOMAIN.verdict, "ok" or a reason.
check() {
	_d=$1 _c=$2 _b=${3:-}
	for _try in 1 2; do
		"$BUILD/probesim" --domain "$_d" --hardware-like --seed "$_d" \
		    --force-limit 1 ${_b:+--break "$_b"} \
		    >>"$T/probesim-$_d.log" 2>&1 &
		_sim=$!
		_rc=0
		"$BUILD/rigcheck" --domain "$_d" >"$T/rigcheck-$_d.out" \
		    2>>"$T/rigcheck-$_d.log" || _rc=$?
		kill "$_sim" 2>/dev/null || true
		wait "$_sim" 2>/dev/null || true
		[ "$_rc" = 3 ] && [ "$_try" = 1 ] && continue	# void: again
		# no rig found in 10 s (once in a whole suite on a busy host):
		# every clause skipped, nothing was tested; once more
		grep -q '^FAIL R1 .*no writer matched' "$T/rigcheck-$_d.out" &&
		    [ "$_try" = 1 ] && continue
		break
	done
	if [ -z "$_c" ]; then
		if [ "$_rc" = 0 ] && ! grep -q '^FAIL' "$T/rigcheck-$_d.out"; then
			echo ok
		else
			echo "exit $_rc against the faithful rig: $(grep '^FAIL' \
			    "$T/rigcheck-$_d.out" | head -n 3)"
		fi
	elif [ "$_rc" = 0 ]; then
		echo "--break $_b: rigcheck passed (exit 0)"
	elif grep "^FAIL $_c " "$T/rigcheck-$_d.out" | grep -qv '\[void'; then
		echo ok
	else
		echo "--break $_b: $_c did not fail: $(grep -E "^(PASS|FAIL) $_c " \
		    "$T/rigcheck-$_d.out")"
	fi > "$T/check-$_d.verdict"
}

# name the clauses the README numbers, as rigcheck prints them
for c in R1 R4 R8 R10 R13 R16 R20 R22; do
	grep -q "^| $c |" protocol-defs/README.md ||
		fail "protocol-defs/README.md does not number clause $c"
done

# Three at a time: each check waits on a real-time rig far more than it
# computes.
check 200 "" & a=$!; pids="$pids $a"
check 201 R10 retract & b=$!; pids="$pids $b"
check 202 R4 completed & c=$!; pids="$pids $c"
wait "$a"; wait "$b"; wait "$c"
doms="200 201 202"
# Under the sanitizers (make test-asan) the code paths above are enough:
# the other four breaks only repeat them, at a sanitizer's pace.
if [ -z "${PROBED_TEST_SANITIZERS:-}" ]; then
	check 203 R20 backwards & a=$!; pids="$pids $a"
	check 204 R8 travel & b=$!; pids="$pids $b"
	check 205 R16 staterate & c=$!; pids="$pids $c"
	wait "$a"; wait "$b"; wait "$c"
	check 206 R13 watchdog & a=$!; pids="$pids $a"
	check 208 R17 batch & b=$!; pids="$pids $b"
	check 209 R21 overcount & c=$!; pids="$pids $c"
	wait "$a"; wait "$b"; wait "$c"
	doms="$doms 203 204 205 206 208 209"
fi

bad=0
for d in $doms; do
	v=$(cat "$T/check-$d.verdict" 2>/dev/null || echo "no verdict")
	echo "domain $d: $v"
	[ "$v" = ok ] || { bad=1; cat "$T/rigcheck-$d.out" 2>/dev/null; }
done
[ "$bad" = 0 ] || fail "rigcheck did not tell the faithful rig from the broken ones"
grep -q '^PASS R14 ' "$T/rigcheck-200.out" ||
	fail "R14 (the latch) was not exercised against the faithful rig"
echo "rigcheck: ok"
