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

# Tests run one after another so their summaries stay readable; each runner
# prints its own summary and the last line says how many suites passed
# (mk/run-suites.sh, which also counts suites skipped on request: its
# SPARKY_CHECK_SKIP_FILE is $(CHECK_SKIP_FILE)).
CHECK_SKIP_FILE = $(abspath $(BUILD))/check-skipped
check:
	@$(MAKE) --no-print-directory deps
	@$(MAKE) --no-print-directory all
	@mk/run-suites.sh "$(MAKE)" "$(CHECK_SKIP_FILE)" $(CHECK_TARGETS)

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
# install, benchmarks, the fuzzers (which choose their own sanitizers).
SANITIZED_SUITES := check-unit check-reference check-cli-unit check-cli-e2e check-cli-docs check-firmware \
                    stm32-test check-vcan check-fuzz-regress check-memcheck
ifeq ($(SANITIZED_ONLY),1)
CHECK_TARGETS := $(filter $(SANITIZED_SUITES),$(CHECK_TARGETS))
endif
.PHONY: check-sanitize
check-sanitize:
	@$(MAKE) --no-print-directory SANITIZE=1 SANITIZED_ONLY=1 BUILD=$(BUILD)-san check

install: all $(INSTALL_TARGETS)

clean:
	rm -rf $(BUILD)

-include $(shell find $(OBJ) -name '*.d' 2>/dev/null)
