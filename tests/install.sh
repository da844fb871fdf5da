#!/bin/sh
# install.sh -- `make install` under a DESTDIR: the binaries, the systemd
# unit (accepted by `systemd-analyze verify`, without a single warning, with
# its hardening), the man pages (every option of probed.c's probed_opts[]
# and of probectl.c's pctl_opts[], every probectl command and every exit
# code in them and in --help); `make run` passes PORT= and DOMAIN=; the
# daemon's start-up line names the URL, the database and the token file.
# DDS domain 59.
# resources: dds 59; http 18159
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
BUILD=$(cd "${BUILD:-build}" && pwd)
T=${TEST_TMP:-$(mktemp -d "${TMPDIR:-/tmp}/probed-install.XXXXXX")}
R="$T/root"
pid=
fail() { echo "FAIL: $*"; exit 1; }
cleanup() { rc=$?; [ -n "$pid" ] && { kill "$pid" && wait "$pid"; } 2>/dev/null; exit $rc; }
trap cleanup EXIT
cd "$top"
# mk ARGS...: make on the suite's build with the compiler and flags that
# built it (the sanitizer suite's, from make test-asan): any other would
# rebuild the binaries the tests beside this one are running
mk() {
	if [ -n "${PROBED_TEST_CC:-}" ]; then
		make --no-print-directory CC="$PROBED_TEST_CC" \
		    CFLAGS="${PROBED_TEST_CFLAGS:-}" BUILD="$BUILD" "$@"
	else
		make --no-print-directory BUILD="$BUILD" "$@"
	fi
}
stamp() { ls -l --time-style=+%s.%N "$BUILD/probed" "$BUILD/.flags"; }
built=$(stamp)

# --- make install -------------------------------------------------------------
mk -s DESTDIR="$R" PREFIX=/usr/local install \
    > "$T/install.log" 2>&1 || { cat "$T/install.log"; fail "make install"; }
[ "$(stamp)" = "$built" ] || { cat "$T/install.log"; fail "make install rebuilt \
the suite's binaries (another compiler, flags or spelling of BUILD)"; }
for f in bin/probed bin/probesim bin/probectl; do
	[ -x "$R/usr/local/$f" ] || fail "$f not installed executable"
done
unit="$R/usr/local/lib/systemd/system/probed.service"
for f in "$unit" "$R/usr/local/share/man/man8/probed.8" \
    "$R/usr/local/share/man/man1/probectl.1"; do
	[ -f "$f" ] || fail "$f not installed"
done
grep -q '^ExecStart=/usr/local/bin/probed ' "$unit" ||
	fail "the unit's ExecStart does not name the installed binary"
grep -q '@[A-Z]*@' "$unit" && fail "an unreplaced @...@ in the unit"
for d in StateDirectory=probed ProtectSystem=strict NoNewPrivileges=yes \
    PrivateTmp=yes ProtectHome=yes PrivateDevices=yes DynamicUser=yes \
    CapabilityBoundingSet= SystemCallFilter=@system-service; do
	grep -qx "$d" "$unit" || fail "the unit lacks $d"
done
echo "ok: make install"

# --- systemd-analyze verify -------------------------------------------------
# Under --root the unit's binary and man pages are the DESTDIR's; the root
# needs the system's targets and slices, which the unit's dependencies name.
command -v systemd-analyze >/dev/null ||
	fail "systemd-analyze is not installed (.ci/install-deps --test)"
mkdir -p "$R/lib/systemd/system"
cp -a /lib/systemd/system/*.target /lib/systemd/system/*.slice \
    "$R/lib/systemd/system/" 2>/dev/null || true
verify() {	# $1 unit path inside the root; output to $T/verify.out
	MANPATH="$R/usr/local/share/man" systemd-analyze verify --root="$R" \
	    "$1" > "$T/verify.out" 2>&1
}
verify /usr/local/lib/systemd/system/probed.service ||
	{ cat "$T/verify.out"; fail "systemd-analyze verify"; }
[ -s "$T/verify.out" ] && { cat "$T/verify.out"; fail "systemd-analyze verify warned"; }
# the check can fail: a bad value, and a missing binary
sed 's/^ProtectSystem=strict/ProtectSystem=bogus/' "$unit" > "${unit%/*}/bad1.service"
sed 's|^ExecStart=/usr/local/bin/probed|ExecStart=/usr/local/bin/nothere|' "$unit" \
    > "${unit%/*}/bad2.service"
for b in bad1 bad2; do
	verify "/usr/local/lib/systemd/system/$b.service" || true
	[ -s "$T/verify.out" ] || fail "systemd-analyze verify accepts $b.service"
	rm -f "${unit%/*}/$b.service"
done
echo "ok: systemd-analyze verify (and it refuses a broken unit)"

# --- every option and exit code in the man pages and --help ------------------
opts_of() {	# $1 file, $2 the table's name
	sed -n "/^} $2\[\] = {/,/^};/p" "$1" | grep -o '{ "[a-z-]*"' |
	    sed 's/{ "//; s/"$//'
}
man8="$R/usr/local/share/man/man8/probed.8"
man1="$R/usr/local/share/man/man1/probectl.1"
"$BUILD/probed" --help > "$T/probed.help"
"$BUILD/probectl" --help > "$T/probectl.help"
n=0
for o in $(opts_of daemon/probed.c probed_opts); do
	m=$(printf '%s' "$o" | sed 's/-/\\\\-/g')
	grep -q "^\.[BIR]* \\\\-\\\\-$m\\b" "$man8" || fail "probed.8 lacks --$o"
	grep -q -- "--$o\\b" "$T/probed.help" || fail "probed --help lacks --$o"
	n=$((n + 1))
done
[ $n -ge 15 ] || fail "found only $n options in probed.c"
for o in $(opts_of daemon/cli/probectl.c pctl_opts) help; do
	m=$(printf '%s' "$o" | sed 's/-/\\\\-/g')
	grep -q "^\.[BIR]* \\\\-\\\\-$m\\b" "$man1" || fail "probectl.1 lacks --$o"
	grep -q -- "--$o\\b" "$T/probectl.help" || fail "probectl --help lacks --$o"
done
sed -n '/^} pctl_cmds\[\] = {/,/^};/p' daemon/cli/probectl.c |
    grep -o '^	{ "[a-z]*",	*\(NULL\|"[a-z]*"\)' |
    sed 's/^	{ "//; s/",	*NULL//; s/",	*"/ /; s/"$//' > "$T/cmds"
[ "$(wc -l < "$T/cmds")" -ge 19 ] || fail "found only $(wc -l < "$T/cmds") probectl commands"
while read -r c; do
	grep -q "^\.B[I]* \"*$c\\b" "$man1" || fail "probectl.1 lacks the command \"$c\""
	grep -q "^  $c\\b" "$T/probectl.help" || fail "probectl --help lacks \"$c\""
done < "$T/cmds"
for c in 0 1 2; do
	grep -q "^  $c  " "$T/probed.help" || fail "probed --help lacks exit code $c"
	grep -q "^\.B $c\$" "$man8" || fail "probed.8 lacks exit code $c"
done
for c in 0 1 2 3 4 5 6 7 8; do
	grep -q "^  $c  " "$T/probectl.help" || fail "probectl --help lacks exit code $c"
	grep -q "^\.B $c\$" "$man1" || fail "probectl.1 lacks exit code $c"
done
for v in PROBED_URL PROBED_TOKEN /var/lib/probed/probed.token ./probed.token; do
	grep -q -- "$v" "$T/probectl.help" || fail "probectl --help does not say $v"
done
if command -v man >/dev/null; then
	for m in "$man8" "$man1"; do
		w=$(LC_ALL=C.UTF-8 MANWIDTH=80 man --warnings -l "$m" 2>&1 >/dev/null) || fail "man $m"
		[ -z "$w" ] || { echo "$w"; fail "man --warnings: $m"; }
	done
fi
echo "ok: $n options of probed, every probectl option, command and exit code documented"

# --- make run PORT= DOMAIN=, and the start-up line ------------------------------
mk -n run PORT=18159 DOMAIN=59 > "$T/run.n"
grep -q -- '--http 127.0.0.1:18159 --domain 59' "$T/run.n" ||
	{ cat "$T/run.n"; fail "make run ignores PORT= or DOMAIN="; }
mk -n run > "$T/run.n"
grep -q -- '--http 127.0.0.1:8080 --domain 0' "$T/run.n" ||
	fail "make run's defaults are not port 8080, domain 0"
"$BUILD/probed" --sim --db "$T/s.db" --http 127.0.0.1:0 --domain 59 \
    > "$T/probed.log" 2>&1 &
pid=$!
end=$(( $(date +%s) + 60 ))
until grep -q 'serving http' "$T/probed.log"; do
	[ "$(date +%s)" -gt $end ] && { cat "$T/probed.log"; fail "no start-up line in 60 s"; }
	sleep 0.1
done
grep -Eq "serving http://127\.0\.0\.1:[0-9]+/ database $T/s\.db token file $T/probed\.token DDS domain 59" \
    "$T/probed.log" || { cat "$T/probed.log"; fail "the start-up line"; }
[ "$(stamp)" = "$built" ] || fail "make -n run changed the suite's build"
echo "ok: make run PORT= DOMAIN=; the start-up line: $(grep -o 'serving.*' "$T/probed.log")"
