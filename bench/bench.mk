# bench/: benchmarks (see bench/RESULTS.md).
#
#   make bench              build and run every benchmark, write bench/RESULTS.md and plots
#   make bench-build        only build the benchmark programs
#   make check-bench-smoke  each benchmark runs a few iterations and checks its answers
#   make bench-sil          the firmware's timings on a vcan bus (a qemu VM without vcan
#                           here): echo, command-to-torque, the 1 kHz closed loop
#
# MuJoCo, scipy and numpy come from PyPI into the venv $(BENCH_VENV)
# (bench/requirements.txt); nothing else outside Debian.

BENCH_PYTHON ?= python3
BENCH_VENV := $(BUILD)/venv-bench
BENCH_STAMP := $(BENCH_VENV)/.installed
BENCH_OBJ := $(OBJ)/bench
# Stable links into the venv's mujoco package (made when the venv is built).
BENCH_MJ := $(BUILD)/bench/mujoco

BENCH_CXXFLAGS := -std=c++17 $(OPT) -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Werror \
                  -ffp-contract=off -fno-math-errno -DNDEBUG $(SAN_FLAGS) \
                  -isystem /usr/include/eigen3 -Ibench -Ilib/include
BENCH_CFLAGS := $(CFLAGS_COMMON) -Ibench -Ilib/include

$(BENCH_STAMP): bench/requirements.txt
	rm -rf $(BENCH_VENV) $(BENCH_MJ)
	$(BENCH_PYTHON) -m venv $(BENCH_VENV)
	$(BENCH_VENV)/bin/pip install --quiet --disable-pip-version-check -r bench/requirements.txt
	@mkdir -p $(BENCH_MJ)
	d=$$($(BENCH_VENV)/bin/python -c 'import mujoco, os; print(os.path.dirname(mujoco.__file__))') && \
	  test -f $$d/include/mujoco/mujoco.h && lib=$$(ls $$d/libmujoco.so.* | head -n 1) && \
	  test -n "$$lib" && ln -sfn $$d/include $(BENCH_MJ)/include && ln -sfn $$lib $(BENCH_MJ)/libmujoco.so && \
	  echo "$$d" > $(BENCH_MJ)/dir
	touch $@

$(BENCH_OBJ)/%.o: bench/%.c
	@mkdir -p $(@D)
	$(CC) $(BENCH_CFLAGS) $(DEPFLAGS) -c $< -o $@
$(BENCH_OBJ)/%_f.o: bench/%.c
	@mkdir -p $(@D)
	$(CC) $(BENCH_CFLAGS) -DSPARKY_SINGLE $(DEPFLAGS) -c $< -o $@
$(BENCH_OBJ)/%.o: bench/%.cpp
	@mkdir -p $(@D)
	$(CXX) $(BENCH_CXXFLAGS) $(DEPFLAGS) -c $< -o $@
$(BENCH_OBJ)/eval_mujoco.o: bench/eval_mujoco.c $(BENCH_STAMP)
	@mkdir -p $(@D)
	$(CC) $(BENCH_CFLAGS) -isystem $(BENCH_MJ)/include $(DEPFLAGS) -c $< -o $@

BENCH_EVAL_OBJ := $(addprefix $(BENCH_OBJ)/,bench_eval.o bench_common.o eval_sparky.o eval_sparky_f.o \
                  eval_eigen.o eval_mujoco.o eval_bare.o)
$(BIN)/bench_eval: $(BENCH_EVAL_OBJ) $(SPARKY_A) $(SPARKY_F32_A) $(BENCH_STAMP)
	@mkdir -p $(@D)
	$(CXX) $(LDFLAGS) -o $@ $(BENCH_EVAL_OBJ) $(SPARKY_A) $(SPARKY_F32_A) \
	  $(BENCH_MJ)/libmujoco.so -Wl,-rpath,$$(cat $(BENCH_MJ)/dir) -linih -lm

# The fixed-cost programs run under callgrind, and bench/flops.py joins
# callgrind's instruction addresses with objdump's, hence -no-pie.
$(BIN)/bench_fixedcost: bench/fixedcost.c $(SPARKY_A) lib/include/sparky/sparky.h
	@mkdir -p $(@D)
	$(CC) $(BENCH_CFLAGS) -no-pie $(LDFLAGS) -o $@ $< $(SPARKY_A)
$(BIN)/bench_fixedcost_f32: bench/fixedcost.c $(SPARKY_F32_A) lib/include/sparky/sparky.h
	@mkdir -p $(@D)
	$(CC) $(BENCH_CFLAGS) -DSPARKY_SINGLE -no-pie $(LDFLAGS) -o $@ $< $(SPARKY_F32_A)

BENCH_BINS := $(BIN)/bench_eval $(BIN)/bench_fixedcost $(BIN)/bench_fixedcost_f32

.PHONY: bench bench-build check-bench-smoke
bench-build: $(BENCH_BINS)

check-bench-smoke: $(BENCH_BINS) $(BIN)/sparky-dyn $(BENCH_STAMP)
	BIN=$(BIN) PY=$(BENCH_VENV)/bin/python SANITIZE=$(SANITIZE) ./bench/smoke.sh

# With the ARM toolchain, section 3b runs the firmware report (instruction
# counts per call on the emulated Cortex-M4F) in the same run.
# (This file is included before firmware/stm32.mk, so the images are named
# here rather than through its variables, which are not yet defined.)
BENCH_HAVE_ARM := $(shell command -v arm-none-eabi-gcc 2>/dev/null)
BENCH_MCU_DEPS := $(if $(BENCH_HAVE_ARM),$(BUILD)/firmware/sparky-stm32f405-selftest.elf \
                    $(BUILD)/firmware/sparky-stm32f405.elf)
bench: $(BENCH_BINS) $(BIN)/sparky-dyn $(BENCH_STAMP) $(BENCH_MCU_DEPS)
	BIN=$(BIN) BUILD=$(BUILD) PY=$(BENCH_VENV)/bin/python \
	  QEMU_STM="$(if $(BENCH_HAVE_ARM),$(QEMU_STM))" FWB=$(FWB) ARM_OBJ=$(ARM_OBJ) \
	  FW_LIB_STACK_MAX=$(FW_LIB_STACK_MAX) ./bench/run_bench.sh

CHECK_TARGETS += check-bench-smoke
DEB_PACKAGES += libeigen3-dev libinih-dev valgrind gnuplot-nox python3-venv binutils

# The full model (simulate --model full) against an equivalent MuJoCo model
# on five scenarios, without bounds (bench/full_mujoco.py; the bounds are
# check-full-mujoco's, tests/full/full.mk).
.PHONY: bench-full-mujoco
bench-full-mujoco: $(BIN)/sparky-dyn $(BENCH_STAMP)
	$(BENCH_VENV)/bin/python bench/full_mujoco.py $(BIN)/sparky-dyn

# Where the quasi-static model holds: a map of simulate --model full runs
# (bench/full_validity.py; writes docs/figures/full-validity.png).
.PHONY: bench-full-validity
bench-full-validity: $(BIN)/sparky-dyn
	@mkdir -p $(BUILD)/bench
	python3 bench/full_validity.py $(BIN)/sparky-dyn $(BUILD)/bench/full-validity.csv docs/figures/full-validity.png

# simulate --model full timed in process (bench/full_speed.c links the CLI's
# core library; cli/cli.mk is included after this file, hence the paths
# spelled out here and the CLI's variables used in the recipes only) against
# MuJoCo on the same scenarios (bench/full_speed.py; part of make bench,
# its --smoke form in check-bench-smoke).
BENCH_FULL_SPEED := $(BIN)/bench_full_speed
$(BENCH_OBJ)/full_speed.o: bench/full_speed.c
	@mkdir -p $(@D)
	$(CC) $(CLI_CFLAGS) $(DEPFLAGS) -c $< -o $@
$(BENCH_FULL_SPEED): $(BENCH_OBJ)/full_speed.o $(OBJ)/cli/libsparkydyn.a $(SPARKY_A) $(SPARKY_F32_A)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $< $(OBJ)/cli/libsparkydyn.a $(CLI_LDLIBS)
check-bench-smoke bench: $(BENCH_FULL_SPEED)

.PHONY: bench-full-speed
bench-full-speed: $(BENCH_FULL_SPEED) $(BIN)/sparky-dyn $(BENCH_STAMP)
	@mkdir -p $(BUILD)/bench
	$(BENCH_VENV)/bin/python bench/full_speed.py --speed-bin $(BENCH_FULL_SPEED) \
	  --cli $(BIN)/sparky-dyn --out $(BUILD)/bench/full_speed.kv --md $(BUILD)/bench/full_speed.md

# The firmware's timings on a vcan bus, in the vcan harness's VM when the
# kernel has no vcan (bench/sil_bench.sh; section 10 of bench/RESULTS.md,
# also bench/sil_results.md).  Not part of make bench or make check: it
# boots the VM SIL_RUNS times (default 2), several minutes.  The tools are
# tests/vcan/vcan.mk's (included after this file, hence the paths).
.PHONY: bench-sil
bench-sil: vcan-tools $(BIN)/sparky-fw $(BIN)/sparky-dyn
	BUILD=$(BUILD) TOOLS=$(BUILD)/vcan/bin SPARKY_FW=$(BIN)/sparky-fw SPARKY_DYN=$(BIN)/sparky-dyn \
	  ./bench/sil_bench.sh
