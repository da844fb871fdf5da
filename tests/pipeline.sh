#!/bin/sh
# pipeline.sh -- one window in flight (daemon/grant.c) keeps the data a
# function of the seed: a campaign with a safety stop in mid-insertion,
# run against probesim as fast as granted and again paced at 20x, records
# the same data bit for bit (every force row, field, state, trial time and
# digest, and the stop's moment).  /metrics shows windows granted ahead in
# both runs and commands held to a window's end, so the path was taken.
# DDS domains 195-196, HTTP ports 18695-18696.
# resources: dds 195-196; http 18695-18696
set -eu
. "$(dirname "$0")/lib.sh"
CAMP='{"name":"pipeline","methods":[{"method":"reciprocal","speed_mm_s":4,
    "stroke_mm":5},{"method":"direct","speed_mm_s":2}],"depth_mm":15,
    "repeats":1,"hold_s":3}'

metric() {	# $1: name and labels, as in the exposition
	curl -s "http://127.0.0.1:$PORT/metrics" | sed -n "s/^$1 //p"
}

run() {	# $1: name, $2: domain, $3: port, $4...: probesim options
	_name=$1; DOMAIN=$2; PORT=$3; shift 3
	mkdir -p "$T/$_name"; DB="$T/$_name/probed.db"
	printf '%s' "$CAMP" > "$T/camp.json"
	start_sim SIM --seed 11 --fault spike@3:8 "$@"
	start_daemon --campaign "$T/camp.json"
	wait_status 120 '"state":"safety_stop"'
	wait_for 60 "SELECT count(*) FROM trials WHERE status = 'aborted_safety'"
	api POST /safety/ack >/dev/null
	[ "$CODE" = 200 ] || fail "$_name: ack: $CODE"
	api POST "/campaigns/$(q "SELECT max(id) FROM campaigns")/resume" >/dev/null
	[ "$CODE" = 200 ] || fail "$_name: resume: $CODE"
	completes 120
	ahead=$(metric 'probed_grants_total{rig="sim0",kind="ahead"}')
	held=$(metric 'probed_commands_held_total{rig="sim0"}')
	echo "$_name: $ahead windows granted ahead, $held commands held"
	[ "${ahead:-0}" -gt 0 ] || fail "$_name: no window was granted ahead"
	nheld=$((nheld + ${held:-0}))
	cleanup; pids=
}
nheld=0

dump() {	# $1: database
	DB=$1
	q "SELECT trial_id, seq, t_ns, quote(force_n) FROM force_samples
	    ORDER BY trial_id, seq" | sha256sum
	cols=$(q "SELECT group_concat(name) FROM
	    pragma_table_info('displacement_fields') WHERE name NOT IN
	    ('rx_ns', 'source_id')")
	q "SELECT $cols FROM displacement_fields ORDER BY trial_id, seq" | sha256sum
	# States on the 10 Hz marks: a paced probesim also states its clock
	# between them, and a completion shows in the first state after it
	# (1 ms later paced, on the next mark unpaced), as before grant.c.
	q "SELECT * FROM segment_states WHERE t_ns % 100000000 = 0
	    ORDER BY trial_id, t_ns" | sha256sum
	q "SELECT seq, status, sample_id, t_start_ns, t_insert_ns, t_hold_ns,
	    t_retract_ns, t_end_ns, quote(peak_force_n), sha256 FROM trials
	    ORDER BY id" | sha256sum
	q "SELECT kind, t_ns FROM events WHERE kind = 'safety_stop'"
}

run fast 195 18695
run paced 196 18696 --pace 20
dump "$T/fast/probed.db" > "$T/fast.dump"
dump "$T/paced/probed.db" > "$T/paced.dump"
diff "$T/fast.dump" "$T/paced.dump" >&2 ||
	fail "the same seed recorded different data as fast as granted and paced"
grep -q safety_stop "$T/fast.dump" || fail "no safety stop event recorded"
# A stop that finds the rig standing at its grant's end goes at once (as
# fast as granted, the loop may lag that far); paced, the rig is always
# inside a window, so the stop and the retract behind it were held.
[ "$nheld" -gt 0 ] || fail "no command was held in either run"
echo "ok"
