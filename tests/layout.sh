#!/bin/sh
# layout.sh -- the folders keep telling the architecture (issue 10): the
# experiment core (daemon/core/) includes no Cyclone, SQLite,
# libmicrohttpd or jansson header and reads no clock; the simulated rig's
# behaviour (daemon/rig/simrig.c) includes no DDS header; model/ includes
# nothing outside model/; no two headers include each other, in a cycle
# of any length, anywhere in the project's own sources; the test
# programs' DDS domains and HTTP ports never overlap.
# resources: none
set -eu
cd "$(dirname "$0")/.."
bad=$(grep -nE '#include <(dds/|sqlite3|microhttpd|jansson)' daemon/core/*.[ch] || true)
[ -z "$bad" ] || { echo "FAIL: the core includes I/O libraries:"; echo "$bad"; exit 1; }
bad=$(grep -nE '#include <dds/' daemon/rig/simrig.[ch] || true)
[ -z "$bad" ] || { echo "FAIL: the simulated rig includes DDS:"; echo "$bad"; exit 1; }
bad=$(grep -nE '\b(clock_gettime|gettimeofday|dds_time|time|nanosleep|usleep|sleep)\(' \
    daemon/core/*.c | grep -v '^\S*:[0-9]*:\s*\*' || true)
[ -z "$bad" ] || { echo "FAIL: the core reads a clock:"; echo "$bad"; exit 1; }
for f in model/*.[ch]; do
	for h in $(sed -n 's/^#include "\([^"]*\)".*/\1/p' "$f"); do
		[ -f "model/$h" ] || { echo "FAIL: $f includes $h, not in model/"; exit 1; }
	done
done
# Include cycles among the project's headers (by file name: the -I path
# puts every folder's headers in one name space).
python3 - <<'PY'
import glob, os, re, sys
files = [f for d in ("daemon", "daemon/core", "daemon/http", "daemon/rig",
    "daemon/cli", "daemon/tools", "storage", "model", "protocol-defs")
    for f in glob.glob(d + "/*.[ch]")]
byname = {os.path.basename(f): f for f in files}
inc = {}
for f in files:
    inc[os.path.basename(f)] = [h for h in re.findall(r'#include "([^"]+)"',
        open(f).read()) if h in byname and h != os.path.basename(f)]
state = {}
def visit(n, path):
    state[n] = 1
    for m in inc.get(n, []):
        if not m.endswith(".h"):
            continue
        if state.get(m) == 1:
            print("FAIL: include cycle: " + " -> ".join(path + [m]))
            sys.exit(1)
        if state.get(m) is None:
            visit(m, path + [m])
    state[n] = 2
for n in sorted(inc):
    if state.get(n) is None:
        visit(n, [n])
print("layout: %d files, no include cycle" % len(files))
PY
# Test programs run side by side (tests/run-tests -j): each declares the
# DDS domains and HTTP ports it uses on a "resources:" line, no two
# declarations overlap, and every domain or port a program names outright
# lies in its own (a unit test without the line uses none; a grep's
# pattern and port 1, where nothing listens, are not uses).
python3 - <<'PY'
import glob, os, re, sys
progs = [f for f in sorted(glob.glob("tests/*.sh")) if os.access(f, os.X_OK)]
progs += sorted(glob.glob("tests/test_*.c"))
def nums(spec):
    out = set()
    for w in spec.split():
        a, _, b = w.partition("-")
        out.update(range(int(a), int(b or a) + 1))
    return out
owner = {"dds": {}, "http": {}}
bad = []
for f in progs:
    text = open(f).read()
    decl = re.findall(r"^(?:#| \*) resources: (.*)$", text, re.M)
    if len(decl) > 1 or (not decl and f.endswith(".sh")):
        bad.append("%s: %d resources: lines, not 1" % (f, len(decl)))
        continue
    have = {"dds": set(), "http": set()}
    if decl and decl[0].strip() != "none":
        for part in decl[0].split(";"):
            kind, _, spec = part.strip().partition(" ")
            if kind not in have:
                bad.append("%s: resources: unknown kind %r" % (f, kind))
                continue
            have[kind] = nums(spec)
    for kind, ns in have.items():
        for n in sorted(ns):
            if n in owner[kind]:
                bad.append("%s: %s %d is %s's too" % (f, kind, n, owner[kind][n]))
            owner[kind][n] = f
    if max(have["dds"], default=0) > 232:
        bad.append("%s: a DDS domain above 232 (Cyclone's limit)" % f)
    code = "\n".join(l for l in text.split("\n")
        if not re.match(r"\s*(#|/?\*|//)", l) and "grep" not in l)
    named = {"dds": re.findall(r"(?:--domain[ =]|\bDOMAIN=|define \w*DOMAIN\s+)(\d+)", code),
        "http": re.findall(r"(?:127\.0\.0\.1:|\bPORT=|define \w*PORT\s+)(\d+)", code)}
    for kind, ns in named.items():
        for n in ns:
            if int(n) > 1 and int(n) not in have[kind]:
                bad.append("%s: names %s %s outside its resources: line" % (f, kind, n))
if bad:
    print("FAIL: the test programs' resources:")
    print("\n".join(bad))
    sys.exit(1)
print("layout: %d test programs, their DDS domains and HTTP ports apart" % len(progs))
PY
echo "layout: ok"
