#!/usr/bin/env bash
# run_bench.sh - `make bench`: run every benchmark once and write
# bench/RESULTS.md and the plots in bench/ (each written whole: temporary
# file, then rename).  Raw outputs go to $BUILD/bench/results/ (build/ by default).
# Section 3b runs the firmware report when QEMU_STM is set (bench.mk sets it
# when the ARM toolchain is there); section 7 reads the last make check-vcan
# log ($BUILD/vcan/suite.log, or VCAN_LOG) and records its date.
set -euo pipefail
BIN=${BIN:-build/bin}
BUILD=${BUILD:-build}
PY=${PY:-$BUILD/venv-bench/bin/python}
R=$BUILD/bench/results
rm -rf "$R"
mkdir -p "$R"
{
  echo "date_utc $(date -u '+%Y-%m-%d %H:%M:%S')"
  echo "cpu_model $(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -n 1)"
  echo "cpu_mhz $(sed -n 's/^cpu MHz[[:space:]]*: //p' /proc/cpuinfo | head -n 1)"
  echo "cpus $(nproc)"
  echo "kernel $(uname -sr)"
  echo "cc $(${CC:-gcc} --version | head -n 1)"
  echo "cxx $(${CXX:-g++} --version | head -n 1)"
  echo "git_commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown)$(git diff --quiet HEAD -- lib bench 2>/dev/null || echo ' (with uncommitted changes in lib/ or bench/)')"
  echo "loadavg_start $(cut -d ' ' -f 1-3 /proc/loadavg)"
} > "$R/machine.kv"

echo "== 1. cost of one evaluation (bench_eval)"
"$BIN/bench_eval" --out "$R/eval.kv" | tee "$R/eval.txt"

echo "== 2-3. fixed cost and flop count (fixedcost.sh)"
BIN=$BIN PY=$PY bench/fixedcost.sh --out "$R/fixedcost.kv" | tee "$R/fixedcost.txt"

echo "== 3b. instructions per call on the emulated Cortex-M4F (firmware report)"
if [ -n "${QEMU_STM:-}" ] && command -v qemu-system-arm >/dev/null; then
  set +e
  tools/mcu/report.sh "$QEMU_STM" "$FWB" "$ARM_OBJ" "${FW_LIB_STACK_MAX:-256}" \
    > "$R/mcu_report.txt" 2>&1
  echo "mcu_report_rc $?" >> "$R/machine.kv"
  set -e
  cp "$FWB/icount.log" "$R/mcu_icount.log" 2>/dev/null || true
  grep -E '^== 5|^  sparky_|^  fw_core_tick|^icount-core|^forward dynamics|^whole control|^library|^  ->|fixed-cost|^[0-9]+ passed' "$R/mcu_report.txt" || true
else
  echo "mcu_report_rc skipped" >> "$R/machine.kv"
  echo "skipped: no ARM toolchain or qemu-system-arm"
fi

echo "== 7. firmware command-to-telemetry latency (from the last make check-vcan log)"
VCAN_LOG=${VCAN_LOG:-$BUILD/vcan/suite.log}
if [ -f "$VCAN_LOG" ]; then
  cp "$VCAN_LOG" "$R/vcan_suite.log"
  echo "vcan_log_mtime $(date -u -r "$VCAN_LOG" '+%Y-%m-%d %H:%M:%S')" >> "$R/machine.kv"
  grep -E '^PASS: raw-echo-latency|latency at 1 kHz|^@@DONE' "$R/vcan_suite.log" | cut -c1-400 || true
else
  echo "vcan_log_mtime none" >> "$R/machine.kv"
  echo "no $VCAN_LOG: run make check-vcan first (section 7 will say so)"
fi

echo "== 4-6. simulate, sweep, growth (sim_bench.py)"
# A private copy: other work on this tree may relink build/bin/sparky-dyn mid-run.
cp "$BIN/sparky-dyn" "$R/sparky-dyn"
SPARKY_DYN="$R/sparky-dyn" "$PY" bench/sim_bench.py --out "$R/sim.kv" --md "$R/sim.md" \
  --eval-kv "$R/eval.kv" --plots bench | tee "$R/sim.txt"
echo "== 8. the Python package (python_bench.py, with build/venv's sparky: make python)"
if "$BUILD/venv/bin/python3" -c "import sparky" 2>/dev/null; then
  # the copy of the program outside the tree finds no default parameter file
  SPARKY_DYN_PARAMS="$PWD/data/sparky.params" \
    "$BUILD/venv/bin/python3" bench/python_bench.py --cli "$R/sparky-dyn" --markdown > "$R/python.md"
  cat "$R/python.md"
else
  echo "skipped: no sparky in $BUILD/venv (make python)"
fi
echo "== 9. the full model against MuJoCo (full_speed.py)"
"$PY" bench/full_speed.py --speed-bin "$BIN/bench_full_speed" --cli "$R/sparky-dyn" \
  --out "$R/full_speed.kv" --md "$R/full_speed.md" | tee "$R/full_speed.txt"
echo "loadavg_end $(cut -d ' ' -f 1-3 /proc/loadavg)" >> "$R/machine.kv"

"$PY" bench/gen_results.py "$R" bench/RESULTS.md
echo "wrote bench/RESULTS.md"
