# sparky-dyn top-level Makefile.
#
#   make            build everything this machine can build
#   make check      build and run every test (the README's test command)
#   make deps       install missing Debian packages (apt-get as root, else print the command)
#   make install    PREFIX=/usr/local DESTDIR=
#   make fixed-cost instruction counts of the hot path under callgrind
#
# Each part of the tree has its own fragment (lib/lib.mk, cli/cli.mk, ...),
# which appends to ALL_TARGETS, CHECK_TARGETS and INSTALL_TARGETS.

.DEFAULT_GOAL := all
SHELL := /bin/bash

PREFIX ?= /usr/local
DESTDIR ?=
BUILD ?= build
BIN := $(BUILD)/bin
LIBDIR := $(BUILD)/lib
OBJ := $(BUILD)/obj

CC ?= cc
CXX ?= c++
ifeq ($(origin CC),default)
CC := gcc
endif
ifeq ($(origin CXX),default)
CXX := g++
endif

OPT ?= -O2 -g
WARN := -Wall -Wextra -Wpedantic -Wconversion -Wdouble-promotion -Wshadow -Werror
# -ffp-contract=off: the same results on the host and on the Cortex-M4F (no fused multiply-add).
CFLAGS_COMMON := -std=c11 $(OPT) $(WARN) -ffp-contract=off -fno-math-errno
# Header dependencies: every host compile rule adds $(DEPFLAGS), which
# writes the object's prerequisites (source and the headers it includes)
# into a .d file beside it; the .d files are read at the end of this file.
# A rule lists its fragment as a prerequisite where a change of the flags
# set there must rebuild its objects.
DEPFLAGS := -MMD -MP

# SANITIZE=1: AddressSanitizer + UndefinedBehaviorSanitizer on every host build.
ifeq ($(SANITIZE),1)
SAN_FLAGS := -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all
CFLAGS_COMMON += $(SAN_FLAGS)
LDFLAGS += $(SAN_FLAGS)
endif

ALL_TARGETS :=
CHECK_TARGETS :=
INSTALL_TARGETS :=

# The fragments, each owned by its folder, in this order (a fragment's
# immediate assignments see only the variables of those before it).
include mk/deps.mk
include lib/lib.mk
include bench/bench.mk
include firmware/firmware.mk
include cli/cli.mk
include docs/docs.mk
include firmware/stm32.mk
include tests/cli/clitests.mk
include tests/firmware/firmware_tests.mk
include tests/fixedcost/fixedcost.mk
include tests/full/full.mk
include tests/fuzz/fuzz.mk
include tests/install/install.mk
include tests/lint/lint.mk
include tests/reference/reference.mk
include tests/stm32/stm32.mk
include tests/unit/unit.mk
include tests/vcan/vcan.mk
include python/python.mk

.PHONY: all check install clean run
all: $(ALL_TARGETS)

# `make run` and `make check` install missing packages first, then build in a
# fresh make: the fragments read pkg-config and compiler paths when parsed,
# which must happen after the packages are there.
run:
	@$(MAKE) --no-print-directory deps
	@$(MAKE) --no-print-directory run-main

# `make check`: the packages, then everything the suites run built on
# CHECK_JOBS cores (all, and CHECK_BUILD below), then the suites
# (mk/run-suites.sh): each runner prints its own summary, a suite that runs
# beside another prints its output whole when it ends, and the last line
# says how many suites passed (the runner also counts suites skipped on
# request: its SPARKY_CHECK_SKIP_FILE is $(CHECK_SKIP_FILE).<suite>).
# A program that does not build does not stop the check unless `all` fails
# (the plain pass): the suite that needs it fails and says why.
CHECK_JOBS ?= 2
CHECK_SKIP_FILE = $(abspath $(BUILD))/check-skipped
check:
	@$(MAKE) --no-print-directory deps
	@$(MAKE) --no-print-directory -j$(CHECK_JOBS) -k $(CHECK_PREBUILD) || [ "$(SANITIZED_ONLY)" = 1 ] || \
	  $(MAKE) --no-print-directory all
	@CHECK_JOBS=$(CHECK_JOBS) CHECK_ALONE="$(CHECK_ALONE)" \
	  mk/run-suites.sh "$(MAKE)" "$(CHECK_SKIP_FILE)" $(CHECK_ORDER)

# The suites of host code once more under AddressSanitizer + UndefinedBehaviorSanitizer,
# in its own build tree ($(BUILD)-san), as the last suite of `make check` (so
# CI runs it); WITH_SANITIZE=0 leaves it out.
WITH_SANITIZE ?= 1
ifneq ($(SANITIZE),1)
ifneq ($(WITH_SANITIZE),0)
CHECK_TARGETS += check-sanitize
endif
endif
# The sanitized pass runs the suites whose code under test is host C built
# with the sanitizers.  The others would repeat the plain pass's verdict:
# lint and clang builds, generated code, the Cortex-M4F image under qemu and
# its counts, instruction counts under callgrind, the SUNDIALS 7 rebuild,
# install, benchmarks, the fuzzers (which choose their own sanitizers), and
# check-memcheck, whose sanitized form (its commands run directly, ASan
# checking them) is the same fuzz regression drivers over the same inputs
# as check-fuzz-regress and a few CLI runs of the classes check-cli-e2e runs
# by the hundred, both in this pass.
SANITIZED_SUITES := check-unit check-reference check-cli-unit check-cli-e2e check-cli-docs check-firmware \
                    stm32-test check-vcan check-fuzz-regress
ifeq ($(SANITIZED_ONLY),1)
CHECK_TARGETS := $(filter $(SANITIZED_SUITES),$(CHECK_TARGETS))
endif
# The Python venv (cantools, pinned) and the vcan VM's kernel (Debian's,
# fetched once) hold no code of ours that the sanitizers instrument: the
# sanitized pass uses this tree's.
.PHONY: check-sanitize
check-sanitize:
	@SPARKY_VCAN_CACHE=$${SPARKY_VCAN_CACHE:-$(abspath $(BUILD))/vcan/cache} \
	  $(MAKE) --no-print-directory SANITIZE=1 SANITIZED_ONLY=1 BUILD=$(BUILD)-san FW_VENV=$(abspath $(FW_VENV)) check

# Suites that run by themselves, the machine otherwise idle (the others run
# CHECK_JOBS at a time): those that time or count what they run or drive a
# real-time bus (bench smoke, the qemu runs of the Cortex-M4F images, the
# callgrind counts, the vcan VM), those that use every core themselves
# (check-fuzz: its targets two at a time; check-sanitize: its own suites),
# and check-fw-build-vars, which rebuilds the flash image the others read.
CHECK_ALONE := check-bench-smoke firmware-test check-mcu-fixed-cost fixed-cost check-fuzz \
               check-fw-build-vars check-vcan check-sanitize
# The order: the suites that run alone first, then the others (the longest,
# which use two cores themselves at times, at the head), check-sanitize last.
CHECK_LONG := check-lint check-cli-sundials7
CHECK_ORDER = $(filter-out check-sanitize,$(filter $(CHECK_ALONE),$(CHECK_TARGETS))) \
              $(filter $(CHECK_LONG),$(CHECK_TARGETS)) \
              $(filter-out $(CHECK_ALONE) $(CHECK_LONG),$(CHECK_TARGETS)) \
              $(filter check-sanitize,$(CHECK_TARGETS))

# What each suite runs, built before the first suite on CHECK_JOBS cores (a
# suite builds what it needs itself as well: a program missing here costs
# time, not a check).  The sanitized pass builds only its suites' programs.
CHECK_BUILD_check-bench-smoke := $(BENCH_BINS) $(BENCH_STAMP)
CHECK_BUILD_check-proto := $(FW_VENV)/.cantools-ok
CHECK_BUILD_firmware-test := $(FW_TEST_ELF) $(FW_QEMU_ELF) $(FW_ELF)
CHECK_BUILD_check-mcu-fixed-cost := $(FW_TEST_ELF) $(FW_ELF)
CHECK_BUILD_check-cli-unit := $(CLI_TEST_BIN)
CHECK_BUILD_check-cli-e2e := $(BIN)/sparky-dyn
CHECK_BUILD_check-cli-docs := $(BIN)/sparky-dyn $(if $(filter 1,$(SANITIZE)),,python)
CHECK_BUILD_check-firmware := $(FWT_BUILD)/test_firmware $(FWT_BUILD)/test_firmware_f32 $(FWT_BUILD)/arm/.ok \
                              $(BIN)/sparky-dyn $(BIN)/sparky-fw $(FW_VENV)/.cantools-ok
CHECK_BUILD_fixed-cost := $(FC_DRIVER_D) $(FC_DRIVER_F)
CHECK_BUILD_check-fuzz-regress := $(FUZZ_REGRESS_BINS)
CHECK_BUILD_check-fuzz := $(FUZZ_BINS)
CHECK_BUILD_check-clang := $(CLANG_LIB_OBJ)
CHECK_BUILD_check-memcheck := $(MEMCHECK_DEPS)
CHECK_BUILD_check-reference := $(REF_BIN)
CHECK_BUILD_stm32-test := $(STM32T_BIN) $(STM32T_IWDG_BIN) $(STM32T_TICK_BIN) $(STM32T_FLASH_BIN)
CHECK_BUILD_check-unit := $(UNIT_BIN_D) $(UNIT_BIN_F)
CHECK_BUILD_check-lib-symbols := $(SPARKY_A) $(SPARKY_F32_A) $(SPARKY_SO) $(SPARKY_F32_SO)
CHECK_BUILD_check-vcan := $(VCAN_DEPS)
CHECK_BUILD_check-python := python $(BIN)/sparky-dyn $(SPARKY_F32_A)
CHECK_BUILD_check-full-mujoco := $(BIN)/sparky-dyn $(BENCH_STAMP)
CHECK_BUILD_check-cli-gains := $(GAINS_TEST_BIN)
CHECK_BUILD := $(sort $(foreach t,$(CHECK_TARGETS),$(CHECK_BUILD_$(t))))
CHECK_PREBUILD := $(if $(filter 1,$(SANITIZED_ONLY)),,all) $(CHECK_BUILD)

install: all $(INSTALL_TARGETS)

clean:
	rm -rf $(BUILD)

-include $(shell find $(OBJ) -name '*.d' 2>/dev/null)
