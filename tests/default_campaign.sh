#!/bin/sh
# default_campaign.sh -- what `make run` does, checked: probed --sim --once
# runs the paper's 18-trial campaign on the built-in simulator (a separate
# DDS participant in the daemon's process) and records it completely.
set -eu
BUILD=${BUILD:-build}
T=${TEST_TMP:-$(mktemp -d)}
fail() { echo "FAIL: $*"; exit 1; }
q() { sqlite3 -batch -noheader "$T/run.db" "$1"; }

"$BUILD/probed" --sim --once --db "$T/run.db" --domain 38 \
    --http 127.0.0.1:18238 >"$T/out" 2>"$T/log" || { tail "$T/log"; fail "probed"; }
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
# Started again on the same database, it queues nothing new.
"$BUILD/probed" --sim --once --db "$T/run.db" --domain 38 \
    --http 127.0.0.1:18238 >/dev/null 2>&1 || fail "second run"
[ "$(q "SELECT count(*) FROM campaigns")" = 2 ] || fail "--once again"
echo "default campaign: ok"
