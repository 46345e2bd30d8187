#!/bin/bash
# run.sh - the vcan integration harness (`make check-vcan`).
#
# Runs tests/vcan/suite.sh on a real SocketCAN vcan bus:
#   - directly on this machine when its kernel has vcan (root, and
#     `ip link add dev vcan0 type vcan` works, or vcan0 already exists);
#   - otherwise inside a small qemu-system-x86_64 (TCG) virtual machine that
#     boots Debian's stock kernel (the package linux-image-amd64 depends on,
#     fetched once with apt-get download into the cache and unpacked with
#     dpkg -x, never installed) and an initramfs of busybox, the CAN modules,
#     can-utils and the test programs with their shared libraries.
# Results come back over the serial console; host-side checks (cantools
# decoding of the candump capture) run here.  The exit status is the tests'
# own result, never qemu's.  The last line is `N passed, N failed`.
#
# Environment:
#   SPARKY_SKIP_VCAN=1     skip the harness explicitly (prints SKIPPED)
#   SPARKY_VCAN_MODE       auto (default), host or vm
#   SPARKY_VCAN_CACHE      kernel cache (default $BUILD/vcan/cache)
#   SPARKY_VCAN_TIMEOUT    seconds before the VM is killed (default 600)
#   BUILD TOOLS SPARKY_FW SPARKY_DYN DBC VENV_PY   set by tests/vcan/vcan.mk
#   SPARKY_PY              a venv's python3 with the sparky package, python-can and
#                          cantools (build/venv): the Python client's test
#                          (suite-py.sh); in the VM a copy of that venv
set -u
HERE=$(cd "$(dirname "$0")" && pwd)
BUILD=${BUILD:-build}
VCAN_DIR="$BUILD/vcan"
TOOLS=${TOOLS:-$VCAN_DIR/bin}
SPARKY_FW=${SPARKY_FW:-}
SPARKY_DYN=${SPARKY_DYN:-}
DBC=${DBC:-}
VENV_PY=${VENV_PY:-}
SPARKY_PY=${SPARKY_PY:-}
CACHE=${SPARKY_VCAN_CACHE:-$VCAN_DIR/cache}
MODE=${SPARKY_VCAN_MODE:-auto}
VM_TIMEOUT=${SPARKY_VCAN_TIMEOUT:-600}
LOG="$VCAN_DIR/suite.log"

die() {
    echo "FAIL: vcan-harness ($*)"
    echo "0 passed, 1 failed"
    exit 1
}

if [ "${SPARKY_SKIP_VCAN:-}" = 1 ]; then
    echo "vcan harness: SKIPPED (SPARKY_SKIP_VCAN=1 was set; no CAN test ran)"
    echo "0 passed, 0 failed, 1 skipped"
    # make check counts the suite as skipped, not passed
    if [ -n "${SPARKY_CHECK_SKIP_FILE:-}" ]; then : > "$SPARKY_CHECK_SKIP_FILE"; fi
    exit 0
fi

mkdir -p "$VCAN_DIR" || die "cannot create $VCAN_DIR"
VCAN_DIR=$(cd "$VCAN_DIR" && pwd)
LOG="$VCAN_DIR/suite.log"
[ -x "$TOOLS/vcan-tool" ] || die "$TOOLS/vcan-tool is not built (run make check-vcan)"
[ -z "$SPARKY_FW" ] || [ -x "$SPARKY_FW" ] || die "the firmware port $SPARKY_FW is not built"

# Clean a console stream: terminal control sequences, carriage returns and
# other control characters out, newlines and tabs kept.
clean_stream() {
    sed -u -e 's/\x1b\[[0-9;?]*[A-Za-z]//g' -e 's/\x1b[()][A-Za-z0-9]//g' | tr -d '\000-\010\013-\037\177'
}

# Print the result lines live as they come.
show_results() {
    while IFS= read -r line; do
        printf '%s\n' "$line" >> "$LOG"
        case "$line" in
        PASS:* | FAIL:* | INFO:* | "NOT RUN:"*) printf '%s\n' "$line" ;;
        esac
    done
}

# --- choose the bus -----------------------------------------------------------
host_has_vcan() {
    [ "$(id -u)" = 0 ] || return 1
    command -v ip > /dev/null || return 1
    if ip -details link show vcan0 2> /dev/null | grep -q 'vcan'; then
        CREATED_VCAN=0
    elif ip link add dev vcan0 type vcan 2> /dev/null; then
        CREATED_VCAN=1
    else
        return 1
    fi
    ip link set up vcan0 || return 1
}

why_no_host=""
if [ "$MODE" = auto ] || [ "$MODE" = host ]; then
    if host_has_vcan; then
        MODE=host
    else
        why_no_host="this kernel has no vcan: $(ip link add dev vcan0 type vcan 2>&1 | head -n 1)"
        [ "$MODE" = host ] && die "SPARKY_VCAN_MODE=host but $why_no_host"
        MODE=vm
    fi
fi

: > "$LOG"
t_start=$SECONDS
if [ "$MODE" = host ]; then
    echo "INFO: bus: the host's own vcan0"
    IFACE=vcan0 TOOLS="$TOOLS" SPARKY_FW="$SPARKY_FW" SPARKY_DYN="$SPARKY_DYN" DBC_FILE="$DBC" WORK="$VCAN_DIR/work" \
        SPARKY_PY="$SPARKY_PY" \
        sh "$HERE/suite.sh" 2>&1 | clean_stream | show_results
    [ "${CREATED_VCAN:-0}" = 1 ] && ip link del dev vcan0
elif [ "$MODE" = vm ]; then
    echo "INFO: bus: a qemu virtual machine ($why_no_host)"
    # shellcheck source=tests/vcan/vm.sh
    . "$HERE/vm.sh"
    vm_prepare || die "$VM_ERROR"
    vm_boot | clean_stream | show_results
else
    die "SPARKY_VCAN_MODE must be auto, host or vm (not '$MODE')"
fi

# --- read the results -----------------------------------------------------------
passed=$(grep -c '^PASS:' "$LOG")
failed=$(grep -c '^FAIL:' "$LOG")
done_line=$(grep '^@@DONE ' "$LOG" | tail -n 1)
if [ -z "$done_line" ]; then
    echo "FAIL: suite-completed (no @@DONE line: the suite or the VM stopped early; last lines of $LOG:)"
    grep -v '^@@C ' "$LOG" | tail -n 15 | sed 's/^/    | /'
    failed=$((failed + 1))
else
    # The counts read here must be the suite's own: a lost line is a failure.
    want="@@DONE passed=$passed failed=$failed"
    if [ "$done_line" != "$want" ]; then
        echo "FAIL: suite-completed (the suite says '$done_line', the console shows $passed passed, $failed failed)"
        failed=$((failed + 1))
    fi
fi

# Host-side checks on the captures the suite sent back.
if [ -n "$DBC" ] && grep -q '^@@C candump ' "$LOG"; then
    # shellcheck source=tests/vcan/host-checks.sh
    . "$HERE/host-checks.sh"
    host_checks
fi
if [ "$passed" -eq 0 ] && [ "$failed" -eq 0 ]; then
    echo "FAIL: vcan-harness (no test ran)"
    failed=1
fi
echo "INFO: vcan harness took $((SECONDS - t_start)) s ($MODE)"
notrun=$(grep -c '^NOT RUN:' "$LOG" || true)
[ "$notrun" -eq 0 ] || echo "INFO: $notrun case(s) not run, the machine could not set them up (NOT RUN lines above; not counted as passes)"
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
