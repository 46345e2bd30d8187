# tests/lint/: static analysis, the clang build, valgrind memcheck, and the soak run.
#
#   make lint            clang-format, cppcheck and clang-tidy on lib/, cli/ and firmware/;
#                        fails on any finding
#   make check-lint      the same, but only the (part, tool) pairs in LINT_GATE fail the
#                        check; the others are printed as "reported" (CHECK_TARGETS)
#   make check-clang     lib/ built with clang -Werror (both precisions, gating); cli/ and
#                        firmware/ (host and Cortex-M4F) compiled with clang -Werror
#                        (reported unless in CLANG_GATE) (CHECK_TARGETS)
#   make check-memcheck  valgrind memcheck over the fuzz regression drivers and a set of
#                        sparky-dyn runs (eval, simulate, sweep, push-pull, envelope,
#                        bad input); prints every command it ran (CHECK_TARGETS)
#   make format-check    clang-format --dry-run over the C sources (also a check-lint pair)
#   make format          clang-format -i over the same files
#   make soak            SOAK_SECONDS=600: the firmware on vcan (tests/vcan harness)
#
# Configuration: .clang-tidy and .clang-format at the top, tests/lint/cppcheck-suppressions.xml.
# Findings are written to $(BUILD)/lint/<tool>-<part>.txt.

LINT_DIR := $(BUILD)/lint
CLANG_TIDY ?= clang-tidy
# clang-tidy processes in parallel (one file each).
LINT_JOBS ?= 2
CPPCHECK ?= cppcheck
CLANG ?= clang
VALGRIND ?= valgrind

# (part, tool) pairs that fail check-lint (tool: cppcheck or tidy).  A pair
# joins once it runs clean; `make lint` always checks every pair.
LINT_GATE ?= tree:format lib:cppcheck lib:tidy cli:cppcheck cli:tidy firmware:cppcheck firmware:tidy firmware-stm32:cppcheck firmware-stm32:tidy
# Parts whose clang -Werror build fails check-clang (lib always does).
CLANG_GATE ?= cli firmware-core firmware-linux firmware-stm32

# --- the parts: sources and the flags their own fragments compile them with ---
LINT_PARTS := lib
LINT_SRC_lib := $(wildcard lib/src/*.c)
LINT_DEFS_lib := -Ilib/include -Ilib/src
# Both precisions: the float build takes other paths through the same code.
LINT_CONFIGS_lib := -DSPARKY_LINT_DOUBLE -DSPARKY_SINGLE

LINT_PARTS += cli
LINT_SRC_cli := $(wildcard cli/*.c cli/can/*.c)
LINT_DEFS_cli := -D_GNU_SOURCE -Ilib/include -Icli \
                 -DSPARKY_DYN_DATADIR='"/usr/local/share/sparky-dyn"'
# cppcheck does not read system headers: it is told the SUNDIALS major
# version, and checks cli/ode.c's paths for 6.x and for 7.x.
LINT_CPPCHECK_CONFIGS_cli := -DSUNDIALS_VERSION_MAJOR=6 -DSUNDIALS_VERSION_MAJOR=7
# clang-tidy reads the headers of the SUNDIALS the CLI is built with
# (SUNDIALS_PREFIX, cli/cli.mk; check-cli-sundials7 lints cli/ode.c so).
LINT_TIDY_EXTRA_cli := $(SUNDIALS_CFLAGS)
LINT_PARTS += firmware
LINT_SRC_firmware := $(wildcard firmware/core/*.c firmware/proto/*.c firmware/port/linux/*.c)
LINT_DEFS_firmware := -D_GNU_SOURCE -Ilib/include -Ifirmware/core -Ifirmware/proto -Ifirmware/params \
                      -Ifirmware/port/linux
LINT_CONFIGS_firmware := -DSPARKY_LINT_DOUBLE -DSPARKY_SINGLE
LINT_PARTS += firmware-stm32
LINT_SRC_firmware-stm32 := $(wildcard firmware/port/stm32f405/*.c)
LINT_ARM := --target=arm-none-eabi -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 \
            -isystem /usr/lib/arm-none-eabi/include
LINT_DEFS_firmware-stm32 := -DSPARKY_SINGLE -Ilib/include -Ifirmware/core -Ifirmware/proto -Ifirmware/params \
                            -Ifirmware/port/stm32f405
LINT_TIDY_EXTRA_firmware-stm32 := $(LINT_ARM)

LINT_CPPCHECK_FLAGS := --enable=warning,style,performance,portability,information --std=c11 \
  --inline-suppr --suppress-xml=tests/lint/cppcheck-suppressions.xml --error-exitcode=1 -q \
  --template='{file}:{line}:{column}: {severity}: {message} [{id}]'

# One run of one tool on one part: findings into $(LINT_DIR)/<tool>-<part>.txt,
# exit status non-zero when there are any.
.PHONY: $(foreach p,$(LINT_PARTS),lint-cppcheck-$(p) lint-tidy-$(p))
define lint_part_rules
lint-cppcheck-$(1):
	@mkdir -p $(LINT_DIR)
	@rc=0; : > $(LINT_DIR)/cppcheck-$(1).txt; \
	for cfg in $(or $(LINT_CPPCHECK_CONFIGS_$(1)),$(LINT_CONFIGS_$(1)),-DSPARKY_LINT_DEFAULT); do \
	  $(CPPCHECK) $(LINT_CPPCHECK_FLAGS) $$$$cfg $(LINT_DEFS_$(1)) \
	    $(LINT_SRC_$(1)) >> $(LINT_DIR)/cppcheck-$(1).txt 2>&1 || rc=1; \
	done; sort -u -o $(LINT_DIR)/cppcheck-$(1).txt $(LINT_DIR)/cppcheck-$(1).txt; \
	n=$$$$(grep -cE '^[^ ]+:[0-9]+:' $(LINT_DIR)/cppcheck-$(1).txt); \
	echo "cppcheck $(1): $(words $(LINT_SRC_$(1))) files, $$$$n findings"; \
	grep -E '^[^ ]+:[0-9]+:' $(LINT_DIR)/cppcheck-$(1).txt | head -n 50; \
	test $$$$rc -eq 0 && test $$$$n -eq 0
lint-tidy-$(1):
	@mkdir -p $(LINT_DIR)
	@rc=0; rm -rf $(LINT_DIR)/tidy-$(1).d; mkdir -p $(LINT_DIR)/tidy-$(1).d; \
	for cfg in $(or $(LINT_CONFIGS_$(1)),-DSPARKY_LINT_DEFAULT); do \
	  printf '%s\n' $(LINT_SRC_$(1)) | xargs -P $(LINT_JOBS) -I{} sh -c \
	    '$(CLANG_TIDY) --quiet {} -- -std=c11 '"$$$$cfg"' $(LINT_TIDY_EXTRA_$(1)) $(subst ','"'"',$(LINT_DEFS_$(1))) \
	      > $(LINT_DIR)/tidy-$(1).d/$$$$(echo {} | tr / _)'"$$$$cfg"'.txt 2>&1' || rc=1; \
	done; cat $(LINT_DIR)/tidy-$(1).d/*.txt > $(LINT_DIR)/tidy-$(1).txt; \
	grep -E '^[^ ]+:[0-9]+:[0-9]+: (error|warning):' $(LINT_DIR)/tidy-$(1).txt | sed 's|^$(CURDIR)/||' \
	  | sort -u > $(LINT_DIR)/tidy-$(1).findings; \
	n=$$$$(grep -c . $(LINT_DIR)/tidy-$(1).findings); \
	echo "clang-tidy $(1): $(words $(LINT_SRC_$(1))) files, $$$$n findings"; head -n 50 $(LINT_DIR)/tidy-$(1).findings; \
	if [ $$$$rc -ne 0 ] && [ $$$$n -eq 0 ]; then echo "clang-tidy $(1) failed:"; tail -n 20 $(LINT_DIR)/tidy-$(1).txt; fi; \
	test $$$$rc -eq 0 && test $$$$n -eq 0
endef
$(foreach p,$(LINT_PARTS),$(eval $(call lint_part_rules,$(p))))

LINT_PAIRS := $(foreach p,$(LINT_PARTS),$(p):cppcheck $(p):tidy) tree:format
# $(1) = 1 to fail on every pair, 0 to fail on LINT_GATE pairs only.
define lint_all
	@pass=0; fail=0; reported=""; for pair in $(LINT_PAIRS); do \
	  part=$${pair%%:*}; tool=$${pair##*:}; \
	  if $(MAKE) --no-print-directory lint-$$tool-$$part; then pass=$$((pass+1)); \
	  elif [ $(1) = 1 ] || echo " $(LINT_GATE) " | grep -q " $$part:$$tool "; then \
	    fail=$$((fail+1)); echo "FAIL $$part $$tool"; \
	  else reported="$$reported $$part:$$tool"; echo "REPORTED (not gating) $$part $$tool"; fi; \
	done; \
	echo "lint: gating pairs: $(if $(filter 1,$(1)),all,$(LINT_GATE))"; \
	[ -n "$$reported" ] && echo "lint: findings reported, not gating:$$reported (see $(LINT_DIR)/)"; \
	echo "$$pass passed, $$fail failed"; test $$fail -eq 0
endef

.PHONY: lint check-lint
lint:
	$(call lint_all,1)
check-lint:
	$(call lint_all,0)

# --- clang build -------------------------------------------------------------
# lib: real objects with clang and the project's flags, both precisions.
CLANG_CFLAGS := $(filter-out -fsanitize=% -fno-sanitize-recover=%,$(CFLAGS_COMMON))
CLANG_LIB_OBJ := $(patsubst lib/src/%.c,$(OBJ)/clang/lib/d/%.o,$(LINT_SRC_lib)) \
                 $(patsubst lib/src/%.c,$(OBJ)/clang/lib/f/%.o,$(LINT_SRC_lib))
$(OBJ)/clang/lib/d/%.o: lib/src/%.c
	@mkdir -p $(@D)
	$(CLANG) $(CLANG_CFLAGS) -Ilib/include -fPIC $(DEPFLAGS) -c $< -o $@
$(OBJ)/clang/lib/f/%.o: lib/src/%.c
	@mkdir -p $(@D)
	$(CLANG) $(CLANG_CFLAGS) -Ilib/include -fPIC -DSPARKY_SINGLE $(DEPFLAGS) -c $< -o $@

CLANG_PARTS := cli firmware-core firmware-linux firmware-stm32
CLANG_SRC_cli := $(LINT_SRC_cli)
CLANG_FLAGS_cli := $(CLANG_CFLAGS) $(LINT_DEFS_cli) $(shell pkg-config --cflags inih 2>/dev/null)
CLANG_SRC_firmware-core := $(wildcard firmware/core/*.c firmware/proto/*.c)
CLANG_FLAGS_firmware-core := $(CLANG_CFLAGS) $(LINT_DEFS_firmware)
CLANG_SRC_firmware-linux := $(wildcard firmware/port/linux/*.c)
CLANG_FLAGS_firmware-linux := $(CLANG_CFLAGS) $(LINT_DEFS_firmware) -DFW_BUILD_ID=0
CLANG_SRC_firmware-stm32 := $(LINT_SRC_firmware-stm32)
CLANG_FLAGS_firmware-stm32 := -std=c11 -O2 $(WARN) -ffp-contract=off -fno-math-errno $(LINT_ARM) \
                              $(LINT_DEFS_firmware-stm32)

define clang_part_rule
.PHONY: clang-$(1)
clang-$(1):
	@mkdir -p $(LINT_DIR)
	@bad=0; : > $(LINT_DIR)/clang-$(1).txt; for f in $(CLANG_SRC_$(1)); do \
	  $(CLANG) $(CLANG_FLAGS_$(1)) -Werror -fsyntax-only $$$$f >> $(LINT_DIR)/clang-$(1).txt 2>&1 || bad=$$$$((bad+1)); \
	done; \
	echo "clang $(1): $(words $(CLANG_SRC_$(1))) files, $$$$bad with warnings"; \
	grep -E 'error:' $(LINT_DIR)/clang-$(1).txt | sed 's/:[0-9]*:[0-9]*: error: .*\[/: [/' | sort | uniq -c | head -n 20; \
	test $$$$bad -eq 0
endef
$(foreach p,$(CLANG_PARTS),$(eval $(call clang_part_rule,$(p))))

.PHONY: clang-lib check-clang
clang-lib:
	@mkdir -p $(LINT_DIR)
	@if $(MAKE) --no-print-directory -s $(CLANG_LIB_OBJ) > $(LINT_DIR)/clang-lib.txt 2>&1; then \
	  echo "clang lib: $(words $(CLANG_LIB_OBJ)) objects (double and float), no warnings"; \
	else cat $(LINT_DIR)/clang-lib.txt; exit 1; fi

check-clang:
	@pass=0; fail=0; reported=""; for part in lib $(CLANG_PARTS); do \
	  if $(MAKE) --no-print-directory clang-$$part; then pass=$$((pass+1)); \
	  elif [ $$part = lib ] || echo " $(CLANG_GATE) " | grep -q " $$part "; then \
	    fail=$$((fail+1)); echo "FAIL clang $$part"; \
	  else reported="$$reported $$part"; echo "REPORTED (not gating) clang $$part"; fi; \
	done; echo "clang: gating parts: lib $(CLANG_GATE)"; \
	[ -n "$$reported" ] && echo "clang: warnings reported, not gating:$$reported (see $(LINT_DIR)/)"; \
	echo "$$pass passed, $$fail failed"; test $$fail -eq 0

# --- valgrind memcheck ---------------------------------------------------------
# Under SANITIZE=1 the binaries carry ASan, which valgrind cannot run: the
# same commands then run directly and ASan/UBSan check them (the script says so).
MEMCHECK_MODE := $(if $(filter 1,$(SANITIZE)),asan,valgrind)
MEMCHECK_DEPS := $(FUZZ_REGRESS_BINS) $(BIN)/sparky-dyn
.PHONY: check-memcheck
check-memcheck: $(MEMCHECK_DEPS)
	@tests/lint/memcheck.sh $(BIN) $(FUZZ_DIR) $(LINT_DIR)/memcheck $(MEMCHECK_MODE)

# --- clang-format ----------------------------------------------------------------
# The tree follows .clang-format (a gating pair of check-lint); `make format`
# applies it.  Generated sources are left as their generators write them.
.PHONY: format format-check lint-format-tree
format:
	@tests/lint/format.sh fix
format-check lint-format-tree:
	@tests/lint/format.sh check

DEB_PACKAGES += cppcheck clang clang-tidy clang-format valgrind
CHECK_TARGETS += check-lint check-clang check-memcheck

# --- soak (outside CI) -----------------------------------------------------------
SOAK_SECONDS ?= 600
.PHONY: soak
soak: $(BIN)/sparky-fw vcan-tools
	@BUILD=$(BUILD) tests/lint/soak.sh $(SOAK_SECONDS) $(BIN) $(VCAN_BIN)
