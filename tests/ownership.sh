#!/bin/sh
# ownership.sh -- issue 12: one daemon per port and per database, and every
# exit code of README's "Exit codes", with real processes.  A second probed
# on a taken port exits 2 ("address in use"); a second probed on a database
# that another one holds, busy or paused, exits 2 naming the file and the
# holder's pid, and changes nothing; the lock dies with its holder (kill -9).
# resources: dds 185-187
set -eu
. "$(dirname "$0")/lib.sh"
DOMAIN=185
CAMP='{"name":"own","methods":[{"method":"direct","speed_mm_s":2}],
    "depth_mm":10,"repeats":4,"hold_s":1}'
printf '%s' "$CAMP" > "$T/camp.json"

# second ARGS...: a second probed that must be refused: exit 2, message in $T/err.
second() {
	_rc=0
	timeout 60 "$BUILD/probed" --domain $((DOMAIN + 1)) "$@" 2>"$T/err" \
	    >/dev/null || _rc=$?
	[ "$_rc" = 2 ] || fail "second probed ($*) exited $_rc, want 2: $(cat "$T/err")"
}

# --- two daemons, one port -----------------------------------------------------
echo "== one port"
DB="$T/a/probed.db"; mkdir -p "$T/a" "$T/b"
start_daemon_any --sim
second --sim --db "$T/b/probed.db" --http "127.0.0.1:$PORT"
grep -q "address in use" "$T/err" || fail "no 'address in use': $(cat "$T/err")"
grep -q "127.0.0.1:$PORT" "$T/err" || fail "the error does not name the address"
echo "   $(tail -n 1 "$T/err")"
# Every request still reaches the first (nobody shares the port).
for i in 1 2 3 4 5 6 7 8 9 10; do
	api POST /campaigns '{"name":"p'$i'","repeats":1,"methods":[{"method":"direct","speed_mm_s":20}],"depth_mm":5,"hold_s":0}' >/dev/null
	[ "$CODE" = 201 ] || fail "submission $i: $CODE"
done
[ "$(q "SELECT count(*) FROM campaigns")" = 10 ] || fail "a submission went elsewhere"
kill -TERM "$DAEMON"; exits_with 0 30 "$DAEMON"

# --- two daemons, one database: the first busy ----------------------------------
echo "== one database, busy"
DB="$T/c/probed.db"; mkdir -p "$T/c"
# Long enough (16 trials, some 25 s at pace 5) to be still running when
# the pause below comes, after three refused daemons have started on a
# busy machine.
printf '%s' "$CAMP" | sed 's/"repeats":4/"repeats":16/' > "$T/busy.json"
grep -q '"repeats":16' "$T/busy.json" || fail "busy.json"
start_daemon_any --sim --pace 5 --campaign "$T/busy.json"
first=$DAEMON
wait_status 60 '"phase":"insert"'
before=$(q "SELECT count(*) FROM campaigns")
second --sim --db "$DB" --http 127.0.0.1:0
grep -q "database $DB is in use" "$T/err" || fail "no 'in use' naming the file: $(cat "$T/err")"
grep -q "pid $first" "$T/err" || fail "the holder's pid $first is not named: $(cat "$T/err")"
echo "   $(tail -n 1 "$T/err")"
# The same file under another name (a symlink) is the same database.
ln -s "$DB" "$T/alias.db"
second --sim --db "$T/alias.db" --http 127.0.0.1:0
grep -q "pid $first" "$T/err" || fail "a symlink got past the lock: $(cat "$T/err")"
# A --campaign given to the refused daemon queued nothing.
second --sim --db "$DB" --http 127.0.0.1:0 --campaign "$T/camp.json"
[ "$(q "SELECT count(*) FROM campaigns")" = "$before" ] || fail "the refused daemon queued a campaign"

# --- ... the first paused ----------------------------------------------------------
echo "== one database, paused"
cid=$(q "SELECT max(id) FROM campaigns")
api POST "/campaigns/$cid/pause" >/dev/null
case $CODE in 200|202) ;; *) fail "pause: $CODE" ;; esac
wait_for 60 "SELECT status FROM campaigns WHERE id = $cid" paused
second --sim --db "$DB" --http 127.0.0.1:0
grep -q "pid $first" "$T/err" || fail "paused holder not named: $(cat "$T/err")"
[ "$(q "SELECT status FROM campaigns WHERE id = $cid")" = paused ] ||
	fail "the refused daemon touched the paused campaign"

# --- the lock dies with its holder -------------------------------------------------
echo "== kill -9 leaves no stale lock"
kill -9 "$first"; wait "$first" 2>/dev/null || true
start_daemon_any --sim --pace 20
wait_status 60 '"state":"paused"'
api POST "/campaigns/$cid/resume" >/dev/null
[ "$CODE" = 200 ] || fail "resume after a restart: $CODE"
completes 120 "$cid"
kill -TERM "$DAEMON"; exits_with 0 30 "$DAEMON"

# --- exit codes (README, "Exit codes") ----------------------------------------------
echo "== exit codes"
code() {	# code WANT PATTERN ARGS...: probed ARGS exits WANT, stderr ~ PATTERN
	_want=$1 _pat=$2; shift 2
	_rc=0
	timeout 120 "$BUILD/probed" "$@" >"$T/out" 2>"$T/err" || _rc=$?
	[ "$_rc" = "$_want" ] || fail "probed $*: exit $_rc, want $_want ($(tail -n 2 "$T/err"))"
	[ -z "$_pat" ] || grep -q -- "$_pat" "$T/err" "$T/out" ||
		fail "probed $*: no '$_pat' in: $(tail -n 2 "$T/err")"
	echo "   $_rc  probed $*"
}
d=$((DOMAIN + 2))
code 0 "usage" --help
code 0 "probed " --version
code 2 "option --pace needs a value" --pace
code 2 "option --db needs a value" --sim --db
code 2 "unknown option --bogus" --bogus
code 2 "unknown option -x" -x
code 2 "unexpected argument" stray
code 2 "is not a number > 0" --pace 0
code 2 "/nonexistent-dir/x.db" --db /nonexistent-dir/x.db --http 127.0.0.1:0 --domain $d
printf '{"repeats": 0}' > "$T/bad.json"
code 2 "repeats" --sim --db "$T/e.db" --campaign "$T/bad.json" --http 127.0.0.1:0 --domain $d
head -c 4096 /dev/urandom > "$T/garbage.db"
code 2 "$T/garbage.db" --db "$T/garbage.db" --http 127.0.0.1:0 --domain $d
sqlite3 "$T/newer.db" "PRAGMA user_version = 99"
code 2 "newer than this probed" --sim --db "$T/newer.db" --http 127.0.0.1:0 --domain $d
code 1 "no rig reported" --db "$T/f.db" --http 127.0.0.1:0 --domain $d --rig-timeout 1
printf '{"methods":[{"method":"direct","speed_mm_s":20}],"depth_mm":5,"repeats":1,"hold_s":0}' > "$T/one.json"
code 0 "database: $T/g.db" --sim --once --db "$T/g.db" --campaign "$T/one.json" --http 127.0.0.1:0 --domain $d
# SIGTERM and SIGINT: 0, also after a campaign was aborted earlier in the run.
DB="$T/h/probed.db"; mkdir -p "$T/h"; DOMAIN=$d
start_daemon_any --sim --pace 5 --campaign "$T/camp.json"
wait_status 60 '"phase":"insert"'
api POST "/campaigns/$(q "SELECT max(id) FROM campaigns")/abort" >/dev/null
wait_for 60 "SELECT status FROM campaigns" aborted
kill -TERM "$DAEMON"; exits_with 0 30 "$DAEMON"
echo "   0  SIGTERM after an abort"
start_daemon_any --sim
kill -INT "$DAEMON"; exits_with 0 30 "$DAEMON"
echo "   0  SIGINT"
# --once: 1 when a campaign it ran did not complete (here: aborted) ...
DB="$T/i/probed.db"; mkdir -p "$T/i"
start_daemon_any --sim --pace 5 --once --campaign "$T/camp.json"
wait_status 60 '"phase":"insert"'
api POST "/campaigns/$(q "SELECT max(id) FROM campaigns")/abort" >/dev/null
exits_with 1 60 "$DAEMON"
echo "   1  --once, campaign aborted"
# ... and when a signal ended it before the queue was dry.
start_daemon_any --sim --pace 5 --once --campaign "$T/camp.json"
wait_status 60 '"phase":"insert"'
kill -TERM "$DAEMON"; exits_with 1 30 "$DAEMON"
echo "   1  --once, SIGTERM before the end"
echo "ownership: ok"
