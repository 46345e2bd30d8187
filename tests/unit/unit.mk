# tests/unit: Check suites for every function of lib/, built and run twice:
# against libsparky (double) and, with -DSPARKY_SINGLE, libsparky_f32 (float).
#
#   make check-unit     run both (Check prints a summary per precision)
#   make unit-sample-coverage  the sanitized pass's smaller sample reaches
#                       every line and branch the full one does (below)
#   make check-lib-symbols  the archives' and shared libraries' symbols
#                       (tests/unit/lib_symbols.sh) (CHECK_TARGETS)
#
# Deterministic: the random cases come from a seeded generator; set
# SPARKY_TEST_SEED=<n> to explore other cases.
#
# Tolerances (testutil.h TOL_REL): balances and equation checks within 1e-12
# (double) / 1e-5 (float) of the force scale (largest weight, |T|/r1 or force
# of the state), moments also times the length scale (largest of r1, r2, l2,
# e_x, e_y).  inverse(forward(T)) within 1e-12 (double) / 1e-5 (float) of
# max(|T|, |a0/a1|): the torque equivalent of the friction offset a0 bounds
# the achievable accuracy when |T| is smaller than it.

UNIT_SRC := $(wildcard tests/unit/*.c)
UNIT_CHECK_CFLAGS := $(shell pkg-config --cflags check 2>/dev/null)
UNIT_CHECK_LIBS := $(shell pkg-config --libs check 2>/dev/null || echo -lcheck)
UNIT_CFLAGS := $(CFLAGS_COMMON) -Ilib/include -Itests/unit $(UNIT_CHECK_CFLAGS)
# The long sweeps' sample under the sanitizers: a tenth (testutil.h,
# SAMPLES).  The sanitizers look for memory errors and undefined behaviour
# on the paths the tests take; `make unit-sample-coverage` checks, suite by
# suite and in both precisions, that the tenth executes every line and takes
# every branch of lib/src that the full sample does (gcov's counts of two
# --coverage builds compared: tests/unit/sample_coverage.py).  What the
# sweeps count (flags raised, constraints that bind, cases checked) stays
# asserted, the thresholds scaled.  Run it when a sweep or lib/ changes.
UNIT_SAN_SAMPLE_DIVISOR := 10
UNIT_SAMPLE_DIVISOR ?= $(if $(filter 1,$(SANITIZE)),$(UNIT_SAN_SAMPLE_DIVISOR),1)
UNIT_CFLAGS += -DTEST_SAMPLE_DIVISOR=$(UNIT_SAMPLE_DIVISOR)

UNIT_OBJ_D := $(patsubst tests/unit/%.c,$(OBJ)/tests/unit/d/%.o,$(UNIT_SRC))
UNIT_OBJ_F := $(patsubst tests/unit/%.c,$(OBJ)/tests/unit/f/%.o,$(UNIT_SRC))
UNIT_BIN_D := $(BUILD)/tests/unit-tests
UNIT_BIN_F := $(BUILD)/tests/unit-tests-f32

$(OBJ)/tests/unit/d/%.o: tests/unit/%.c
	@mkdir -p $(@D)
	$(CC) $(UNIT_CFLAGS) $(DEPFLAGS) -c $< -o $@
$(OBJ)/tests/unit/f/%.o: tests/unit/%.c
	@mkdir -p $(@D)
	$(CC) $(UNIT_CFLAGS) -DSPARKY_SINGLE $(DEPFLAGS) -c $< -o $@

$(UNIT_BIN_D): $(UNIT_OBJ_D) $(SPARKY_A)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $(UNIT_OBJ_D) $(SPARKY_A) $(UNIT_CHECK_LIBS) -lm
$(UNIT_BIN_F): $(UNIT_OBJ_F) $(SPARKY_F32_A)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $(UNIT_OBJ_F) $(SPARKY_F32_A) $(UNIT_CHECK_LIBS) -lm

.PHONY: unit-tests check-unit
unit-tests: $(UNIT_BIN_D) $(UNIT_BIN_F)
ALL_TARGETS += unit-tests

# Both precisions run even if the first fails; the target fails if either does.
check-unit: $(UNIT_BIN_D) $(UNIT_BIN_F)
	@rc=0; \
	$(UNIT_BIN_D) || rc=1; \
	$(UNIT_BIN_F) || rc=1; \
	exit $$rc
CHECK_TARGETS += check-unit

.PHONY: unit-sample-coverage
unit-sample-coverage:
	@python3 tests/unit/sample_coverage.py $(BUILD)/sample-coverage $(UNIT_SAN_SAMPLE_DIVISOR)

# Both precisions link into one program; each exports exactly sparky.h's API.
.PHONY: check-lib-symbols
check-lib-symbols: $(SPARKY_A) $(SPARKY_F32_A) $(SPARKY_SO) $(SPARKY_F32_SO)
	@tests/unit/lib_symbols.sh lib/include/sparky/sparky.h $(LIBDIR)
CHECK_TARGETS += check-lib-symbols
DEB_PACKAGES += check pkg-config
