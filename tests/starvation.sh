#!/bin/sh
# starvation.sh -- issue 12, no starvation: 1,000 half-open connections
# (a request line and one header, never finished) from 50 loopback
# addresses, 127.0.1.1 .. 127.0.1.50, 20 each (under the per-address cap;
# Linux routes all of 127/8 to lo), are held while an operator on
# 127.0.0.1 asks for /status and aborts the running campaign.  Both must
# be answered while every one of the 1,000 is still held (before the fix
# they were refused until the slowloris guard dropped the crowd, 10 s
# later).  The times are printed beside the issue's 1 s criterion, not
# asserted: a test does not assert a duration on a shared machine.  A
# pause for a lapse of the rig on a loaded host before the first insertion
# is resumed (lib.sh resume_lapse); one later is aborted with the rest.
# resources: dds 179
set -eu
. "$(dirname "$0")/lib.sh"
DOMAIN=179
DB="$T/probed.db"
printf '%s' '{"name":"starve","methods":[{"method":"direct","speed_mm_s":1}],
    "depth_mm":20,"repeats":2,"hold_s":5}' > "$T/camp.json"
start_daemon_any --sim --pace 1 --campaign "$T/camp.json"
inserting 60 1

python3 - "$PORT" "$TOKEN" <<'PY' || fail "the operator was starved"
import resource, socket, sys, time
port, token = int(sys.argv[1]), sys.argv[2]
N_ADDR, PER_ADDR = 50, 20
soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
want = N_ADDR * PER_ADDR + 64
if soft < want:
    resource.setrlimit(resource.RLIMIT_NOFILE, (min(want, hard), hard))

crowd = []
t0 = time.monotonic()
for a in range(1, N_ADDR + 1):
    for i in range(PER_ADDR):
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        s.bind(("127.0.1.%d" % a, 0))
        s.settimeout(30)
        s.connect(("127.0.0.1", port))
        s.sendall(b"GET /status HTTP/1.1\r\nHost: 127.0.0.1\r\n")   # never finished
        crowd.append(s)
print("   %d half-open connections from %d addresses in %.2f s" %
      (len(crowd), N_ADDR, time.monotonic() - t0))
time.sleep(0.5)		# let the server take them all in

def ask(method, path, auth):
    t = time.monotonic()
    s = socket.create_connection(("127.0.0.1", port), timeout=30)
    s.sendall(("%s %s HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n"
               "X-Operator: starvation\r\n%sContent-Length: 0\r\n\r\n" %
               (method, path, "Authorization: Bearer %s\r\n" % token if auth else "")).encode())
    data = b""
    try:
        while True:
            x = s.recv(65536)
            if not x:
                break
            data += x
    except (socket.timeout, ConnectionResetError):
        pass
    s.close()
    return data.split(b"\r\n", 1)[0].decode(errors="replace"), time.monotonic() - t

def held():
    n = 0
    for s in crowd:
        try:
            s.setblocking(False)
            if s.recv(1, socket.MSG_PEEK) == b"":
                continue        # closed by the server
        except BlockingIOError:
            pass                # open, nothing to read: held
        except OSError:
            continue
        n += 1
    return n

bad = 0
times = []
for k in range(5):
    line, dt = ask("GET", "/status", False)
    times.append(dt)
    print("   GET /status: %s in %.0f ms" % (line, dt * 1000))
    bad |= not line.startswith("HTTP/1.1 200")
line, dt_abort = ask("POST", "/campaigns/1/abort", True)
print("   POST /campaigns/1/abort: %s in %.0f ms" % (line, dt_abort * 1000))
bad |= not (line.startswith("HTTP/1.1 202") or line.startswith("HTTP/1.1 200"))
n = held()
age = time.monotonic() - t0
print("   still held after the answers: %d of %d (the crowd %.1f s old)" % (n, len(crowd), age))
# The daemon drops a connection without whole headers 10 s after it came
# (HTTP_HEADER_S): past 8 s the first of the crowd may rightly be gone.
if age < 8:
    bad |= n != len(crowd)
else:
    print("   (a slow machine: the crowd is older than 8 s, its hold not checked)")
worst = max(times + [dt_abort])
print("   worst answer %.0f ms (issue 12's criterion: within 1000 ms)%s" %
      (worst * 1000, "" if worst < 1 else "  <- over 1 s on this machine now"))
for s in crowd:
    s.close()
sys.exit(bad)
PY
wait_for 60 "SELECT status FROM campaigns WHERE id = 1" aborted
curl -sf -o /dev/null "http://127.0.0.1:$PORT/status" || fail "/status after the crowd left"
kill -TERM "$DAEMON"; exits_with 0 30 "$DAEMON"
echo "starvation: ok"
