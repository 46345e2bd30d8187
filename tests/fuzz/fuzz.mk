# tests/fuzz/: libFuzzer targets (clang), their seed corpora and regression inputs.
#
#   make fuzz                 run every target for FUZZ_SECONDS (default 60) each
#   make fuzz-lib             one target (fuzz-<name> for each name in FUZZ_NAMES)
#   make check-fuzz           CI: every target for FUZZ_CI_SECONDS (default 20) each, FUZZ_CI_JOBS
#                             (default 2) at a time; fails on a finding
#   make check-fuzz-regress   every corpus and regression input through a standalone driver
#                             built with $(CC) (so also gcc, SANITIZE=1 and valgrind see them)
#   make fuzz-merge           minimise what `make fuzz` found back into tests/fuzz/corpus/
#
# A crash is written to $(BUILD)/fuzz/artifacts/<name>/; copy it to
# tests/fuzz/regress/<name>/ once fixed and check-fuzz-regress replays it for ever.
#
# Targets: lib and lib_f32 here; cli_params, cli_profile (tests/fuzz/mk/cli.mk)
# and fw, fw_f32 (tests/fuzz/mk/fw.mk).

FUZZ_CC ?= clang
FUZZ_SECONDS ?= 60
FUZZ_CI_SECONDS ?= 20
FUZZ_DIR := $(BUILD)/fuzz
FUZZ_OBJ := $(OBJ)/fuzz
# The fuzz build makes its own choice of sanitizers, whatever SANITIZE says.
FUZZ_BASE_CFLAGS := $(filter-out -fsanitize=% -fno-sanitize-recover=%,$(CFLAGS_COMMON))
FUZZ_SAN := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
# Code under test: coverage instrumentation without libFuzzer's main.
FUZZ_CFLAGS_LIB := $(FUZZ_BASE_CFLAGS) $(FUZZ_SAN) -fsanitize=fuzzer-no-link -Ilib/include
FUZZ_CFLAGS := $(FUZZ_CFLAGS_LIB) -Itests/fuzz
FUZZ_LDFLAGS := $(FUZZ_SAN) -fsanitize=fuzzer
FUZZ_RUN_FLAGS := -timeout=10 -rss_limit_mb=2048 -print_final_stats=1

FUZZ_NAMES := lib lib_f32
FUZZ_STRICT_NAMES := lib lib_f32
FUZZ_MAXLEN_lib := 512
FUZZ_MAXLEN_lib_f32 := 512

# The library, instrumented, in both precisions.
FUZZ_LIB_SRC := $(wildcard lib/src/*.c)
FUZZ_LIB_OBJ_D := $(patsubst lib/src/%.c,$(FUZZ_OBJ)/lib/d/%.o,$(FUZZ_LIB_SRC))
FUZZ_LIB_OBJ_F := $(patsubst lib/src/%.c,$(FUZZ_OBJ)/lib/f/%.o,$(FUZZ_LIB_SRC))

$(FUZZ_OBJ)/lib/d/%.o: lib/src/%.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS_LIB) $(DEPFLAGS) -c $< -o $@
$(FUZZ_OBJ)/lib/f/%.o: lib/src/%.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS_LIB) -DSPARKY_SINGLE $(DEPFLAGS) -c $< -o $@

$(FUZZ_OBJ)/fuzz_lib.o: tests/fuzz/fuzz_lib.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(DEPFLAGS) -c $< -o $@
$(FUZZ_OBJ)/fuzz_lib_f32.o: tests/fuzz/fuzz_lib.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -DSPARKY_SINGLE $(DEPFLAGS) -c $< -o $@

$(FUZZ_DIR)/fuzz_lib: $(FUZZ_OBJ)/fuzz_lib.o $(FUZZ_LIB_OBJ_D)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_LDFLAGS) -o $@ $^ -lm
$(FUZZ_DIR)/fuzz_lib_f32: $(FUZZ_OBJ)/fuzz_lib_f32.o $(FUZZ_LIB_OBJ_F)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_LDFLAGS) -o $@ $^ -lm

# Standalone regression drivers: the same target code, built with the
# project's compiler and flags (SANITIZE=1 applies), against the real libraries.
FUZZ_REG_CFLAGS := $(CFLAGS_COMMON) -Ilib/include -Itests/fuzz
$(FUZZ_OBJ)/reg/fuzz_main.o: tests/fuzz/fuzz_main.c
	@mkdir -p $(@D)
	$(CC) $(FUZZ_REG_CFLAGS) $(DEPFLAGS) -c $< -o $@
$(FUZZ_OBJ)/reg/fuzz_lib.o: tests/fuzz/fuzz_lib.c
	@mkdir -p $(@D)
	$(CC) $(FUZZ_REG_CFLAGS) $(DEPFLAGS) -c $< -o $@
$(FUZZ_OBJ)/reg/fuzz_lib_f32.o: tests/fuzz/fuzz_lib.c
	@mkdir -p $(@D)
	$(CC) $(FUZZ_REG_CFLAGS) -DSPARKY_SINGLE $(DEPFLAGS) -c $< -o $@
$(FUZZ_DIR)/regress_lib: $(FUZZ_OBJ)/reg/fuzz_main.o $(FUZZ_OBJ)/reg/fuzz_lib.o $(SPARKY_A)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ -lm
$(FUZZ_DIR)/regress_lib_f32: $(FUZZ_OBJ)/reg/fuzz_main.o $(FUZZ_OBJ)/reg/fuzz_lib_f32.o $(SPARKY_F32_A)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ -lm

# Further targets, one fragment each in tests/fuzz/mk/.
include tests/fuzz/mk/cli.mk
include tests/fuzz/mk/fw.mk

FUZZ_BINS := $(addprefix $(FUZZ_DIR)/fuzz_,$(FUZZ_NAMES))
FUZZ_REGRESS_BINS := $(addprefix $(FUZZ_DIR)/regress_,$(FUZZ_NAMES))

.PHONY: fuzz-build fuzz check-fuzz check-fuzz-regress fuzz-merge $(addprefix fuzz-,$(FUZZ_NAMES))
fuzz-build: $(FUZZ_BINS)

# One bounded run: seeds from tests/fuzz/corpus/<name> (read only), new inputs
# into $(FUZZ_DIR)/corpus/<name>, findings into $(FUZZ_DIR)/artifacts/<name>/.
# $(1) = name, $(2) = seconds.
define fuzz_run
	@mkdir -p $(FUZZ_DIR)/corpus/$(1) $(FUZZ_DIR)/artifacts/$(1)
	@echo "fuzz: $(1) for $(2) s"
	@$(FUZZ_DIR)/fuzz_$(1) $(FUZZ_RUN_FLAGS) -max_total_time=$(2) -max_len=$(FUZZ_MAXLEN_$(1)) \
	  -artifact_prefix=$(FUZZ_DIR)/artifacts/$(1)/ $(FUZZ_DIR)/corpus/$(1) tests/fuzz/corpus/$(1) \
	  > $(FUZZ_DIR)/$(1).log 2>&1; rc=$$?; \
	  grep -E '^(#[0-9]+ +DONE|stat::number_of_executed_units|stat::peak_rss_mb)' $(FUZZ_DIR)/$(1).log; \
	  if [ $$rc -ne 0 ]; then tail -n 40 $(FUZZ_DIR)/$(1).log; \
	    echo "fuzz: $(1) FAILED (exit $$rc); log $(FUZZ_DIR)/$(1).log; artifacts:"; \
	    ls $(FUZZ_DIR)/artifacts/$(1)/; exit 1; fi
endef

$(foreach n,$(FUZZ_NAMES),$(eval fuzz-$(n): $(FUZZ_DIR)/fuzz_$(n) ; $$(call fuzz_run,$(n),$$(FUZZ_SECONDS))))

fuzz: fuzz-build
	@pass=0; fail=0; for n in $(FUZZ_NAMES); do \
	  if $(MAKE) --no-print-directory fuzz-$$n; then pass=$$((pass+1)); else fail=$$((fail+1)); fi; \
	done; echo "$$pass passed, $$fail failed"; test $$fail -eq 0

# check-fuzz runs FUZZ_CI_JOBS targets at a time (each a single process, so
# each has a core of its own for its FUZZ_CI_SECONDS), their output printed
# target by target.
FUZZ_CI_JOBS ?= 2
check-fuzz: fuzz-build
	@rm -f $(FUZZ_DIR)/ci-*.out $(FUZZ_DIR)/ci-*.rc; \
	printf '%s\n' $(FUZZ_NAMES) | xargs -P $(FUZZ_CI_JOBS) -I{} sh -c \
	  '$(MAKE) --no-print-directory fuzz-{} FUZZ_SECONDS=$(FUZZ_CI_SECONDS) > $(FUZZ_DIR)/ci-{}.out 2>&1; \
	   echo $$? > $(FUZZ_DIR)/ci-{}.rc'; \
	pass=0; fail=0; for n in $(FUZZ_NAMES); do \
	  cat $(FUZZ_DIR)/ci-$$n.out; \
	  if [ "$$(cat $(FUZZ_DIR)/ci-$$n.rc 2>/dev/null)" = 0 ]; then pass=$$((pass+1)); else fail=$$((fail+1)); fi; \
	done; echo "fuzz targets: $(FUZZ_NAMES) ($(FUZZ_CI_JOBS) at a time, $(FUZZ_CI_SECONDS) s each)"; \
	echo "$$pass passed, $$fail failed"; test $$fail -eq 0

# Every seed and regression input through the standalone driver: all of a
# target's files in one process; if that fails, one process per file, so the
# failure names its input.
check-fuzz-regress: $(FUZZ_REGRESS_BINS)
	@pass=0; fail=0; for n in $(FUZZ_NAMES); do \
	  files=$$(find tests/fuzz/corpus/$$n tests/fuzz/regress/$$n -type f 2>/dev/null | sort); \
	  k=$$(echo "$$files" | grep -c .); \
	  if [ $$k -eq 0 ]; then echo "FAIL $$n: no seed or regression inputs"; fail=$$((fail+1)); continue; fi; \
	  if echo "$$files" | xargs $(FUZZ_DIR)/regress_$$n > $(FUZZ_DIR)/regress_$$n.log 2>&1; then \
	    echo "$$n: $$k inputs, 0 failed"; pass=$$((pass+k)); continue; fi; \
	  bad=0; for f in $$files; do \
	    if ! $(FUZZ_DIR)/regress_$$n "$$f" >/dev/null 2>$(FUZZ_DIR)/regress_$$n.err; then \
	      echo "FAIL $$n: $$f"; head -n 5 $(FUZZ_DIR)/regress_$$n.err; bad=$$((bad+1)); fi; \
	  done; \
	  if [ $$bad -eq 0 ]; then echo "FAIL $$n: the batch run failed:"; tail -n 5 $(FUZZ_DIR)/regress_$$n.log; bad=1; fi; \
	  echo "$$n: $$k inputs, $$bad failed"; pass=$$((pass+k-bad)); fail=$$((fail+bad)); \
	done; echo "$$pass passed, $$fail failed"; test $$fail -eq 0

# Strict builds (-DFUZZ_STRICT): the invariants that the normal build leaves
# out for KNOWN, reported issues (each marked KNOWN in the target's source;
# their reproducers are tests/fuzz/regress/<name>/known-*).  Informational,
# not in check:
#   make fuzz-known    which known-* inputs still fail the strict build
#   make fuzz-strict   run the strict builds for FUZZ_SECONDS each
$(FUZZ_OBJ)/strict/fuzz_lib.o: tests/fuzz/fuzz_lib.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -DFUZZ_STRICT $(DEPFLAGS) -c $< -o $@
$(FUZZ_OBJ)/strict/fuzz_lib_f32.o: tests/fuzz/fuzz_lib.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -DFUZZ_STRICT -DSPARKY_SINGLE $(DEPFLAGS) -c $< -o $@
$(FUZZ_DIR)/fuzz_strict_lib: $(FUZZ_OBJ)/strict/fuzz_lib.o $(FUZZ_LIB_OBJ_D)
	$(FUZZ_CC) $(FUZZ_LDFLAGS) -o $@ $^ -lm
$(FUZZ_DIR)/fuzz_strict_lib_f32: $(FUZZ_OBJ)/strict/fuzz_lib_f32.o $(FUZZ_LIB_OBJ_F)
	$(FUZZ_CC) $(FUZZ_LDFLAGS) -o $@ $^ -lm

.PHONY: fuzz-known fuzz-strict
fuzz-known: $(addprefix $(FUZZ_DIR)/fuzz_strict_,$(FUZZ_STRICT_NAMES))
	@still=0; fixed=0; for n in $(FUZZ_STRICT_NAMES); do \
	  for f in $$(find tests/fuzz/regress/$$n -name 'known-*' -type f 2>/dev/null | sort); do \
	    if $(FUZZ_DIR)/fuzz_strict_$$n "$$f" > $(FUZZ_DIR)/known.log 2>&1; then \
	      echo "fixed: $$f (rename it: drop the known- prefix and the KNOWN guard)"; fixed=$$((fixed+1)); \
	    else echo "still: $$f: $$(grep -A1 'invariant failed' $(FUZZ_DIR)/known.log | tail -n 1)"; \
	      still=$$((still+1)); fi; \
	done; done; echo "known issues: $$still still fail, $$fixed fixed"

fuzz-strict: $(addprefix $(FUZZ_DIR)/fuzz_strict_,$(FUZZ_STRICT_NAMES))
	@for n in $(FUZZ_STRICT_NAMES); do \
	  mkdir -p $(FUZZ_DIR)/corpus/strict_$$n $(FUZZ_DIR)/artifacts/strict_$$n; \
	  echo "fuzz: strict_$$n for $(FUZZ_SECONDS) s"; \
	  $(FUZZ_DIR)/fuzz_strict_$$n $(FUZZ_RUN_FLAGS) -max_total_time=$(FUZZ_SECONDS) -max_len=4096 \
	    -artifact_prefix=$(FUZZ_DIR)/artifacts/strict_$$n/ $(FUZZ_DIR)/corpus/strict_$$n \
	    tests/fuzz/corpus/$$n > $(FUZZ_DIR)/strict_$$n.log 2>&1 \
	    && echo "strict_$$n: no finding" \
	    || echo "strict_$$n: finding: $$(grep -A1 'invariant failed' $(FUZZ_DIR)/strict_$$n.log | tail -n 1)"; \
	done

define fuzz_merge
	@mkdir -p $(FUZZ_DIR)/merged/$(1) && rm -f $(FUZZ_DIR)/merged/$(1)/*
	@$(FUZZ_DIR)/fuzz_$(1) -merge=1 -max_len=$(FUZZ_MAXLEN_$(1)) $(FUZZ_DIR)/merged/$(1) \
	  tests/fuzz/corpus/$(1) $(FUZZ_DIR)/corpus/$(1) > $(FUZZ_DIR)/merge-$(1).log 2>&1
	@echo "$(1): $$(ls $(FUZZ_DIR)/merged/$(1) | wc -l) inputs in $(FUZZ_DIR)/merged/$(1) (copy to tests/fuzz/corpus/$(1))"
endef
$(foreach n,$(FUZZ_NAMES),$(eval fuzz-merge-$(n): $(FUZZ_DIR)/fuzz_$(n) ; $$(call fuzz_merge,$(n))))
fuzz-merge: $(addprefix fuzz-merge-,$(FUZZ_NAMES))

# libclang-rt-dev: the libFuzzer and sanitizer runtimes clang links (not
# pulled in by clang when recommends are not installed, as make deps does).
DEB_PACKAGES += clang libclang-rt-dev
CHECK_TARGETS += check-fuzz-regress check-fuzz
