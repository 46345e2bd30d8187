# tests/cli/: Check tests of the sparky-dyn cores and end-to-end runs of the
# built binary.
#
#   make check-cli-unit   Check suite (parsers, output, atomic files, eval,
#                         simulate vs the analytic answer, sweep, push-pull)
#   make check-cli-e2e    tests/cli/e2e.py against $(BIN)/sparky-dyn (golden CSVs,
#                         analytic simulate, every bad-input class, gnuplot PNG,
#                         sweep --format npy read back by numpy: python3-numpy)
#   make check-cli-docs   tests/cli/doc_examples.py: the example commands of
#                         README.md (the tour and inline ones), the man page's
#                         sections' Examples and docs/protocol.md's host-only can commands
#                         run (exit 0, files written), and the numbers the
#                         README quotes still come out
#   make check-cli-sundials7
#                         the CLI built with -Werror against SUNDIALS 7.1.1 and
#                         check-cli-unit + the e2e groups that reach SUNDIALS
#                         (e2e.py --ode) run on it (source from PyPI, built
#                         under $(BUILD)/sundials7: tests/cli/sundials7.sh)
#   make golden-cli       regenerate data/golden/*.csv (review the diff!)

CHECK_CFLAGS := $(shell pkg-config --cflags check 2>/dev/null)
CHECK_LIBS := $(or $(shell pkg-config --libs check 2>/dev/null),-lcheck -lsubunit -lrt -lm -pthread)
CLI_TEST_BIN := $(BIN)/check_cli

$(OBJ)/tests/cli/check_cli.o: tests/cli/check_cli.c tests/cli/clitests.mk
	@mkdir -p $(@D)
	$(CC) $(CLI_CFLAGS) $(CHECK_CFLAGS) -Wno-conversion -Wno-double-promotion \
	  -DPARAMS_FILE='"data/sparky.params"' $(DEPFLAGS) -c $< -o $@

$(CLI_TEST_BIN): $(OBJ)/tests/cli/check_cli.o $(CLI_CORE_A) $(FW_CORE_A) $(FW_PROTO_A) $(SPARKY_A) $(SPARKY_F32_A)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $< $(CLI_CORE_A) $(CLI_LDLIBS) $(CHECK_LIBS)

.PHONY: check-cli-unit check-cli-e2e check-cli-docs check-cli-sundials7 golden-cli
check-cli-unit: $(CLI_TEST_BIN)
	CK_FORK=yes $(CLI_TEST_BIN)

# E2E_FLAGS: --ode for the groups that reach SUNDIALS only (check-cli-sundials7).
E2E_FLAGS ?=
check-cli-e2e: $(BIN)/sparky-dyn
	python3 tests/cli/e2e.py $(E2E_FLAGS) $(BIN)/sparky-dyn

check-cli-docs: $(BIN)/sparky-dyn
	python3 tests/cli/doc_examples.py $(BIN)/sparky-dyn

check-cli-sundials7:
	tests/cli/sundials7.sh $(BUILD)

golden-cli: $(BIN)/sparky-dyn
	python3 tests/cli/e2e.py --regenerate $(BIN)/sparky-dyn

CHECK_TARGETS += check-cli-unit check-cli-e2e check-cli-docs check-cli-sundials7
DEB_PACKAGES += check python3 python3-numpy cmake clang-tidy

# check-cli-gains: Check suite of `gains`' cores (cli/gains_core.c,
# cli/gains_lqr.cc): linearisation against the closed form, the zero-order
# hold, the Riccati design, its failures and margins, the gains file.
GAINS_TEST_BIN := $(BIN)/check_gains
$(OBJ)/tests/cli/check_gains.o: tests/cli/check_gains.c tests/cli/clitests.mk
	@mkdir -p $(@D)
	$(CC) $(CLI_CFLAGS) $(CHECK_CFLAGS) -Wno-conversion -Wno-double-promotion $(DEPFLAGS) -c $< -o $@
$(GAINS_TEST_BIN): $(OBJ)/tests/cli/check_gains.o $(CLI_CORE_A) $(FW_CORE_A) $(FW_PROTO_A) $(SPARKY_A) $(SPARKY_F32_A)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $< $(CLI_CORE_A) $(CLI_LDLIBS) $(CHECK_LIBS)
.PHONY: check-cli-gains
check-cli-gains: $(GAINS_TEST_BIN)
	CK_FORK=yes $(GAINS_TEST_BIN)
CHECK_TARGETS += check-cli-gains
