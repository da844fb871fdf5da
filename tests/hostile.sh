#!/bin/sh
# hostile.sh -- issue 7, HTTP: every endpoint of the route table (read from
# daemon/http/http.c, so a new route is covered) gets hostile input: SQL
# injection, path traversal, overlong and huge ids, NaN, negative and zero
# values, wrong types, duplicate keys, deep nesting, invalid UTF-8, an
# oversized body.  Each answer is a 4xx with a JSON error, and the database
# is byte for byte what it was.  Then the limits: header size, connections
# per client, a slowloris client dropped while others are served, failed
# tokens answered 429; and the token never appears in a log or a reply.
# resources: dds 160; http 18520
set -eu
. "$(dirname "$0")/lib.sh"
DOMAIN=160
PORT=18520
DB="$T/probed.db"
start_daemon --sim
BASE="http://127.0.0.1:$PORT"
api POST /campaigns '{"name":"seed","repeats":1,"methods":[{"method":"direct","speed_mm_s":20}],"depth_mm":5,"hold_s":0}' >/dev/null
wait_for 60 "SELECT count(*) FROM campaigns WHERE status = 'completed'" 1
digest() { sqlite3 -batch "$DB" .dump | grep -v '^INSERT INTO audit' | sha256sum; }
before=$(digest)
n=0

# hit METHOD URL [BODY]: must be a 4xx with a JSON error.
hit() {
	_o=$(curl -s -o "$T/body" -w '%{http_code} %{content_type}' -X "$1" \
	    -H "Authorization: Bearer $TOKEN" -H 'X-Operator: hostile' \
	    -H 'Content-Type: application/json' ${3+--data-binary "@$T/req"} \
	    "$BASE$2") || fail "$1 $2: no answer (daemon down?)"
	n=$((n + 1))
	case $_o in
	4[0-9][0-9]\ application/json*) ;;
	*) fail "$1 $2: $_o ($(head -c 200 "$T/body"))" ;;
	esac
	grep -q '"error"' "$T/body" || fail "$1 $2: no JSON error: $(head -c 200 "$T/body")"
	grep -q "$TOKEN" "$T/body" && fail "$1 $2: the token is in the reply"
	return 0
}

# body TEXT: the next request's body (printf-style escapes allowed).
body() { printf "$1" > "$T/req"; }

long=$(head -c 300 /dev/zero | tr '\0' 9)
ids="1%27%20OR%20%271%27=%271 ..%2F..%2F..%2Fetc%2Fpasswd ../../etc/passwd
99999999999999999999999 -1 0 +1 NaN 1e3 0x10 %FF%FE%C0%AF $long 1;DROP%20TABLE%20trials"
routes=$(sed -n 's/^[[:space:]]*{ "\([A-Z]*\)",[[:space:]]*"\([^"]*\)".*/\1 \2/p' daemon/http/http.c)
[ "$(printf '%s\n' "$routes" | wc -l)" -ge 25 ] || fail "could not read the route table"
printf '%s\n' "$routes" | while read -r m p; do
	case $p in
	*"{id}"*|*"{sid}"*)
		for v in $ids; do
			u=$(printf '%s' "$p" | sed -e "s|{id}|$v|" -e "s|{sid}|$v|")
			hit "$m" "$u"
		done
		p=$(printf '%s' "$p" | sed -e 's|{id}|1|' -e 's|{sid}|x|')
		;;
	esac
	# every route: duplicate keys, invalid UTF-8, an overlong value, a bad name
	hit "$m" "$p?limit=1&limit=2"
	hit "$m" "$p?q=%FF%FE"
	hit "$m" "$p?q=%ED%A0%80"
	hit "$m" "$p?q=$(head -c 2000 /dev/zero | tr '\0' a)"
	hit "$m" "$p?a%27%20OR%201=1=1"
	echo "$n" > "$T/n"
done
n=$(cat "$T/n")
# numbers where the handlers read them
for a in "limit=-1" "limit=0" "limit=NaN" "limit=1e999" "limit=%27;DROP%20TABLE%20trials;--" \
    "limit=1001" "offset=-5" "offset=99999999999999999999" "limit=%201" "limit=1.5"; do
	for p in /campaigns /trials /samples /audit; do hit GET "$p?$a"; done
done
for a in "from_s=NaN" "to_s=inf" "every=0" "every=-1" "points=0" "from_s=1e999" \
    "columns=t_s;DROP%20TABLE%20x" "format=../../etc/passwd" "every=abc"; do
	hit GET "/trials/1/force?$a"
done
hit GET "/trials?campaign=0"
hit GET "/trials?campaign=1%20OR%201=1"
hit GET "/trials?status=%27%20OR%20%271%27=%271"
# bodies for every route that reads one (the bearer token sent)
for p in /campaigns /samples /safety/ack /campaigns/1/pause /campaigns/1/stop /campaigns/1/abort; do
	for b in '{"name":"x\\u0000"' '[[[[[[[[[[[[[[[[[[[[' '{"a":1,"a":2}' '{"name":1}' \
	    '\377\376{}' '{"name":"\300\257"}' '{"repeats":NaN}' '{"repeats":1e999}' \
	    '{"repeats":-1}' '{"repeats":0}' '{"depth_mm":"70"}' '"just a string"' \
	    '{"id":"'"$long"'x'"$long"'"}' '{"id":"../../etc/passwd"}' \
	    "{\"name\":\"x'); DROP TABLE campaigns;--\",\"repeats\":0}" '{"note":5}'; do
		body "$b"
		hit POST "$p" 1
	done
done
python3 -c "print('['*20000 + ']'*20000)" > "$T/req"; hit POST /campaigns 1
python3 -c "print('{\"notes\":\"' + 'a'*70000 + '\"}')" > "$T/req"; hit POST /campaigns 1
[ "$(curl -s -o /dev/null -w '%{http_code}' -H "Authorization: Bearer $TOKEN" \
    --data-binary @"$T/req" "$BASE/campaigns")" = 413 ] || fail "a 70 kB body is not 413"
echo "bad input: $n requests, each a 4xx with a JSON error"
[ "$(digest)" = "$before" ] || fail "the hostile requests changed the database"
[ "$(q "PRAGMA integrity_check")" = ok ] || fail "integrity_check"

# --- limits ---------------------------------------------------------------------
big=$(head -c 40000 /dev/zero | tr '\0' a)
c=$(curl -s -o /dev/null -w '%{http_code}' -H "X-Big: $big" "$BASE/status")
case $c in 4??) ;; *) fail "a 40 kB header got $c" ;; esac
python3 - "$PORT" <<'PY' || fail "connection limits"
import socket, sys, time
port = int(sys.argv[1])
socks = []
for i in range(40):
    s = socket.create_connection(("127.0.0.1", port)); socks.append(s)
# Wait (up to 20 s on a busy machine) until the server has refused the
# ones over the limit; a refused one stays refused.
closed = set()
t0 = time.time()
while len(closed) < 8 and time.time() - t0 < 20:
    time.sleep(0.2)
    for k, s in enumerate(socks):
        if k in closed: continue
        s.settimeout(0.01)
        try:
            if s.recv(1) == b"": closed.add(k)
        except socket.timeout:
            pass
        except ConnectionResetError:
            closed.add(k)
dropped = len(closed)
print("per-client limit: %d of 40 idle connections refused" % dropped)
for s in socks: s.close()
sys.exit(0 if 8 <= dropped <= 40 - 16 else 1)
PY
# slowloris: one header line a second; the others are served meanwhile
python3 - "$PORT" > "$T/slow.out" <<'PY' &
import socket, sys, time
s = socket.create_connection(("127.0.0.1", int(sys.argv[1])))
s.sendall(b"GET /status HTTP/1.1\r\nHost: x\r\n")
t0 = time.time()
try:
    while time.time() - t0 < 60:
        s.sendall(b"X-Slow: 1\r\n"); time.sleep(1)
        s.settimeout(0.01)
        try:
            if s.recv(1) == b"": break
        except socket.timeout: pass
except OSError:
    pass
print("dropped after %.0f s" % (time.time() - t0))
PY
slow=$!
for i in 1 2 3 4 5; do
	curl -sf -o /dev/null --max-time 20 "$BASE/status" || fail "not served during slowloris"
	sleep 1
done
wait "$slow"
cat "$T/slow.out"
# dropped at the 10 s limit, not before; late only by a busy machine
awk '{ exit !($3 >= 8 && $3 <= 40) }' "$T/slow.out" || fail "slowloris: $(cat "$T/slow.out")"
# failed tokens: 429 after a burst, and the token is never logged
# (a bucket of 20, one more every 2 s: 20 in a row and some more get the
# 429 however slowly a busy machine sends them; up to 100 are sent)
got429=0 i=0
while [ $got429 = 0 ] && [ $i -lt 100 ]; do
	i=$((i + 1))
	c=$(curl -s -o /dev/null -w '%{http_code}' -X POST -H 'Authorization: Bearer wrong-token-guess' "$BASE/campaigns/1/pause")
	[ "$c" = 429 ] && got429=1
	case $c in 401|429) ;; *) fail "a wrong token got $c" ;; esac
done
[ $got429 = 1 ] || fail "$i wrong tokens and no 429"
for f in "$T"/*.log "$T"/*.out; do
	grep -q "$TOKEN" "$f" && fail "the token is in $f"
done
kill -0 "$DAEMON" || fail "probed died"
echo ok
