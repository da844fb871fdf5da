#!/bin/sh
# answered.sh -- issue 15: an operator command is answered only once it is
# committed, also while the writer thread has a backlog of rows to insert
# (an unpaced in-process simulator): right after each 201, another process
# (Python's sqlite3 module, read-only) sees the campaign and its audit row,
# and right after a pause, a resume and an abort, their audit rows.  It
# catches a reply sent even a moment before the commit: a daemon that
# answered first and committed right after failed it 4 times in 6.
# resources: dds 215; http 18630
set -eu
. "$(dirname "$0")/lib.sh"
DOMAIN=215
PORT=18630
DB="$T/answered/probed.db"; mkdir -p "$T/answered"
LONG='{"name":"answered","methods":[{"method":"direct","speed_mm_s":1}],"repeats":40}'
SHORT='{"name":"answered-short","methods":[{"method":"direct","speed_mm_s":2}],
    "depth_mm":10,"repeats":1,"hold_s":1}'

start_daemon --sim
api POST /campaigns "$LONG" >/dev/null
[ "$CODE" = 201 ] || fail "submit: $CODE"
wait_for 60 "SELECT count(*) > 0 FROM force_samples"
# The checks run in one Python process, a sqlite3 connection open beside
# the HTTP one, so "right after" is microseconds, not a shell's fork.
python3 - "$DB" "$PORT" "$TOKEN" "$SHORT" <<'PY' || fail "a command answered before its commit"
import http.client, json, sqlite3, sys
db, port, token, short = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
hc = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
hdr = {"Authorization": f"Bearer {token}", "X-Operator": "tests",
       "Content-Type": "application/json"}
def post(path, body=""):
    hc.request("POST", path, body, hdr)
    r = hc.getresponse()
    return r.status, r.read()
for i in range(15):
    code, body = post("/campaigns", short)
    if code != 201:
        sys.exit(f"submit {i}: {code} {body!r}")
    cid = json.loads(body)["id"]
    if con.execute("SELECT count(*) FROM campaigns WHERE id = ?", (cid,)).fetchone()[0] != 1:
        sys.exit(f"submit {i}: 201 before campaign {cid} was committed")
    if con.execute("SELECT count(*) FROM audit WHERE action = 'submit' AND campaign_id = ?",
                   (cid,)).fetchone()[0] != 1:
        sys.exit(f"submit {i}: 201 before its audit row was committed")
if con.execute("SELECT status FROM campaigns WHERE id = 1").fetchone()[0] != "running":
    sys.exit("campaign 1 ended before the submits did (too short for this machine?)")
# The long campaign (1) still records: pause, resume and abort it, each
# audited before its reply; the short ones wait behind it.
for a in ("pause", "resume", "abort"):
    code, body = post(f"/campaigns/1/{a}")
    if code == 409:
        continue
    if code not in (200, 202):
        sys.exit(f"{a}: {code} {body!r}")
    if con.execute("SELECT count(*) FROM audit WHERE action = ? AND campaign_id = 1",
                   (a,)).fetchone()[0] != 1:
        sys.exit(f"{a}: answered before its audit row was committed")
PY
[ "$(q "SELECT count(*) FROM force_samples")" -gt 0 ] || fail "nothing recorded"
echo "   15 submits, a pause, a resume and an abort answered after their commit, beside $(q "SELECT count(*) FROM force_samples") force rows"
echo "answered: ok"
