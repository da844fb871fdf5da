#!/bin/sh
# strict_http.sh -- issue 12, strict HTTP with a real daemon over real
# sockets (raw requests from python3): a control byte or NUL anywhere in
# the target, raw or percent-encoded; Content-Length twice (equal or not);
# Content-Length with Transfer-Encoding; HTTP/1.1 without Host: 400, and
# nothing changes.  An unknown query argument is 400 naming it, on every
# route; the query arguments of the route table (daemon/http/http.c) are those
# openapi.json lists, route by route.
# resources: dds 177
set -eu
. "$(dirname "$0")/lib.sh"
DOMAIN=177
DB="$T/probed.db"

echo "== the route table and openapi.json agree on query arguments"
python3 - daemon/http/http.c daemon/http/openapi.json <<'PY' || fail "route table and openapi.json disagree"
import json, re, sys
rows = re.findall(r'^\s*\{ "([A-Z]+)",\s*"([^"]+)",\s*\w+,\s*[01],\s*(NULL|"[^"]*") \},',
                  open(sys.argv[1]).read(), re.M)
assert len(rows) >= 25, "could not read the route table (%d rows)" % len(rows)
api = json.load(open(sys.argv[2]))
params = api.get("components", {}).get("parameters", {})
bad = 0
for m, p, q in rows:
    table = set() if q == "NULL" else set(q.strip('"').split(","))
    op = api["paths"].get(p, {}).get(m.lower())
    if op is None:
        print("not in openapi.json:", m, p); bad = 1; continue
    doc = set()
    for x in op.get("parameters", []) + api["paths"][p].get("parameters", []):
        if "$ref" in x:
            x = params[x["$ref"].split("/")[-1]]
        if x["in"] == "query":
            doc.add(x["name"])
    if doc != table:
        print("%s %s: route table %s, openapi.json %s" % (m, p, sorted(table), sorted(doc)))
        bad = 1
print("   %d routes agree" % len(rows))
sys.exit(bad)
PY

start_daemon_any --sim
api POST /campaigns '{"name":"seed","repeats":1,"methods":[{"method":"direct","speed_mm_s":20}],"depth_mm":5,"hold_s":0}' >/dev/null
wait_for 60 "SELECT count(*) FROM campaigns WHERE status = 'completed'" 1
before=$(sqlite3 -batch "$DB" .dump | grep -v '^INSERT INTO audit' | sha256sum)

echo "== malformed requests: 400"
python3 - "$PORT" "$TOKEN" <<'PY' || fail "a malformed request was not refused"
import socket, sys
port, token = int(sys.argv[1]), sys.argv[2]
body = b'{"name":"smuggled","repeats":1,"methods":[{"method":"direct","speed_mm_s":20}],"depth_mm":5,"hold_s":0}'
auth = b"Authorization: Bearer " + token.encode() + b"\r\nContent-Type: application/json\r\n"
L = str(len(body)).encode()
def req(raw):
    s = socket.create_connection(("127.0.0.1", port), timeout=30)
    s.sendall(raw)
    data = b""
    try:
        while True:
            x = s.recv(65536)
            if not x:
                break
            data += x
    except socket.timeout:
        pass
    s.close()
    return data
H = b"Host: 127.0.0.1\r\n"
cases = [
    ("%00 in the path",        b"GET /campaigns/1%00/summary HTTP/1.1\r\n" + H + b"\r\n"),
    ("raw NUL in the path",    b"GET /campaigns/1\x00/summary HTTP/1.1\r\n" + H + b"\r\n"),
    ("raw 0x01 in the path",   b"GET /status\x01 HTTP/1.1\r\n" + H + b"\r\n"),
    ("%1F in a query value",   b"GET /trials?status=%1Fx HTTP/1.1\r\n" + H + b"\r\n"),
    ("%00 in a query value",   b"GET /trials?campaign=1%00 HTTP/1.1\r\n" + H + b"\r\n"),
    ("%7F in the path",        b"GET /status%7F HTTP/1.1\r\n" + H + b"\r\n"),
    ("Content-Length twice, equal",
     b"POST /campaigns HTTP/1.1\r\n" + H + auth + b"Content-Length: " + L + b"\r\nContent-Length: " + L + b"\r\n\r\n" + body),
    ("Content-Length twice, different",
     b"POST /campaigns HTTP/1.1\r\n" + H + auth + b"Content-Length: " + L + b"\r\nContent-Length: 2\r\n\r\n" + body),
    ("Content-Length with chunked",
     b"POST /campaigns HTTP/1.1\r\n" + H + auth + b"Content-Length: 2\r\nTransfer-Encoding: chunked\r\n\r\n" +
     hex(len(body))[2:].encode() + b"\r\n" + body + b"\r\n0\r\n\r\n"),
    ("HTTP/1.1 without Host",  b"GET /status HTTP/1.1\r\n\r\n"),
    ("Host twice",             b"GET /status HTTP/1.1\r\n" + H + H + b"\r\n"),
    ("unknown query argument", b"GET /trials?campagin=3 HTTP/1.1\r\n" + H + b"Connection: close\r\n\r\n"),
]
bad = 0
for name, raw in cases:
    r = req(raw)
    line = r.split(b"\r\n", 1)[0].decode(errors="replace")
    ok = line.startswith("HTTP/1.1 400") and (b'"error"' in r or b"malformed" in r)
    print("   %-34s %s %s" % (name, line, "" if ok else "<- want 400"))
    bad |= not ok
    if name == "unknown query argument" and b"campagin" not in r:
        print("   the 400 does not name the argument"); bad = 1
# Controls: the same requests, well formed, are served.
for name, raw in [("HTTP/1.0 without Host", b"GET /status HTTP/1.0\r\n\r\n"),
                  ("a known argument", b"GET /trials?campaign=1 HTTP/1.1\r\n" + H + b"Connection: close\r\n\r\n")]:
    line = req(raw).split(b"\r\n", 1)[0].decode()
    print("   %-34s %s" % (name, line))
    bad |= not line.startswith("HTTP/1.1 200")
sys.exit(bad)
PY
after=$(sqlite3 -batch "$DB" .dump | grep -v '^INSERT INTO audit' | sha256sum)
[ "$before" = "$after" ] || fail "a refused request changed the database"
[ "$(q "SELECT count(*) FROM campaigns WHERE name = 'smuggled'")" = 0 ] || fail "a smuggled campaign"

echo "== an unknown query argument on every route: 400 naming it"
routes=$(sed -n 's/^[[:space:]]*{ "\([A-Z]*\)",[[:space:]]*"\([^"]*\)".*/\1 \2/p' daemon/http/http.c)
printf '%s\n' "$routes" | while read -r m p; do
	u=$(printf '%s' "$p" | sed -e 's|{id}|1|' -e 's|{sid}|x|')
	c=$(curl -s -o "$T/body" -w '%{http_code}' -X "$m" -H "Authorization: Bearer $TOKEN" \
	    "http://127.0.0.1:$PORT$u?zzq=1") || fail "$m $u: no answer"
	[ "$c" = 400 ] && grep -q zzq "$T/body" || fail "$m $u?zzq=1: $c $(head -c 200 "$T/body")"
done
kill -TERM "$DAEMON"; exits_with 0 30 "$DAEMON"
echo "strict_http: ok"
