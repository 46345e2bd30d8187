#!/bin/bash
# sil_bench.sh - `make bench-sil`: the firmware's timings on a vcan bus
# (tests/vcan/bench-sil.sh), SIL_RUNS times (default 2), and the report
# (bench/sil_report.py): the table on stdout, bench/sil_results.md, and that
# section in bench/RESULTS.md.
#
# The bus: the host's vcan0 when its kernel has vcan (root, and `ip link add
# dev vcan0 type vcan` works or vcan0 exists); otherwise the vcan harness's
# VM (tests/vcan/vm.sh: the same kernel, modules, /init and qemu command as
# make check-vcan), booted once per run with bench-sil.sh as its suite.
# Besides the runs, on the host: the machine, the load average and the
# busiest processes before and after each run, and the same 1 kHz timer
# wake-up probe as in the VM (sil-bench wakeup, SCHED_FIFO 50): the one
# measurement of the code path that needs no CAN.
#
# Environment: BUILD, TOOLS (vcan clients, sil-bench), SPARKY_FW, SPARKY_DYN
# (set by bench/bench.mk); SIL_RUNS; SPARKY_VCAN_CACHE (the kernel cache,
# default $BUILD/vcan/cache: make check-vcan's); SIL_QUICK=1 a short run
# (2 s probes, 10 s loop: to try the bench, not for figures).
set -u
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${BUILD:-build}
TOOLS=${TOOLS:-$BUILD/vcan/bin}
SPARKY_FW=${SPARKY_FW:-$BUILD/bin/sparky-fw}
SPARKY_DYN=${SPARKY_DYN:-$BUILD/bin/sparky-dyn}
RUNS=${SIL_RUNS:-2}
OUT="$BUILD/bench/sil"
die() {
    echo "bench-sil: $*" >&2
    exit 1
}
for p in "$TOOLS/sil-bench" "$TOOLS/vcan-tool" "$TOOLS/fw-client" "$TOOLS/plant-host" "$SPARKY_FW" "$SPARKY_DYN"; do
    [ -x "$p" ] || die "$p is not built (make vcan-tools all)"
done
case "$RUNS" in '' | *[!0-9]* | 0) die "SIL_RUNS must be a whole number of runs, 1 or more (not '$RUNS')" ;; esac
rm -rf "$OUT" && mkdir -p "$OUT" || die "cannot create $OUT"
OUT=$(cd "$OUT" && pwd)

# The bench's own settings for a quick try (prepended to the suite).
quick=""
[ "${SIL_QUICK:-0}" = 1 ] && quick="BENCH_WAKE_MS=2000 BENCH_ECHO_N=2000 BENCH_CMD_N=500 BENCH_LOOP_S=10 BENCH_LOOP_SEGMENTS=3 BENCH_LOOP_WALL_S=30"

busiest() { ps -eo pcpu,comm --sort=-pcpu --no-headers | head -n 5 | awk '{ printf "%s%s %s%%", (NR > 1 ? ", " : ""), $2, $1 }'; }
{
    echo "date_utc=$(date -u '+%Y-%m-%d %H:%M')"
    echo "cpu=$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -n 1)"
    echo "cpus=$(nproc)"
    echo "kernel=$(uname -sr)"
    echo "git=$(git -C "$ROOT" rev-parse --short HEAD 2> /dev/null || echo unknown)"
    echo "runs=$RUNS"
    echo "quick=${SIL_QUICK:-0}"
} > "$OUT/machine.kv"

host_has_vcan() {
    [ "$(id -u)" = 0 ] && command -v ip > /dev/null || return 1
    ip -details link show vcan0 2> /dev/null | grep -q vcan && return 0
    ip link add dev vcan0 type vcan 2> /dev/null && CREATED_VCAN=1 && ip link set up vcan0
}

clean_stream() {
    sed -u -e 's/\x1b\[[0-9;?]*[A-Za-z]//g' -e 's/\x1b[()][A-Za-z0-9]//g' | tr -d '\000-\010\013-\037\177'
}

# The host's wake-up probe, at the controller's priority when it may.
rt=""
chrt -f 50 true 2> /dev/null && rt="chrt -f 50"
echo "bench-sil: the host's 1 kHz timer wake-up (10 s, ${rt:-normal priority})"
$rt "$TOOLS/sil-bench" wakeup --period-us 1000 --duration-ms 10000 > "$OUT/host-wakeup.txt" 2>&1 ||
    die "sil-bench wakeup failed on the host: $(cat "$OUT/host-wakeup.txt")"
echo "host_rt=${rt:-none}" >> "$OUT/machine.kv"
cat "$OUT/host-wakeup.txt"

CREATED_VCAN=0
if host_has_vcan; then
    MODE=host
else
    MODE=vm
    # The harness's VM with this bench as its suite: HERE is a folder of our
    # own holding bench-sil.sh as suite.sh and the harness's own /init.
    HERE="$OUT/harness"
    mkdir -p "$HERE" || die "cannot create $HERE"
    { [ -n "$quick" ] && echo "$quick" | tr ' ' '\n'; cat "$ROOT/tests/vcan/bench-sil.sh"; } > "$HERE/suite.sh"
    cp "$ROOT/tests/vcan/vm-init.sh" "$ROOT/tests/vcan/py_node.py" "$HERE/" || die "cannot stage the VM's files"
    VCAN_DIR="$OUT/vm"
    mkdir -p "$VCAN_DIR" || die "cannot create $VCAN_DIR"
    CACHE=${SPARKY_VCAN_CACHE:-$BUILD/vcan/cache}
    VM_PARAMS="$ROOT/data/sparky.params"
    SPARKY_PY=""
    DBC=""
    VM_TIMEOUT=1200
    # shellcheck source=../tests/vcan/vm.sh
    . "$ROOT/tests/vcan/vm.sh"
    vm_prepare || die "cannot prepare the VM: $VM_ERROR"
fi
echo "mode=$MODE" >> "$OUT/machine.kv"

for k in $(seq 1 "$RUNS"); do
    log="$OUT/run-$k.log"
    {
        echo "INFO: bench-sil host-start: loadavg=$(cut -d ' ' -f 1-3 /proc/loadavg | tr ' ' ',') busiest=$(busiest | tr ' ' '_')"
    } > "$log"
    echo "bench-sil: run $k of $RUNS ($MODE)"
    t0=$SECONDS
    if [ "$MODE" = host ]; then
        env $quick IFACE=vcan0 TOOLS="$TOOLS" SPARKY_FW="$SPARKY_FW" SPARKY_DYN="$SPARKY_DYN" WORK="$OUT/work-$k" \
            sh "$ROOT/tests/vcan/bench-sil.sh" 2>&1 | tee -a "$log" | grep --line-buffered -E '^(PASS|FAIL|INFO):'
    else
        vm_boot | clean_stream | tee -a "$log" | grep --line-buffered -E '^(PASS|FAIL|INFO):'
    fi
    echo "INFO: bench-sil host-end: loadavg=$(cut -d ' ' -f 1-3 /proc/loadavg | tr ' ' ',') seconds=$((SECONDS - t0)) busiest=$(busiest | tr ' ' '_')" >> "$log"
done
[ "$CREATED_VCAN" = 1 ] && ip link del dev vcan0

python3 "$ROOT/bench/sil_report.py" "$OUT" "$ROOT/bench/sil_results.md" "$ROOT/bench/RESULTS.md"
