# HyQ reflex firmware: top-level build. See docs/architecture.md and docs/build.md.
#
# Everything is built out of tree in $(O) (default build/). One configuration per tree:
#   make                    native, -O2          -> build/
#   make SAN=1 O=build/san  ASan+UBSan           -> build/san/   (make test does this for units)
#   make cross              aarch64-linux-gnu    -> build/aarch64/
# Each folder adds its libraries, programs, tests and benchmarks in its own module.mk with the
# macros below; nothing else needs to change in this file to add a module.

O    ?= build
# One spelling of the tree: the objects' dependency files (.d) name their targets by $(O), and
# a tree built once as build/aarch64 and once as /abs/build/aarch64 (make cross) would not
# match them: a changed header then rebuilt nothing (seen: stale objects, wrong struct layout).
override O := $(abspath $(O))
ARCH ?= native
SAN  ?= 0
V    ?= 0

TOP  := $(patsubst %/,%,$(dir $(abspath $(lastword $(MAKEFILE_LIST)))))
GEN  := $(TOP)/build/gen
SYSROOT := $(TOP)/build/sysroot-aarch64

# Dependencies by profile (tools/deps.sh): a plain build needs only `build`; the aarch64 tree
# `cross`; make test installs everything (`test`). The profile's stamp is remade whenever
# tools/deps.sh changes; the compiler flags below are read only after it (FLAGS_MK).
ifeq ($(ARCH),aarch64)
  DEPS_PROFILE ?= cross
else ifneq ($(filter spy,$(MAKECMDGOALS)),)
  DEPS_PROFILE ?= spy
else ifneq ($(filter integ,$(MAKECMDGOALS)),)
  DEPS_PROFILE ?= test
else
  DEPS_PROFILE ?= build
endif
DEPS_STAMP := $(TOP)/build/.deps-$(DEPS_PROFILE)

ifeq ($(V),0)
  Q := @
else
  Q :=
endif

ifeq ($(ARCH),aarch64)
  CROSS   := aarch64-linux-gnu-
  PKGCONF := PKG_CONFIG_SYSROOT_DIR=$(SYSROOT) \
             PKG_CONFIG_LIBDIR=$(SYSROOT)/usr/lib/aarch64-linux-gnu/pkgconfig:$(SYSROOT)/usr/share/pkgconfig \
             pkg-config
  SYS_FLAGS := -L$(SYSROOT)/usr/lib/aarch64-linux-gnu \
               -Wl,-rpath-link,$(SYSROOT)/usr/lib/aarch64-linux-gnu
  # How to run an aarch64 program here (tests, the cross-check trial).
  # -isystem: warnings inside the sysroot's headers (LCM, glib) are not ours to fix.
  SYS_INC := -isystem $(SYSROOT)/usr/include
  RUN := qemu-aarch64 -L /usr/aarch64-linux-gnu -E LD_LIBRARY_PATH=$(SYSROOT)/usr/lib/aarch64-linux-gnu
else ifeq ($(ARCH),native)
  CROSS   :=
  PKGCONF := pkg-config
  SYS_FLAGS :=
  SYS_INC :=
  RUN :=
else
  $(error ARCH must be native or aarch64, not '$(ARCH)')
endif

CC  := $(CROSS)gcc
CXX := $(CROSS)g++
AR  := $(CROSS)ar

WARN := -Wall -Wextra -Werror -Wconversion -Wsign-conversion -Wshadow -Wdouble-promotion \
        -Wformat=2 -Wundef -Wcast-qual -Wpointer-arith -Wvla
CWARN   := $(WARN) -Wstrict-prototypes -Wmissing-prototypes -Wold-style-definition -Wpedantic
CXXWARN := $(WARN) -Wno-sign-conversion

ifeq ($(SAN),1)
  OPT := -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
  SAN_LD := -fsanitize=address,undefined
else
  OPT := -O2 -g
  SAN_LD :=
endif

CPPFLAGS := -I$(TOP) -I$(GEN)/lcm $(SYS_INC) -MMD -MP -D_DEFAULT_SOURCE -D_GNU_SOURCE
CFLAGS   := -std=c11 $(OPT) $(CWARN)
CXXFLAGS := -std=c++17 $(OPT) $(CXXWARN)
LDFLAGS  := $(SAN_LD) $(SYS_FLAGS)

# Third-party flags, only where used (pkg-config knows the sysroot when cross-compiling). They
# come from $(FLAGS_MK), written by pkg-config once the dependencies are installed: make
# remakes an included makefile first (running tools/deps.sh for its stamp) and then starts
# over with the flags read, all in the same `make` (reading pkg-config at parse time gave an
# empty link line on a machine where deps.sh had not run yet). Goals that build nothing do
# not need it.
# LCM is the project's patched liblcm (tools/lcm/README.md): static, one per architecture,
# built by tools/lcm/module.mk before any source is compiled; its headers equal Debian's.
FLAGS_MK := $(abspath $(O))/flags.mk
NODEPS_GOALS := help clean format format-check deps
ifneq ($(filter-out $(NODEPS_GOALS),$(or $(MAKECMDGOALS),all)),)
include $(FLAGS_MK)
endif
$(FLAGS_MK): $(DEPS_STAMP) $(TOP)/Makefile
	@mkdir -p $(@D)
	$(Q)set -e; for p in glib-2.0 gthread-2.0 ode; do \
	  $(PKGCONF) --exists $$p || { echo "make: pkg-config finds no '$$p' ($(ARCH)): run tools/deps.sh $(DEPS_PROFILE)" >&2; \
	    $(PKGCONF) --print-errors --exists $$p; exit 1; }; done; \
	{ echo "# written by make from pkg-config ($(ARCH)); remade when the deps change"; \
	  echo "GLIB_LIBS := $$($(PKGCONF) --libs glib-2.0 gthread-2.0)"; \
	  echo "LCM_DEBIAN_LIBS := $$($(PKGCONF) --libs lcm 2>/dev/null || true)"; \
	  echo "ODE_CFLAGS := $$($(PKGCONF) --cflags ode)"; \
	  echo "ODE_LIBS := $$($(PKGCONF) --libs ode) -lccd"; } >$@.tmp && mv $@.tmp $@
# The version every program prints (--version): `git describe` of this tree, "unknown" outside
# git. Baked in with -DHYQ_VERSION into each program's first source (the one with main), which
# is rebuilt when $(VERSION_STAMP) changes (rewritten only when the version does).
# --no-optional-locks: describe --dirty must not take the index lock a concurrent git holds.
HYQ_VERSION := $(shell cd $(TOP) && [ -e .git ] && git --no-optional-locks describe --always --dirty 2>/dev/null \
                 | tr -c 'A-Za-z0-9.+~\n-' '_' || echo unknown)
HYQ_VERSION := $(or $(HYQ_VERSION),unknown)
VERSION_STAMP := $(abspath $(O))/version.txt
VERSION_FLAGS := -DHYQ_VERSION='"$(HYQ_VERSION)"'
ifneq ($(filter-out $(NODEPS_GOALS),$(or $(MAKECMDGOALS),all)),)
$(shell mkdir -p $(O) && [ "$$(cat $(VERSION_STAMP) 2>/dev/null)" = "$(HYQ_VERSION)" ] || \
        echo "$(HYQ_VERSION)" >$(VERSION_STAMP))
endif
LCM_DIR      := $(TOP)/build/lcm/$(ARCH)
LCM_LIB      := $(LCM_DIR)/lib/liblcm.a
LCM_CFLAGS   := -isystem $(LCM_DIR)/include
LCM_LIBS     := $(LCM_LIB) $(GLIB_LIBS)
CMOCKA_LIBS  := -lcmocka
EIGEN_CFLAGS := -isystem /usr/include/eigen3

# ---------------------------------------------------------------------------------------------
# Module macros. NAME is a bare name; LIBS are library names defined with hyq_lib (link order:
# dependent first); EXTRA are extra link flags.
#   $(eval $(call hyq_lib,NAME,SOURCES[,CFLAGS]))          -> $(O)/lib/libNAME.a
#   $(eval $(call hyq_bin,NAME,SOURCES,LIBS,EXTRA))        -> $(O)/bin/NAME (a user's program)
#   $(eval $(call hyq_helper,NAME,SOURCES,LIBS,EXTRA))     -> $(O)/tests/helpers/NAME (only tests
#                                                             run it; checks find it in $HELPERS)
# A program's first source holds main(): it gets -DHYQ_VERSION (print it for --version).
#   $(eval $(call hyq_test,NAME,SOURCES,LIBS,EXTRA))       -> $(O)/tests/NAME (cmocka, run by `make unit`)
#   $(eval $(call hyq_bench,NAME,SOURCES,LIBS,EXTRA))      -> $(O)/bench/NAME (run by `make bench`)
# Benchmark scripts (run by `make bench` after the binaries, with O, BIN and RUN set): append to
# BENCH_SCRIPTS, and what they need to BENCH_DEPS.
# Integration checks (native only, need the programs): append a script to INTEG_CHECKS; it is
# run from $(TOP) with O, BIN and RUN in its environment and must exit 0 to pass.
# Extra per-source flags: set <source>_FLAGS (e.g. sim_rig/model.cc_FLAGS := $(ODE_CFLAGS)).

objs = $(patsubst $(GEN)/%,$(O)/obj/gen/%.o,$(filter $(GEN)/%,$(1))) \
       $(patsubst %,$(O)/obj/%.o,$(filter-out $(GEN)/%,$(1)))
libpaths = $(foreach l,$(1),$(O)/lib/lib$(l).a)
# -Wl,--wrap=F for each F of $(1) (a comma cannot be written inside $(call ...) arguments)
COMMA := ,
wrap = $(foreach f,$(1),-Wl$(COMMA)--wrap=$(f))
# with tests/common/alloc_count.c: the allocator calls counted (tests/common/alloc_count.h)
ALLOC_WRAP := $(call wrap,malloc calloc realloc free)

LIB_TARGETS :=
BIN_TARGETS :=
UNIT_TESTS  :=
BENCHES     :=
BENCH_SCRIPTS :=
BENCH_DEPS  :=
INTEG_CHECKS :=
FIGURES     :=
JAVA_TARGETS :=

define hyq_lib
LIB_TARGETS += $(O)/lib/lib$(1).a
$(O)/lib/lib$(1).a: $(call objs,$(2))
	@mkdir -p $$(@D)
	$$(Q)rm -f $$@ && $$(AR) rcs $$@ $$^
$(foreach s,$(2),$(eval $(s)_FLAGS += $(3)))
endef

define hyq_link
$(2): $(call objs,$(3)) $(call libpaths,$(4))
	@mkdir -p $$(@D)
	@echo "  LD    $$@"
	$$(Q)$$(CXX) $$(LDFLAGS) -o $$@ $$(filter %.o,$$^) $(call libpaths,$(4)) $(5) -lm
endef

define hyq_versioned
$(firstword $(1))_FLAGS += $(VERSION_FLAGS)
$(call objs,$(firstword $(1))): $(VERSION_STAMP)
endef

define hyq_bin
BIN_TARGETS += $(O)/bin/$(1)
$(call hyq_link,$(1),$(O)/bin/$(1),$(2),$(3),$(4))
$(call hyq_versioned,$(2))
endef

# (The rm: a helper that used to be in bin/ does not linger there beside the user's programs.)
define hyq_helper
BIN_TARGETS += $(O)/tests/helpers/$(1)
$(O)/tests/helpers/$(1): $(call objs,$(2)) $(call libpaths,$(3))
	@mkdir -p $$(@D)
	@echo "  LD    $$@"
	$$(Q)rm -f $(O)/bin/$(1) && $$(CXX) $$(LDFLAGS) -o $$@ $$(filter %.o,$$^) $(call libpaths,$(3)) $(4) -lm
$(call hyq_versioned,$(2))
endef

define hyq_test
UNIT_TESTS += $(O)/tests/$(1)
$(call hyq_link,$(1),$(O)/tests/$(1),$(2),$(3),$(4) $(CMOCKA_LIBS))
endef

define hyq_bench
BENCHES += $(O)/bench/$(1)
$(call hyq_link,$(1),$(O)/bench/$(1),$(2),$(3),$(4))
endef

# ---------------------------------------------------------------------------------------------
.DEFAULT_GOAL := all
.PHONY: all deps unit integ test bench cross demo trials heights figures spy format format-check clean \
        lcm-types help install deb

include $(sort $(wildcard $(TOP)/*/module.mk))

all: $(LIB_TARGETS) $(BIN_TARGETS) $(UNIT_TESTS) $(BENCHES)

# A target named relative to the top (`make build/bin/hyqctl`) is the same file as its $(O)
# spelling: build that one.
O_REL := $(patsubst $(TOP)/%,%,$(O))
ifneq ($(O_REL),$(O))
$(O_REL)/%: $(O)/% ;
endif

# Objects. Sources are named relative to $(TOP); generated sources live under $(GEN).
$(O)/obj/%.c.o: %.c | $(DEPS_STAMP) lcm-types
	@mkdir -p $(@D)
	@echo "  CC    $<"
	$(Q)$(CC) $(CPPFLAGS) $(CFLAGS) $($<_FLAGS) -c -o $@ $<
$(O)/obj/%.cc.o: %.cc | $(DEPS_STAMP) lcm-types
	@mkdir -p $(@D)
	@echo "  CXX   $<"
	$(Q)$(CXX) $(CPPFLAGS) $(CXXFLAGS) $($<_FLAGS) -c -o $@ $<
# Generated LCM C: lcm-gen's output is not -Wconversion clean; it is not ours to fix.
$(O)/obj/gen/%.c.o: $(GEN)/%.c | lcm-types
	@mkdir -p $(@D)
	@echo "  CC    $(notdir $<)"
	$(Q)$(CC) $(CPPFLAGS) -std=c11 $(OPT) -Wall -Werror $(LCM_CFLAGS) -c -o $@ $<

-include $(shell find $(O)/obj -name '*.d' 2>/dev/null)

# Dependencies: installed by tools/deps.sh whenever the stamp is missing or the script changed.
$(TOP)/build/.deps-%: $(TOP)/tools/deps.sh
	$(Q)$(TOP)/tools/deps.sh $*
	@mkdir -p $(@D) && touch $@
deps: $(DEPS_STAMP)

# Unit tests: every cmocka binary, under $(RUN) (qemu for aarch64). Summary on the last line.
unit: $(UNIT_TESTS)
	$(Q)$(TOP)/tools/run-tests.sh "$(RUN)" $(UNIT_TESTS)

integ: all $(JAVA_TARGETS)
	$(Q)O=$(O) BIN=$(O)/bin HELPERS=$(O)/tests/helpers RUN="$(RUN)" \
	  $(TOP)/tools/run-checks.sh $(INTEG_CHECKS)

# Everything: sanitizer units, native build + integration, aarch64 units under qemu, format.
# (test-all.sh installs the test profile first.)
test:
	$(Q)$(TOP)/tools/test-all.sh

bench: $(BENCHES) $(BENCH_DEPS)
	$(Q)for b in $(BENCHES); do echo "== $$b"; $(RUN) $$b || exit 1; done
	$(Q)for s in $(BENCH_SCRIPTS); do echo "== $$s"; O=$(O) BIN=$(O)/bin RUN="$(RUN)" bash $$s || exit 1; done

cross:
	$(Q)$(MAKE) --no-print-directory O=$(TOP)/build/aarch64 ARCH=aarch64 all

figures: $(FIGURES)

format:
	$(Q)clang-format -i $$(git -C $(TOP) ls-files '*.c' '*.h' '*.cc' '*.hh')
format-check:
	$(Q)clang-format --dry-run -Werror $$(git -C $(TOP) ls-files '*.c' '*.h' '*.cc' '*.hh') \
	  && echo "format-check: clean"
	$(Q)python3 $(TOP)/tools/fn_length.py --max 80 $(TOP) && echo "fn-length: no function over 80 lines"

clean:
	rm -rf $(TOP)/build/san $(TOP)/build/aarch64 $(TOP)/build/obj $(TOP)/build/lib \
	       $(TOP)/build/bin $(TOP)/build/tests $(TOP)/build/bench $(TOP)/build/gen $(TOP)/build/java

help:
	@echo "make [target] [O=DIR] [ARCH=native|aarch64] [SAN=1] [V=1]   (docs/build.md)"
	@echo "  all (default)  build everything native into build/ (installs: tools/deps.sh build)"
	@echo "  demo           the paper's experiment: trot onto an 11 cm platform, build/demo/"
	@echo "                 (its 3D replay index.html; VIDEO=1: demo.mp4, installs tools/deps.sh video)"
	@echo "  viewer         hyq-log view/video's script and npm packages (installs: tools/deps.sh view)"
	@echo "  test           every test: units (ASan+UBSan), integration, HIL in UML, aarch64"
	@echo "                 (installs: tools/deps.sh test, everything)"
	@echo "  trials         the paper's protocol, reflex on and off, as a table"
	@echo "  heights        platforms 4-14 cm with and without --adapt"
	@echo "  figures        the paper's Fig. 3 in build/figures/"
	@echo "  bench          controller tick time, simulator real-time factor (medians), a stop in a"
	@echo "                 gait flood, realtime trots and SIGKILLs under stress-ng"
	@echo "  profile        where a closed-loop tick's time goes (callgrind, perf)"
	@echo "  ode-eval       ODE's settings against the hinge error and the trial (tools/bench/)"
	@echo "  settled-eval   the committed campaigns with --stop-settled against their stored results"
	@echo "  fuzz-lcm       10^6 hostile datagrams at a trotting hyqctl (docs/reliability.md)"
	@echo "  spy            lcm-spy with the project's types (installs: tools/deps.sh spy)"
	@echo "  cross          the aarch64 build in build/aarch64/ (installs: tools/deps.sh cross)"
	@echo "  install        hyqctl & co, config, pkg-config hyq-lcm: PREFIX=/usr/local DESTDIR="
	@echo "  deb            Debian packages for amd64 and arm64 in build/deb/ (systemd unit)"
	@echo "  unit, integ    only the cmocka units / only the integration checks of this tree"
	@echo "  deps           install what this tree's profile needs, nothing else"
	@echo "  format         clang-format the tree; format-check: check only"
	@echo "  clean          remove the build trees (not build/venv, build/uml, the sysroot)"
