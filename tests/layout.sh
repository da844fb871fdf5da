#!/bin/sh
# layout.sh -- the folders keep telling the architecture (issue 10): the
# experiment core (daemon/core/) includes no Cyclone, SQLite,
# libmicrohttpd or jansson header and reads no clock; the simulated rig's
# behaviour (daemon/rig/simrig.c) includes no DDS header; model/ includes
# nothing outside model/; no two headers include each other, in a cycle
# of any length, anywhere in the project's own sources.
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
echo "layout: ok"
