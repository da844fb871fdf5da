#!/bin/sh
# default_campaign.sh -- what `make run` does, checked: probed --sim --once
# runs the paper's 18-trial campaign on the built-in simulator (a separate
# DDS participant in the daemon's process) and records it completely.
# resources: dds 38; http 18338
set -eu
BUILD=${BUILD:-build}
T=${TEST_TMP:-$(mktemp -d)}
fail() { echo "FAIL: $*"; exit 1; }
q() { sqlite3 -batch -noheader "$T/run.db" "$1"; }

"$BUILD/probed" --sim --once --db "$T/run.db" --domain 38 \
    --http 127.0.0.1:18338 >"$T/out" 2>"$T/log" || { tail "$T/log"; fail "probed"; }
cat "$T/out"
[ "$(q "SELECT count(*) FROM trials WHERE status='completed'")" = 18 ] ||
	fail "want 18 completed trials"
[ "$(q "SELECT count(DISTINCT sample_id) FROM trials")" = 18 ] ||
	fail "want 18 distinct samples"
[ "$(q "SELECT group_concat(n) FROM (SELECT method || speed_mm_s, count(*) n
    FROM trials GROUP BY 1 ORDER BY 1)")" = "6,6,6" ] || fail "6 per method"
bad=$(q "SELECT count(*) FROM (SELECT trial_id, count(*) n,
    max(seq) - min(seq) + 1 span, (max(t_ns) - min(t_ns)) / 1000000 + 1 ms
    FROM force_samples GROUP BY trial_id) WHERE n != span OR n != ms")
[ "$bad" = 0 ] || fail "gaps in force samples"
# The reciprocal 1 mm/s trial: 0.2 s tare + 280 s + 30 s hold + 7 s retract.
[ "$(q "SELECT max(n_force) FROM trials")" = 317200 ] || fail "longest trial"
bad=$(q "SELECT count(*) FROM trials t WHERE (SELECT count(*) FROM
    displacement_fields WHERE trial_id = t.id) < (t.t_end_ns - t.t_start_ns) / 100000000")
[ "$bad" = 0 ] || fail "displacement fields missing"
grep -q "^direct, 1 mm/s  *6 " "$T/out" || fail "table row direct"
grep -q "^reciprocal, 4 mm/s x 5 mm  *6 " "$T/out" || fail "table row r4"
grep -q "^reciprocal, 1 mm/s x 5 mm  *6 " "$T/out" || fail "table row r1"
grep -q "^database: $T/run.db" "$T/out" || fail "database path not printed"
# Direct insertion transmits more force than reciprocal at 4 mm/s.
[ "$(q "SELECT (SELECT avg(peak_force_n) FROM trials WHERE method='direct') >
    (SELECT avg(peak_force_n) FROM trials WHERE method='reciprocal' AND
    speed_mm_s=4)")" = 1 ] || fail "direct peak not above reciprocal 4 mm/s"
# Issue 3: the recorded data reproduce the paper.  Table I within the
# paper's SD (direct, reciprocal 4 mm/s) and within 10% (reciprocal 1 mm/s).
fig() {	# $1: method, $2: speed, $3: column -> "mean"
	q "SELECT avg($3) FROM trials WHERE status='completed' AND method='$1'
	    AND speed_mm_s=$2"
}
within() {	# $1: label, $2: value, $3: target, $4: tolerance
	awk -v v="$2" -v t="$3" -v d="$4" 'BEGIN { exit !(v >= t - d && v <= t + d) }' ||
		fail "$1: $2 not within $3 +- $4"
	echo "  $1: $2 (paper $3 +- $4)"
}
within "direct peak N" "$(fig direct 1 peak_force_n)" 0.69 0.04
within "direct work mJ" "$(fig direct 1 work_mj)" 25.23 0.73
within "recip 4 peak N" "$(fig reciprocal 4 peak_force_n)" 0.56 0.08
within "recip 4 work mJ" "$(fig reciprocal 4 work_mj)" 19.69 0.97
within "recip 1 peak N" "$(fig reciprocal 1 peak_force_n)" 0.37 0.037
within "recip 1 work mJ" "$(fig reciprocal 1 work_mj)" 12.92 1.292
# The reductions against direct insertion: the paper's sign, and a size
# within 10 percentage points of the paper's.
reduction() {	# $1: label, $2: column, $3: speed, $4: paper's change in %
	d=$(fig direct 1 "$2"); r=$(fig reciprocal "$3" "$2")
	awk -v d="$d" -v r="$r" -v p="$4" 'BEGIN { c = 100 * (r / d - 1);
	    printf "  %s: %+.1f%% (paper %+.0f%%)\n", "'"$1"'", c, p;
	    exit !(c < 0 && c > p - 10 && c < p + 10) }' || fail "$1 reduction"
}
reduction "recip 4 peak" peak_force_n 4 -19
reduction "recip 4 work" work_mj 4 -22
reduction "recip 1 peak" peak_force_n 1 -46
reduction "recip 1 work" work_mj 1 -49
# Table II at [5,3]: the paper's order between methods, per column.
order() {	# $1: column, $2: expected order of (d, r4, r1) as "a<b<c" names
	d=$(fig direct 1 "$1"); r4=$(fig reciprocal 4 "$1"); r1=$(fig reciprocal 1 "$1")
	got=$(printf 'd %s\nr4 %s\nr1 %s\n' "$d" "$r4" "$r1" | sort -k2 -g |
	    awk '{ printf "%s%s", sep, $1; sep = "<" }')
	[ "$got" = "$2" ] || fail "$1: order $got, paper $2"
	echo "  $1: $got"
}
order x53_peak_mm "r1<r4<d"
order x53_relax_mm "r4<d<r1"
order x53_plateau_mm "r1<r4<d"
grep -q "change vs direct (paper)" "$T/out" || fail "no reductions printed"
# Started again on the same database, it queues nothing new.
"$BUILD/probed" --sim --once --db "$T/run.db" --domain 38 \
    --http 127.0.0.1:18338 >/dev/null 2>&1 || fail "second run"
[ "$(q "SELECT count(*) FROM campaigns")" = 2 ] || fail "--once again"
echo "default campaign: ok"
