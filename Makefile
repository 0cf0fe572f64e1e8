# mocapd - GNU Makefile. Objects under $(BUILD)/, binaries in $(BUILD)/bin/.
#
#   make deps    install the Debian packages that are missing (as root)
#   make         build everything (default: all)
#   make test    deps, build, run every test: one "N passed, N failed" line
#   make demo    deps, build, run the daemon on the simulated rig for ~10 s
#   make bench   deps, build, run the benchmarks
#   make sweep   the scenario tests over twelve seeds: figures for docs
#   make asan    ASan+UBSan build under build/asan and its test run
#   make fuzz    libFuzzer (clang, ASan+UBSan) on every fuzz target, 10^7
#                executions each (FUZZ_EXECS=N), under build/libfuzzer
#   make soak-web  mocap-web's RSS over 30 min of clients (tools/soak_web.sh)
#   make fuzz-corpus  remake the camera-frame fuzz seeds (after an LCM change)
#   make install PREFIX=/usr DESTDIR=/tmp/stage
#   make clean

PREFIX ?= /usr/local
DESTDIR ?=
BUILD ?= build
SAN ?=

CC ?= gcc
CXX ?= g++
PKG_CONFIG ?= pkg-config
# The lcm-gen that matches the liblcm we link (pip's lcm puts another on PATH).
LCM_GEN ?= $(shell $(PKG_CONFIG) --variable=prefix lcm 2>/dev/null || echo /usr)/bin/lcm-gen

# Every dependency comes through pkg-config.
PKGS := lcm glib-2.0 inih libsystemd opencv4 eigen3 flann liblz4 libgpiod \
	libusb-1.0 libfreenect libopenni2 libsodium liblo

WARN := -Wall -Wextra -Werror -Wshadow -Wpointer-arith -Wcast-qual \
	-Wsign-compare -Wno-unused-parameter
CWARN := $(WARN) -Wstrict-prototypes -Wmissing-prototypes
OPT := -O2 -g -fstack-protector-strong -fno-strict-aliasing
ifeq ($(SAN),1)
OPT := -O1 -g -fsanitize=address,undefined -fno-omit-frame-pointer \
	-fno-sanitize-recover=undefined
SANLD := -fsanitize=address,undefined
endif
# FUZZER=1: clang with libFuzzer's coverage on every object (make fuzz).
ifeq ($(FUZZER),1)
CC := clang-14
CXX := clang++-14
OPT := -O1 -g -fsanitize=fuzzer-no-link,address,undefined \
	-fno-omit-frame-pointer -fno-sanitize-recover=undefined
SANLD := -fsanitize=address,undefined
# clang also flags static functions used only where gcc sees a use
WARN += -Wno-unused-function
# libFuzzer's convention: fuzz_tracker.c fuzzes small frames under it
CPPFLAGS += -DFUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
endif

# -isystem: third-party headers are not ours to warn about.
PKG_CFLAGS = $(patsubst -I%,-isystem %,$(shell $(PKG_CONFIG) --cflags $(PKGS) 2>/dev/null))
PKG_LIBS = $(shell $(PKG_CONFIG) --libs $(PKGS) 2>/dev/null) -llz4

GEN := $(BUILD)/gen
CPPFLAGS += -I. -I$(GEN) -D_GNU_SOURCE -DMOCAP_PREFIX='"$(PREFIX)"' -MMD -MP
CFLAGS := -std=c11 $(CWARN) $(OPT)
CXXFLAGS := -std=c++17 $(WARN) $(OPT) -fvisibility=hidden
LDFLAGS += $(SANLD) -pthread
LDLIBS = $(PKG_LIBS) -lm -ldl

# Sources, by directory. main.c and the tools are programs, the rest is
# the library every program and test links.
LCM_TYPES := $(wildcard lcm_types/*.lcm)
GEN_C := $(patsubst lcm_types/%.lcm,$(GEN)/mocap_%.c,$(LCM_TYPES))
LIB_C := $(filter-out daemon/main.c,$(wildcard daemon/*.c)) \
	$(wildcard model/*.c util/*.c drivers/*.c drivers/*/*.c web/*.c)
LIB_CXX := $(wildcard fusion/*.cpp tracker/*.cpp)
TOOL_SRC := $(wildcard tools/*.c tools/*.cpp)
TEST_SRC := $(wildcard tests/*/test_*.c tests/*/test_*.cpp)
FUZZ_SRC := $(wildcard tests/fuzz/fuzz_*.c)
BENCH_SRC := $(wildcard tests/bench/bench_*.c tests/bench/bench_*.cpp)

obj = $(patsubst %,$(BUILD)/obj/%.o,$(1))
LIB_OBJ := $(call obj,$(LIB_C) $(LIB_CXX)) $(GEN_C:%.c=%.o)
LIB := $(BUILD)/libmocap.a
TOOLS := $(foreach t,$(TOOL_SRC),$(BUILD)/bin/$(subst _,-,$(basename $(notdir $(t)))))
TESTS := $(foreach t,$(TEST_SRC),$(BUILD)/tests/$(basename $(t:tests/%=%)))
FUZZ := $(foreach t,$(FUZZ_SRC),$(BUILD)/fuzz/$(basename $(notdir $(t))))
BENCH := $(foreach t,$(BENCH_SRC),$(BUILD)/bench/$(basename $(notdir $(t))))
SHIM := $(BUILD)/lib/malloc_count.so
NO_LCM_SELECT := $(BUILD)/lib/no_lcm_select.so
FAKE_FREENECT := $(BUILD)/lib/fake_freenect.so
FACE := $(BUILD)/share/face.ppm

.PHONY: all deps test demo bench asan fuzz install clean check sweep
all: $(BUILD)/bin/mocapd $(TOOLS) $(SHIM) $(NO_LCM_SELECT) $(FAKE_FREENECT) $(FACE) $(BUILD)/py/.stamp

deps:
	@sh tools/deps.sh

# lcm-gen output is generated here, never committed.
$(GEN)/.stamp: $(LCM_TYPES)
	@mkdir -p $(GEN)
	$(LCM_GEN) -c --c-cpath $(GEN) --c-hpath $(GEN) $(LCM_TYPES)
	@touch $@
# (a recipe, so that make looks at the files again once lcm-gen ran)
$(GEN_C): $(GEN)/.stamp
	@:
# Python bindings, for the tests that read streams and takes as any other
# LCM client would.
$(BUILD)/py/.stamp: $(LCM_TYPES)
	@mkdir -p $(BUILD)/py
	$(LCM_GEN) -p --ppath $(BUILD)/py $(LCM_TYPES)
	@touch $@
$(GEN)/%.o: $(GEN)/%.c
	$(CC) $(CPPFLAGS) $(PKG_CFLAGS) -std=c11 $(OPT) -c $< -o $@

# The installed face image's path is compiled in: a new PREFIX rebuilds it.
PREFIX_STAMP := $(BUILD)/prefix.stamp
$(PREFIX_STAMP): FORCE
	@mkdir -p $(BUILD)
	@echo '$(PREFIX)' | cmp -s - $@ || echo '$(PREFIX)' >$@
$(call obj,drivers/sim/sim.c): $(PREFIX_STAMP)
.PHONY: FORCE
FORCE:

$(BUILD)/obj/%.c.o: %.c | $(GEN)/.stamp
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(PKG_CFLAGS) $(CFLAGS) -c $< -o $@
$(BUILD)/obj/%.cpp.o: %.cpp | $(GEN)/.stamp
	@mkdir -p $(dir $@)
	$(CXX) $(CPPFLAGS) $(PKG_CFLAGS) $(CXXFLAGS) -c $< -o $@

$(LIB): $(LIB_OBJ)
	@rm -f $@
	ar rcs $@ $^

$(BUILD)/bin/mocapd: $(call obj,daemon/main.c) $(LIB)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(LDLIBS) -o $@

define tool_rule
$(BUILD)/bin/$(subst _,-,$(basename $(notdir $(1)))): $(call obj,$(1)) $(LIB)
	@mkdir -p $$(dir $$@)
	$$(CXX) $$(LDFLAGS) $$^ $$(LDLIBS) -o $$@
endef
$(foreach t,$(TOOL_SRC),$(eval $(call tool_rule,$(t))))
# Only mocap-web links libwebsockets (the daemon does not).
LWS_CFLAGS = $(patsubst -I%,-isystem %,$(shell $(PKG_CONFIG) --cflags libwebsockets 2>/dev/null))
LWS_LIBS = $(shell $(PKG_CONFIG) --libs libwebsockets 2>/dev/null)
$(call obj,tools/mocap_web.c): PKG_CFLAGS += $(LWS_CFLAGS)
$(BUILD)/bin/mocap-web: LDLIBS += $(LWS_LIBS)

define test_rule
$(BUILD)/tests/$(basename $(1:tests/%=%)): $(call obj,$(1)) $(LIB)
	@mkdir -p $$(dir $$@)
	$$(CXX) $$(LDFLAGS) $$^ $$(LDLIBS) -o $$@
endef
$(foreach t,$(TEST_SRC),$(eval $(call test_rule,$(t))))

define bench_rule
$(BUILD)/bench/$(basename $(notdir $(1))): $(call obj,$(1)) $(LIB)
	@mkdir -p $$(dir $$@)
	$$(CXX) $$(LDFLAGS) $$^ $$(LDLIBS) -o $$@
endef
$(foreach t,$(BENCH_SRC),$(eval $(call bench_rule,$(t))))

# Fuzz targets: a libFuzzer-style entry point driven by a small main of ours
# (fixed iteration count in make test, longer in make fuzz).
ifeq ($(FUZZER),1)
define fuzz_rule
$(BUILD)/fuzz/$(basename $(notdir $(1))): $(call obj,$(1)) $(LIB)
	@mkdir -p $$(dir $$@)
	$$(CXX) $$(LDFLAGS) -fsanitize=fuzzer $$^ $$(LDLIBS) -o $$@
endef
else
define fuzz_rule
$(BUILD)/fuzz/$(basename $(notdir $(1))): $(call obj,$(1)) $(call obj,tests/fuzz/driver.c) $(LIB)
	@mkdir -p $$(dir $$@)
	$$(CXX) $$(LDFLAGS) $$^ $$(LDLIBS) -o $$@
endef
endif
$(foreach t,$(FUZZ_SRC),$(eval $(call fuzz_rule,$(t))))
ifeq ($(FUZZER),1)
# The tracker's numerics (Eigen, per pixel): edge coverage only, no
# comparison tracing (60 % of the tracker targets' time, on float
# comparisons no mutation can use), and optimised; ASan and UBSan as
# everywhere.
$(call obj,$(wildcard tracker/*.cpp)): CXXFLAGS += -O2 -fno-sanitize-coverage=trace-cmp
endif
# Their seed corpora of camera frames, made by our own encoder: make
# fuzz-corpus after camera_frame_t changes (test_fuzz.sh checks them).
MKCORPUS := $(BUILD)/fuzz/mkcorpus
$(MKCORPUS): $(call obj,tests/fuzz/mkcorpus.c) $(LIB)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(LDLIBS) -o $@
.PHONY: fuzz-corpus
fuzz-corpus: $(MKCORPUS)
	$(MKCORPUS) tests/fuzz/corpus

# The malloc-counting LD_PRELOAD shim of the zero-allocation test.
$(SHIM): tests/shim/malloc_count.c
	@mkdir -p $(dir $@)
	$(CC) -std=c11 -O2 -g -fPIC -shared -D_GNU_SOURCE $(WARN) $< -o $@ -ldl

# liblcm's lcm_handle_timeout() made to exit 99 (test_lcm_tamed.sh).
$(NO_LCM_SELECT): tests/shim/no_lcm_select.c
	@mkdir -p $(dir $@)
	$(CC) -std=c11 -O2 -g -fPIC -shared -D_GNU_SOURCE $(WARN) $< -o $@

# A stand-in libfreenect with several Kinects (LD_PRELOAD), for the
# supervisor test on a machine without USB.
$(FAKE_FREENECT): tests/shim/fake_freenect.c
	@mkdir -p $(dir $@)
	$(CC) -std=c11 -O2 -g -fPIC -shared -D_GNU_SOURCE $(WARN) \
		$(patsubst -I%,-isystem %,$(shell $(PKG_CONFIG) --cflags libfreenect)) \
		$< -o $@ -lpthread

# The simulator's face: a real photograph (opencv-doc), cut around the face
# that the real frontal cascade finds in it.
$(FACE): $(BUILD)/bin/mocap-mkface
	@mkdir -p $(dir $@)
	$(BUILD)/bin/mocap-mkface /usr/share/doc/opencv-doc/examples/data/messi5.jpg $@

# One fixed seed (tests/harness.h), whatever the caller's environment.
test: deps
	$(MAKE) all-tests
	env -u TEST_SEED BUILD=$(BUILD) bash tests/run.sh
check: test

.PHONY: all-tests
all-tests: all $(TESTS) $(FUZZ) $(MKCORPUS)

demo: deps
	$(MAKE) all
	BUILD=$(BUILD) bash tools/demo.sh

bench: deps
	$(MAKE) all $(BENCH)
	BUILD=$(BUILD) bash tools/bench.sh

# The scenario tests on twelve seeds (tools/sweep.py); not part of make
# test: its figures go into docs/fusion.md.
sweep: deps
	$(MAKE) all-tests
	BUILD=$(BUILD) python3 tools/sweep.py

# mocap-web's RSS over 30 minutes of viewers coming and going
# (tools/soak_web.sh; SOAK_S=seconds); not part of make test.
.PHONY: soak-web
soak-web: deps
	$(MAKE) all
	BUILD=$(BUILD) bash tools/soak_web.sh

asan: deps
	$(MAKE) BUILD=build/asan SAN=1 all-tests
	SAN=1 BUILD=build/asan ASAN_OPTIONS=detect_leaks=1 bash tests/run.sh

# libFuzzer: every target built with clang under build/libfuzzer, then run
# one at a time (nice 19) for FUZZ_EXECS executions (tools/fuzz.sh).
fuzz: deps
	$(MAKE) BUILD=build/libfuzzer FUZZER=1 $(subst $(BUILD)/,build/libfuzzer/,$(FUZZ))
	BUILD=build/libfuzzer bash tools/fuzz.sh

# Like a Debian package: the config is a conffile (tools/install-conf.sh
# never overwrites one that was edited), every document is installed.
DOCS := $(wildcard docs/*.md)
DOCDIR = $(DESTDIR)$(PREFIX)/share/doc/mocapd
install: all
	install -d $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/share/mocapd \
		$(DESTDIR)$(PREFIX)/share/mocapd/lcm_types $(DOCDIR)/docs
	install -m 0755 $(BUILD)/bin/mocapd $(TOOLS) $(DESTDIR)$(PREFIX)/bin/
	install -m 0644 $(FACE) $(DESTDIR)$(PREFIX)/share/mocapd/
	install -m 0644 $(LCM_TYPES) $(DESTDIR)$(PREFIX)/share/mocapd/lcm_types/
	install -d $(DESTDIR)$(PREFIX)/share/mocapd/web
	install -m 0644 $(wildcard web/page/*) $(DESTDIR)$(PREFIX)/share/mocapd/web/
	install -m 0755 tools/mocap_plot.py $(DESTDIR)$(PREFIX)/share/mocapd/
	install -m 0644 README.md $(DOCDIR)/
	install -m 0644 $(DOCS) $(DOCDIR)/docs/
	sh tools/install-conf.sh "$(DESTDIR)" etc/mocapd.conf
	sh tools/install-conf.sh "$(DESTDIR)" etc/mocap-web.conf
	[ ! -d systemd ] || sh tools/install-systemd.sh "$(DESTDIR)" "$(PREFIX)"

clean:
	rm -rf $(BUILD)

-include $(shell find $(BUILD)/obj -name '*.d' 2>/dev/null)
