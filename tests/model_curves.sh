#!/bin/sh
# model_curves.sh -- issue 14: the paper's curve observations (section III,
# Figs. 7-11) and Table I/II, measured from the database a default campaign
# on the built-in simulator records (what `make run` does), by
# tests/tools/model_curves.py (which reads the database, never the model),
# and the SVG of the curves (tests/tools/model_plot.py) written beside it.
#
# The checks the model does not meet yet are listed below as known
# failures (model/README.md gives their figures): the checker fails if
# one of them starts to pass, so the list cannot go stale.
# resources: dds 141; http 18441
set -eu
BUILD=${BUILD:-build}
T=${TEST_TMP:-$(mktemp -d)}
fail() { echo "FAIL: $*"; exit 1; }
# The DDS domain and HTTP port: this script's own (141, 18441) unless
# MC_DOMAIN / MC_PORT name another (a session's reserved range); MC_SEED
# runs a replicate (the daemon's default seed is 1).
"$BUILD/probed" --sim --once --db "$T/run.db" --domain "${MC_DOMAIN:-141}" \
    --http "127.0.0.1:${MC_PORT:-18441}" ${MC_SEED:+--seed "$MC_SEED"} >"$T/out" 2>"$T/log" || { tail "$T/log"; fail "probed"; }
KNOWN=$(sed -n 's/^known: *//p' "$0")
set --
for k in $KNOWN; do set -- "$@" --expect-fail "$k"; done
python3 tests/tools/model_curves.py "$T/run.db" "$@" || fail "curve checks"
python3 tests/tools/model_plot.py "$T/run.db" "$T/curves.svg" || fail "plot"
grep -q "<polyline" "$T/curves.svg" || fail "empty plot"
echo "model curves: ok (plot: $T/curves.svg)"
exit 0
# The known failures (one line each, read by the sed above):
known: onset_step_r4
known: hold_similar
known: corr_d
known: corr_r1
known: onset_knee_r1
