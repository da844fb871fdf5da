#!/bin/sh
# integration.sh -- the whole path through real parts: probesim as its own
# process (a rig over DDS on loopback), probed recording into a real SQLite
# file, /status polled over real HTTP while the campaign runs.  Then the
# database is checked, and a second run with the same seed must record
# bit-identical data.
# resources: dds 37; http 18237-18239
set -eu
. "$(dirname "$0")/lib.sh"
DOMAIN=${DOMAIN:-37}
PORT=${PORT:-18237}

cat > "$T/short.json" <<'JSON'
{"name": "integration", "operator": "ci", "depth_mm": 10, "repeats": 2,
 "hold_s": 3, "order": "interleaved"}
JSON

run_campaign() {	# $1: db, $2: seed, $3: pace (0: as fast as granted)
	pace=
	[ "$3" != 0 ] && pace="--pace $3"
	# shellcheck disable=SC2086
	"$BUILD/probesim" --domain "$DOMAIN" --seed "$2" $pace \
	    >"$T/probesim.log" 2>&1 &
	sim=$!
	pids="$pids $sim"
	"$BUILD/probed" --domain "$DOMAIN" --db "$1" --once \
	    --campaign "$T/short.json" --http "127.0.0.1:$PORT" \
	    --rig-timeout 20 >"$T/probed.out" 2>"$T/probed.log" &
	daemon=$!
	pids="$pids $daemon"
	: > "$T/status.jsonl"
	while kill -0 "$daemon" 2>/dev/null; do
		curl -s --max-time 1 "http://127.0.0.1:$PORT/status" \
		    >> "$T/status.jsonl" 2>/dev/null && echo >> "$T/status.jsonl"
		sleep 0.03
	done
	wait "$daemon" || { cat "$T/probed.log"; fail "probed exited $?"; }
	kill "$sim"; wait "$sim" || true
}

# 1. A paced run, watched over HTTP: at pace 10 each 3 s hold lasts 0.3 s
# of wall time, six of them, for polls of /status that a busy machine
# slows (at 25 they were 0.12 s).
run_campaign "$T/a.db" 7 10
grep -q '"state":"running"' "$T/status.jsonl" || fail "/status never said running"
grep -q '"phase":"insert"' "$T/status.jsonl" || fail "/status never showed an insertion"
grep -q '"phase":"hold"' "$T/status.jsonl" || fail "/status never showed a hold"
grep -q '"rig":{"id":"sim0","kind":"simulated"}' "$T/status.jsonl" ||
	fail "/status never named the simulated rig"

q() { sqlite3 -batch -noheader "$1" "$2"; }
[ "$(q "$T/a.db" "PRAGMA journal_mode")" = wal ] || fail "not WAL"
[ "$(q "$T/a.db" "PRAGMA integrity_check")" = ok ] || fail "integrity"
[ "$(q "$T/a.db" "SELECT status FROM campaigns")" = completed ] ||
	fail "campaign not completed"
[ "$(q "$T/a.db" "SELECT count(*) FROM trials WHERE status='completed'")" = 6 ] ||
	fail "want 6 completed trials"
[ "$(q "$T/a.db" "SELECT count(DISTINCT sample_id) FROM trials")" = 6 ] ||
	fail "samples reused"
# Every force sample at 1 kHz from the tare to the end, no gap, per trial.
bad=$(q "$T/a.db" "SELECT count(*) FROM (SELECT trial_id, count(*) n,
    max(seq) - min(seq) + 1 span, (max(t_ns) - min(t_ns)) / 1000000 + 1 ms
    FROM force_samples GROUP BY trial_id) WHERE n != span OR n != ms")
[ "$bad" = 0 ] || fail "$bad trials with gaps in force samples"
bad=$(q "$T/a.db" "SELECT count(*) FROM trials t WHERE
    (SELECT min(t_ns) FROM force_samples WHERE trial_id = t.id) > t_insert_ns
    OR (SELECT max(t_ns) FROM force_samples WHERE trial_id = t.id) < t_retract_ns")
[ "$bad" = 0 ] || fail "force samples do not cover contact to end of hold"
bad=$(q "$T/a.db" "SELECT count(*) FROM trials t WHERE (SELECT count(*) FROM
    displacement_fields WHERE trial_id = t.id AND t_ns BETWEEN t.t_insert_ns
    AND t.t_retract_ns) < (t.t_retract_ns - t.t_insert_ns) / 100000000")
[ "$bad" = 0 ] || fail "displacement fields missing (10 Hz)"
[ "$(q "$T/a.db" "SELECT count(*) FROM trials WHERE method='reciprocal'
    AND speed_mm_s IN (4, 1) AND stroke_mm = 5")" = 4 ] || fail "reciprocal trials"
grep -q "campaign 1: completed trials per method" "$T/probed.out" ||
	fail "--once printed no table"

# 2. The same seed, unpaced: the same recorded data, bit for bit.
PORT=$((PORT + 1))
run_campaign "$T/b.db" 7 0
dump() {
	q "$1" "SELECT trial_id, seq, t_ns, quote(force_n) FROM force_samples
	    ORDER BY trial_id, seq" | sha256sum
	# Everything but the receive time and source, which are the daemon's.
	cols=$(q "$1" "SELECT group_concat(name) FROM
	    pragma_table_info('displacement_fields') WHERE name NOT IN
	    ('rx_ns', 'source_id')")
	q "$1" "SELECT $cols FROM displacement_fields ORDER BY trial_id, seq" |
	    sha256sum
	q "$1" "SELECT sample_id, t_insert_ns, t_hold_ns, t_retract_ns,
	    quote(peak_force_n), quote(work_mj), sha256 FROM trials ORDER BY id" |
	    sha256sum
}
[ "$(dump "$T/a.db")" = "$(dump "$T/b.db")" ] ||
	fail "same seed, different data (paced vs. unpaced)"

# 3. Another seed gives other samples.
PORT=$((PORT + 1))
run_campaign "$T/c.db" 8 0
[ "$(dump "$T/a.db")" != "$(dump "$T/c.db")" ] || fail "seed ignored"
# Provenance and integrity: every sample has its source and receive time;
# every trial is complete, unflagged, and has a digest.
[ "$(q "$T/a.db" "SELECT count(*) FROM force_samples WHERE rx_ns IS NULL
    OR source_id IS NULL")" = 0 ] || fail "samples without provenance"
[ "$(q "$T/a.db" "SELECT count(*) FROM sources WHERE rig_id = 'sim0'")" -ge 1 ] ||
	fail "no source recorded"
[ "$(q "$T/a.db" "SELECT count(*) FROM trials WHERE complete = 1 AND
    flags IS NULL AND gaps = '[]' AND length(sha256) = 64 AND
    expected_samples = n_force")" = 6 ] || fail "completeness verdicts"
# The digest can be checked by anyone, from the database alone.
python3 - "$T/a.db" <<'PY' || fail "sha256 not reproducible from the rows"
import hashlib, sqlite3, struct, sys
db = sqlite3.connect(sys.argv[1])
cols = ",".join(f"{p}_{a}_{r}" for p in "xy" for a in range(1, 6) for r in range(1, 7))
for tid, want in db.execute("SELECT id, sha256 FROM trials"):
    f = hashlib.sha256(); d = hashlib.sha256()
    for seq, t, v in db.execute("SELECT seq, t_ns, force_n FROM force_samples"
                                " WHERE trial_id = ? ORDER BY seq", (tid,)):
        f.update(struct.pack(">QQd", seq, t & (2**64 - 1), v))
    for row in db.execute(f"SELECT seq, t_ns, {cols} FROM displacement_fields"
                          " WHERE trial_id = ? ORDER BY seq", (tid,)):
        d.update(struct.pack(">QQ60d", row[0], row[1] & (2**64 - 1),
                             *(float("nan") if v is None else v for v in row[2:])))
    got = hashlib.sha256((f.hexdigest() + d.hexdigest()).encode()).hexdigest()
    if got != want:
        sys.exit(f"trial {tid}: {got} != {want}")
PY
# No foreign keys on the sample tables (schema 5, and 6): the README's check,
# from the shell, finds no row without its trial or source.
[ "$(q "$T/a.db" "PRAGMA user_version")" = 7 ] || fail "schema version"
[ "$(q "$T/a.db" "SELECT count(*) FROM force_samples f WHERE NOT EXISTS
    (SELECT 1 FROM trials t WHERE t.id = f.trial_id) OR (f.source_id IS NOT
    NULL AND NOT EXISTS (SELECT 1 FROM sources s WHERE s.id = f.source_id))")" = 0 ] ||
	fail "force rows without their trial or source"
echo "integration: ok"
