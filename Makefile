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

# SANITIZE=1: AddressSanitizer + UndefinedBehaviorSanitizer on every host build.
ifeq ($(SANITIZE),1)
SAN_FLAGS := -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all
CFLAGS_COMMON += $(SAN_FLAGS)
LDFLAGS += $(SAN_FLAGS)
endif

ALL_TARGETS :=
CHECK_TARGETS :=
INSTALL_TARGETS :=

include mk/deps.mk
include lib/lib.mk
# Fragments of the other parts, each owned by its folder.
-include $(sort $(wildcard cli/*.mk firmware/*.mk tests/*/*.mk bench/*.mk docs/*.mk))

.PHONY: all check install clean run
all: $(ALL_TARGETS)

# `make run` and `make check` install missing packages first, then build in a
# fresh make: the fragments read pkg-config and compiler paths when parsed,
# which must happen after the packages are there.
run:
	@$(MAKE) --no-print-directory deps
	@$(MAKE) --no-print-directory run-main

# Tests run one after another so their summaries stay readable; each runner
# prints its own summary and the last line says how many suites passed.
# A suite that is skipped on request (SPARKY_SKIP_VCAN=1) creates the file
# named by SPARKY_CHECK_SKIP_FILE and is counted as skipped, not passed; a
# skip inside the sanitized inner run marks check-sanitize skipped as well.
CHECK_SKIP_FILE = $(abspath $(BUILD))/check-skipped
check:
	@$(MAKE) --no-print-directory deps
	@$(MAKE) --no-print-directory all
	@outer_mark="$${SPARKY_CHECK_SKIP_FILE:-}"; mark="$(CHECK_SKIP_FILE)"; \
	export SPARKY_CHECK_SKIP_FILE="$$mark"; mkdir -p "$$(dirname "$$mark")"; \
	pass=0; fail=0; skip=0; failed=""; skipped=""; \
	for t in $(CHECK_TARGETS); do \
	  echo "=== $$t"; rm -f "$$mark"; \
	  if ! $(MAKE) --no-print-directory $$t; then fail=$$((fail+1)); failed="$$failed $$t"; \
	  elif [ -e "$$mark" ]; then skip=$$((skip+1)); skipped="$$skipped $$t"; \
	  else pass=$$((pass+1)); fi; \
	done; \
	rm -f "$$mark"; \
	echo "=== check summary: suites$${failed:+ failed:$$failed}$${skipped:+ skipped:$$skipped}"; \
	if [ $$skip -gt 0 ]; then \
	  echo "$$pass passed, $$fail failed, $$skip skipped"; \
	  if [ -n "$$outer_mark" ]; then : > "$$outer_mark"; fi; \
	else echo "$$pass passed, $$fail failed"; fi; \
	test $$fail -eq 0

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
