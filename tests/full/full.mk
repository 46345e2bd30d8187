# tests/full/: the full planar model (simulate --model full) against MuJoCo.
#
#   make check-full-mujoco  tests/full/check_full_mujoco.py: five scenarios
#                           that leave the source's mode (the box tipping,
#                           the hand sliding up, contact lost, wheel spin,
#                           the box landing) in both models; trajectories,
#                           contact forces and the times of the mode changes
#                           against bounds written with their reasons; a
#                           line per scenario and `N passed, N failed`
#
# MuJoCo comes from PyPI into the benchmark venv (bench/bench.mk's
# $(BENCH_STAMP), bench/requirements.txt); the equivalent model, its
# scenarios and detectors are bench/full_mujoco.py's (make bench-full-mujoco
# prints the same comparison without bounds).

.PHONY: check-full-mujoco
check-full-mujoco: $(BIN)/sparky-dyn $(BENCH_STAMP)
	$(BENCH_VENV)/bin/python tests/full/check_full_mujoco.py $(BIN)/sparky-dyn

CHECK_TARGETS += check-full-mujoco
