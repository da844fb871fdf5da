# probed -- one non-recursive Makefile; everything it builds goes under build/.
#
#   make            build the daemon, the simulator and the tools
#   make run        install missing Debian packages, build, run the default
#                   campaign on the built-in simulator, print the tables
#                   (PORT=8080 DOMAIN=0: another port and DDS domain run it
#                   beside another daemon)
#   make install    the binaries, the systemd unit and the man pages under
#                   $(DESTDIR)$(PREFIX) (unit: $(DESTDIR)$(UNITDIR))
#   make test       install, build, run the unit and integration tests
#   make fuzz       build the libFuzzer harnesses (clang) under build/fuzz
#                   and run each for FUZZ_TIME seconds (default 20)
#   make asan       build everything under build/asan with AddressSanitizer
#                   and UndefinedBehaviorSanitizer (make test runs its suite)
#   make calibrate  fit the model's parameters to the paper's tables
#   make clean
#
# V=1 shows every command.

CC		?= cc
PKG_CONFIG	?= pkg-config
IDLC		?= idlc
BUILD		?= build
# One build directory, one flags stamp, however it is spelt (the tests pass
# it absolute): build and /path/to/tree/build are the same build.
override BUILD	:= $(patsubst $(CURDIR)/%,%,$(abspath $(BUILD)))
PREFIX		?= /usr/local
BINDIR		?= $(PREFIX)/bin
MANDIR		?= $(PREFIX)/share/man
UNITDIR		?= $(PREFIX)/lib/systemd/system
DESTDIR		?=

PKGS		:= CycloneDDS sqlite3 libmicrohttpd jansson libcrypto
TEST_PKGS	:= cmocka

WARN	:= -Wall -Wextra -Wshadow -Wstrict-prototypes -Wmissing-prototypes \
	   -Wmissing-declarations -Wpointer-arith -Wcast-qual -Wsign-compare
CFLAGS	?= -O2 -g
STD	:= c11
ALL_CFLAGS = -std=$(STD) -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE $(WARN) \
	     $(CFLAGS) -MMD -MP -I$(BUILD)/gen -Iprotocol-defs -Imodel \
	     -Istorage -Idaemon -Idaemon/core -Idaemon/http -Idaemon/rig \
	     $(shell $(PKG_CONFIG) --cflags $(PKGS) 2>/dev/null)
LDLIBS_ALL = $(shell $(PKG_CONFIG) --libs $(PKGS) 2>/dev/null || \
	     echo -lddsc -lsqlite3 -lmicrohttpd -ljansson -lcrypto) -lpthread -lm
CURL_LIBS = $(shell $(PKG_CONFIG) --libs libcurl 2>/dev/null || echo -lcurl)
TEST_LIBS = $(shell $(PKG_CONFIG) --libs $(TEST_PKGS) 2>/dev/null || echo -lcmocka)

ifeq ($(V),1)
Q :=
say :=
else
Q := @
say = @printf '  %-8s %s\n' $(1) $(2);
endif

# --- sources ----------------------------------------------------------------
IDL		:= $(wildcard protocol-defs/*.idl)
GEN_C		:= $(patsubst protocol-defs/%.idl,$(BUILD)/gen/%.c,$(IDL))
GEN_H		:= $(GEN_C:.c=.h)

MODEL_SRC	:= $(wildcard model/*.c)
STORE_SRC	:= $(wildcard storage/*.c)
PROTO_SRC	:= $(wildcard protocol-defs/*.c)
DAEMON_MAINS	:= daemon/probed.c daemon/rig/probesim.c daemon/cli/probectl.c
CORE_SRC	:= $(wildcard daemon/core/*.c)
# The folders tell the architecture: daemon/README.md.
DAEMON_SRC	:= $(filter-out $(DAEMON_MAINS),$(wildcard daemon/*.c \
		   daemon/http/*.c daemon/rig/*.c)) $(CORE_SRC)
TEST_SRC	:= $(wildcard tests/test_*.c)
TOOL_SRC	:= $(wildcard tests/tools/*.c)
FUZZ_SRC	:= $(wildcard tests/fuzz/fuzz_*.c)
BENCH_SRC	:= $(wildcard tests/bench/*.c)

obj = $(patsubst %.c,$(BUILD)/obj/%.o,$(1))

MODEL_LIB	:= $(BUILD)/libmodel.a
STORE_LIB	:= $(BUILD)/libstore.a
DAEMON_LIB	:= $(BUILD)/libprobed.a
LIBS		:= $(DAEMON_LIB) $(STORE_LIB) $(MODEL_LIB)

PROGS		:= $(BUILD)/probed $(BUILD)/probesim $(BUILD)/rigcheck \
		   $(if $(wildcard daemon/cli/probectl.c),$(BUILD)/probectl)
TESTS		:= $(patsubst tests/%.c,$(BUILD)/tests/%,$(TEST_SRC)) \
		   $(patsubst tests/tools/%.c,$(BUILD)/tools/%,$(TOOL_SRC))
FUZZERS		:= $(patsubst tests/fuzz/%.c,$(BUILD)/fuzz/%,$(FUZZ_SRC))
BENCHES		:= $(patsubst tests/bench/%.c,$(BUILD)/bench/%,$(BENCH_SRC))

.PHONY: all run install test calibrate bench deps deps-test deps-bench clean valgrind \
	fuzz fuzzers asan test-asan
.SECONDARY:
all: $(PROGS)

# A flags stamp: changing CFLAGS rebuilds everything.
FLAGS_STAMP := $(BUILD)/.flags
$(shell mkdir -p $(BUILD) && echo '$(CC) $(ALL_CFLAGS)' | cmp -s - $(FLAGS_STAMP) || \
	echo '$(CC) $(ALL_CFLAGS)' > $(FLAGS_STAMP))

# --- IDL ----------------------------------------------------------------------
$(BUILD)/gen/%.c $(BUILD)/gen/%.h: protocol-defs/%.idl
	$(call say,IDLC,$<)
	$(Q)mkdir -p $(BUILD)/gen && $(IDLC) -o $(BUILD)/gen $<

# The shipped Cyclone DDS configuration, embedded as a C string.
$(BUILD)/gen/ddsconf.h: protocol-defs/cyclonedds.xml
	$(call say,GEN,$@)
	$(Q)mkdir -p $(BUILD)/gen && { printf 'static const char ddsconf_xml[] =\n'; \
	    sed -e 's/\\/\\\\/g' -e 's/"/\\"/g' -e 's/^/"/' -e 's/$$/\\n"/' $<; \
	    printf ';\n'; } > $@

# --- objects ------------------------------------------------------------------
# rig.c takes samples in their serialized form to check them before they are
# decoded (see rig_take_topic()); Cyclone's ddsi_serdata.h needs GNU C (asm).
$(BUILD)/obj/daemon/rig/rig.o: STD := gnu11

$(BUILD)/obj/%.o: %.c $(FLAGS_STAMP) | $(GEN_H) $(BUILD)/gen/ddsconf.h
	$(call say,CC,$<)
	$(Q)mkdir -p $(dir $@) && $(CC) $(ALL_CFLAGS) -c -o $@ $<

$(BUILD)/obj/gen/%.o: $(BUILD)/gen/%.c $(FLAGS_STAMP)
	$(call say,CC,$<)
	$(Q)mkdir -p $(dir $@) && $(CC) $(ALL_CFLAGS) -c -o $@ $<

$(MODEL_LIB): $(call obj,$(MODEL_SRC))
	$(call say,AR,$@)
	$(Q)rm -f $@ && ar rcs $@ $^

$(STORE_LIB): $(call obj,$(STORE_SRC))
	$(call say,AR,$@)
	$(Q)rm -f $@ && ar rcs $@ $^

$(DAEMON_LIB): $(call obj,$(DAEMON_SRC) $(PROTO_SRC)) $(patsubst $(BUILD)/gen/%.c,$(BUILD)/obj/gen/%.o,$(GEN_C))
	$(call say,AR,$@)
	$(Q)rm -f $@ && ar rcs $@ $^

$(BUILD)/probed: $(call obj,daemon/probed.c) $(LIBS)
	$(call say,LD,$@)
	$(Q)$(CC) $(CFLAGS) -o $@ $^ $(LDLIBS_ALL)

$(BUILD)/probesim: $(call obj,daemon/rig/probesim.c) $(LIBS)
	$(call say,LD,$@)
	$(Q)$(CC) $(CFLAGS) -o $@ $^ $(LDLIBS_ALL)

$(BUILD)/probectl: $(call obj,daemon/cli/probectl.c) $(LIBS)
	$(call say,LD,$@)
	$(Q)$(CC) $(CFLAGS) -o $@ $^ $(LDLIBS_ALL) $(CURL_LIBS)

$(BUILD)/rigcheck: $(call obj,daemon/tools/rigcheck.c) $(LIBS)
	$(call say,LD,$@)
	$(Q)$(CC) $(CFLAGS) -o $@ $^ $(LDLIBS_ALL)

$(BUILD)/calibrate: $(call obj,daemon/tools/calibrate.c) $(LIBS)
	$(call say,LD,$@)
	$(Q)$(CC) $(CFLAGS) -o $@ $^ $(LDLIBS_ALL)

$(BUILD)/tests/%: $(call obj,tests/%.c) $(LIBS)
	$(call say,LD,$@)
	$(Q)mkdir -p $(dir $@) && $(CC) $(CFLAGS) -o $@ $^ $(LDLIBS_ALL) $(TEST_LIBS) $(CURL_LIBS)

$(BUILD)/tools/%: $(call obj,tests/tools/%.c) $(LIBS)
	$(call say,LD,$@)
	$(Q)mkdir -p $(dir $@) && $(CC) $(CFLAGS) -o $@ $^ $(LDLIBS_ALL)

# A harness links libFuzzer's main; its objects are built with CFLAGS
# carrying -fsanitize=fuzzer-no-link (see `fuzz` below).
# Cyclone's CDR stream header uses GNU asm: that harness is gnu11.
$(BUILD)/obj/tests/fuzz/fuzz_rig_topics.o: ALL_CFLAGS += -std=gnu11
# The simulator's own objects at -O3 (issue 14): about 17% fewer
# instructions per trial, output bit for bit the same as at -O2 (make
# bench's digests); `make MODEL_OPT=` builds them with CFLAGS alone.
MODEL_OPT ?= -O3
$(call obj,$(MODEL_SRC)): ALL_CFLAGS += $(MODEL_OPT)

$(BUILD)/fuzz/%: $(call obj,tests/fuzz/%.c) $(LIBS)
	$(call say,LD,$@)
	$(Q)mkdir -p $(dir $@) && $(CC) $(CFLAGS) -fsanitize=fuzzer -o $@ $^ $(LDLIBS_ALL)

# Assets the HTTP server embeds with .incbin: -MMD cannot see them.
$(BUILD)/obj/daemon/http/http_assets.o: $(wildcard daemon/http/web/index.html daemon/http/openapi.json)

$(BUILD)/bench/%: $(call obj,tests/bench/%.c) $(LIBS)
	$(call say,LD,$@)
	$(Q)mkdir -p $(dir $@) && $(CC) $(CFLAGS) -o $@ $^ $(LDLIBS_ALL)

# --- the user's commands ----------------------------------------------------------
deps:
	$(Q).ci/install-deps

deps-test:
	$(Q).ci/install-deps --test

deps-bench:
	$(Q).ci/install-deps --bench

RUN_DB ?= $(BUILD)/run/probed.db
PORT	?= 8080
DOMAIN	?= 0
run: deps
	$(Q)$(MAKE) --no-print-directory all
	$(Q)mkdir -p $(dir $(RUN_DB))
	$(Q)echo "database: $(RUN_DB)"
	$(Q)$(BUILD)/probed --sim --once --db $(RUN_DB) \
	    --http 127.0.0.1:$(PORT) --domain $(DOMAIN)

# The unit names the installed binary: @BINDIR@ is $(BINDIR) without DESTDIR.
install: all
	$(Q)install -d $(DESTDIR)$(BINDIR) $(DESTDIR)$(UNITDIR) \
	    $(DESTDIR)$(MANDIR)/man1 $(DESTDIR)$(MANDIR)/man8
	$(Q)install -m 0755 $(PROGS) $(DESTDIR)$(BINDIR)/
	$(Q)sed 's|@BINDIR@|$(BINDIR)|g' dist/probed.service.in \
	    > $(DESTDIR)$(UNITDIR)/probed.service
	$(Q)chmod 0644 $(DESTDIR)$(UNITDIR)/probed.service
	$(Q)install -m 0644 dist/probed.8 $(DESTDIR)$(MANDIR)/man8/
	$(Q)install -m 0644 dist/probectl.1 $(DESTDIR)$(MANDIR)/man1/
	$(Q)echo "installed under $(DESTDIR)$(PREFIX); unit $(DESTDIR)$(UNITDIR)/probed.service"

# The suite runs TEST_JOBS programs at a time (tests/run-tests -j): most
# wait on a real-time rig far more than they compute, and each owns its DDS
# domains and HTTP ports (tests/layout.sh checks that no two overlap).
# The sanitizer suite runs at most two: its rigs are several times slower,
# and three at a time on 2 cores stalled one past its liveliness lease (250
# ms of wall time), which faults a trial as the contract says it must.
TEST_JOBS	?= 3
export PROBED_TEST_JOBS ?= $(TEST_JOBS)
ASAN_TEST_JOBS	?= $(if $(filter 1,$(PROBED_TEST_JOBS)),1,2)

test: deps-test
	$(Q)$(MAKE) --no-print-directory all $(TESTS)
	$(Q)tests/run-tests $(BUILD)
	$(Q)$(MAKE) --no-print-directory test-asan

# --- sanitizers and fuzzing (clang) -------------------------------------------
SAN_CFLAGS	:= -O1 -g -fsanitize=address,undefined -fno-omit-frame-pointer \
		   -fno-sanitize-recover=undefined
FUZZ_CFLAGS	:= $(SAN_CFLAGS) -fsanitize=fuzzer-no-link
FUZZ_TIME	?= 20

asan:
	$(Q)$(MAKE) --no-print-directory BUILD=$(BUILD)/asan CC=clang \
	    CFLAGS="$(SAN_CFLAGS)" all $(patsubst $(BUILD)/%,$(BUILD)/asan/%,$(TESTS))

# The whole suite again, under ASan + UBSan + LSan.  Every process a test
# starts writes any report into $(SAN_LOGS); one report fails the target.
SAN_LOGS	= $(abspath $(BUILD)/asan/sanitizer-reports)
test-asan: asan
	$(Q)echo "sanitizer suite ($(BUILD)/asan):"
	$(Q)rm -rf $(SAN_LOGS) && mkdir -p $(SAN_LOGS) && rc=0; \
	PROBED_TEST_SANITIZERS=1 PROBED_TEST_JOBS=$(ASAN_TEST_JOBS) PROBED_TEST_CC=clang PROBED_TEST_CFLAGS="$(SAN_CFLAGS)" \
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:log_path=$(SAN_LOGS)/asan \
	UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1:log_path=$(SAN_LOGS)/ubsan \
	LSAN_OPTIONS=suppressions=$(abspath tests/lsan.supp):print_suppressions=0 \
	    tests/run-tests $(BUILD)/asan || rc=1; \
	for r in $(SAN_LOGS)/*; do [ -f "$$r" ] || continue; rc=1; \
	    echo "--- sanitizer report $$r"; head -n 40 "$$r"; done; exit $$rc

fuzzers: $(FUZZERS)

fuzz: deps-test
	$(Q)$(MAKE) --no-print-directory BUILD=$(BUILD)/fuzz CC=clang \
	    CFLAGS="$(FUZZ_CFLAGS)" fuzzers
	$(Q)tests/fuzz/run-fuzz $(BUILD)/fuzz $(FUZZ_TIME)

bench: deps-bench
	$(Q)$(MAKE) --no-print-directory all $(BENCHES)
	$(Q)tests/bench/run-bench $(BUILD)

calibrate: deps
	$(Q)$(MAKE) --no-print-directory $(BUILD)/calibrate
	$(Q)$(BUILD)/calibrate

clean:
	rm -rf $(BUILD)

-include $(shell find $(BUILD)/obj -name '*.d' 2>/dev/null)
