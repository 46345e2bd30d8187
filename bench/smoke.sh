#!/usr/bin/env bash
# smoke.sh - `make check-bench-smoke`: every benchmark program runs a few
# iterations (seconds in all) and checks that its answers are sane, so that
# the benchmarks cannot rot.  It measures nothing worth reporting.
# Ends with "N passed, N failed"; exits non-zero on any failure.
set -uo pipefail
BIN=${BIN:-build/bin}
PY=${PY:-build/venv-bench/bin/python}
pass=0
fail=0
step() {
  local name=$1
  shift
  echo "--- $name"
  if "$@"; then pass=$((pass + 1)); echo "--- $name: ok"; else fail=$((fail + 1)); echo "--- $name: FAILED"; fi
}
step "bench_eval (closed form vs Eigen vs MuJoCo, cross-checked)" "$BIN/bench_eval" --smoke
if [ "${SANITIZE:-}" = 1 ]; then
  # ASan binaries cannot run under valgrind: run the fixed-cost cases natively
  # (their flag checks) and say that the instruction counts were not taken.
  step "bench_fixedcost cases (native; SANITIZE=1 build, callgrind not applicable)" \
    bash -c "$BIN/bench_fixedcost forward >/dev/null && $BIN/bench_fixedcost_f32 forward >/dev/null"
else
  step "fixedcost.sh --smoke (callgrind, min == max)" env BIN="$BIN" PY=python3 bench/fixedcost.sh --smoke
fi
step "sim_bench.py --smoke (sparky-dyn simulate/sweep vs scipy)" \
  env SPARKY_DYN="$BIN/sparky-dyn" "$PY" bench/sim_bench.py --smoke
step "full_speed.py --smoke (simulate --model full vs MuJoCo, in process)" \
  "$PY" bench/full_speed.py --smoke --speed-bin "$BIN/bench_full_speed" --cli "$BIN/sparky-dyn"
echo "bench smoke: $pass passed, $fail failed"
echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
