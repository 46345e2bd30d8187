#!/bin/sh
# suite.sh - the vcan integration tests.  Runs where a vcan interface is up:
# inside the harness's virtual machine (busybox sh), or on a host whose
# kernel has vcan.  POSIX sh only.
#
# Environment:
#   IFACE       the vcan interface, up (default vcan0)
#   TOOLS       folder of the harness's own programs (vcan-tool, fw-client)
#   SPARKY_FW   the firmware's Linux port (empty: the firmware tests are not
#               part of this build; run.sh decides, never this script)
#   SPARKY_DYN  the host tools binary (sparky-dyn), optional in the same way
#   WORK        a scratch folder (default /tmp/vcan-suite)
#
# Output, one line each (run.sh reads them):
#   PASS: <test> <details>      FAIL: <test> <why>      INFO: <anything>
#   @@C <capture> <line>        a line of a capture for the host to check
#   @@DONE passed=N failed=M    the last line
IFACE=${IFACE:-vcan0}
TOOLS=${TOOLS:?TOOLS must name the folder of vcan-tool}
WORK=${WORK:-/tmp/vcan-suite}
VT="$TOOLS/vcan-tool"
mkdir -p "$WORK" || { echo "FAIL: setup (cannot create $WORK)"; echo "@@DONE passed=0 failed=1"; exit 1; }

passed=0
failed=0
pass() { passed=$((passed + 1)); echo "PASS: $*"; }
fail() { failed=$((failed + 1)); echo "FAIL: $*"; }
# A case this machine cannot set up (not the node's doing): reported, and
# counted neither as a pass nor as a failure (run.sh prints how many).
notrun() { echo "NOT RUN: $*"; }
info() { echo "INFO: $*"; }

# Seconds since boot with hundredths, for the durations printed.
uptime_cs() { read -r up _ < /proc/uptime; echo "$up" | tr -d '.'; }
elapsed() { t=$(( $(uptime_cs) - $1 )); printf '%d.%02ds' $((t / 100)) $((t % 100)); }

# wait_for_line FILE PATTERN TENTHS: wait until FILE has a line matching
# PATTERN (grep -E), up to TENTHS tenths of a second.
wait_for_line() {
    n=0
    while [ "$n" -lt "$3" ]; do
        grep -Eq "$2" "$1" 2>/dev/null && return 0
        sleep 0.1
        n=$((n + 1))
    done
    return 1
}

# stop_bg PID: end a background helper we started, and reap it.
stop_bg() {
    kill "$1" 2>/dev/null
    wait "$1" 2>/dev/null
}

# field NAME LINE: the value of NAME=value in LINE.
field() { echo "$2" | tr ' ' '\n' | sed -n "s/^$1=//p" | head -n 1; }

# The controller and the clients that measure it run SCHED_FIFO, as a 1 kHz
# control loop on Linux would; load generators run at normal priority.
# They also share one CPU (the last): in an emulator a vCPU can stall for a
# while, and a stall of the controller's CPU alone would let its client run
# ahead of it, which says nothing about the controller.  Load generators run
# on that same CPU at normal priority (LOADPIN): they take every cycle the
# controller and its client leave, and a busy vCPU of their own would only
# compete with the controller's vCPU for the host's cores.
# The controller (RT_FW) runs above its clients (RT), so its ticks come on
# time and a client that falls behind is the one that waits.  (With the
# clients above it, this VM showed ParamGet frames counted as overrun by
# the firmware's frame limit: kept the other way round.)
# One test is the exception (RT_APART, the clients' priority on the first
# CPU): fw-watchdog has the node report every tick, 14 frames a 1 ms tick,
# which in the VM takes 70 % of a vCPU (87 % with ASan); on a shared vCPU its
# client then starved, and so did the kernel's delivery of its Commands
# (they reached the node more than the watchdog late; see README.md).
RT=""
RT_FW=""
RT_APART=""
if command -v chrt > /dev/null 2>&1 && chrt -f 50 true 2>/dev/null; then
    RT="chrt -f 40"
    RT_FW="chrt -f 50"
    RT_APART="chrt -f 40"
fi
NCPU=$(grep -c ^processor /proc/cpuinfo)
LOADPIN=""
if [ "$NCPU" -ge 2 ] && command -v taskset > /dev/null 2>&1 && taskset -c 0 true 2>/dev/null; then
    RT="taskset -c $((NCPU - 1)) $RT"
    RT_FW="taskset -c $((NCPU - 1)) $RT_FW"
    RT_APART="taskset -c 0 $RT_APART"
    LOADPIN="taskset -c $((NCPU - 1))"
fi

# --- firmware-independent tests ---------------------------------------------

# The bare raw-socket echo: a second process answers each probe.  Paced at
# 1 kHz for 2 s, like the firmware load test, so the two latencies compare.
ECHO_MEDIAN=""
test_raw_echo_latency() {
    name=raw-echo-latency
    t0=$(uptime_cs)
    $RT_FW "$VT" echo --iface "$IFACE" --rx 7E0 --tx 7E1 > "$WORK/echo.out" 2>&1 &
    epid=$!
    if ! wait_for_line "$WORK/echo.out" '^echo: ready' 50; then
        fail "$name (the echo responder did not start: $(head -c 300 "$WORK/echo.out"))"
        stop_bg "$epid"
        return
    fi
    out=$($RT "$VT" ping --iface "$IFACE" --tx 7E0 --rx 7E1 --count 2000 --period-us 1000 --timeout-ms 200 2>&1)
    rc=$?
    stop_bg "$epid"
    line=$(echo "$out" | grep '^ping:')
    ECHO_MEDIAN=$(field median_us "$line")
    ECHO_P99=$(field p99_us "$line")
    ECHO_MAX=$(field max_us "$line")
    if [ $rc -eq 0 ] && [ -n "$ECHO_MEDIAN" ]; then
        pass "$name (1 kHz x 2000: $line; $(elapsed "$t0"))"
    else
        ECHO_MEDIAN=""
        fail "$name (rc=$rc: $out)"
    fi
}

# candump_ready FILE CANSEND_FRAME: send a marker frame every 0.2 s until the
# candump writing FILE has printed it (candump is listening), up to 5 s.
candump_ready() {
    n=0
    while [ $n -lt 25 ]; do
        cansend "$IFACE" "$2" || return 1
        sleep 0.2
        [ -s "$1" ] && return 0
        n=$((n + 1))
    done
    return 1
}

# can-utils as independent clients: candump sees exactly what cansend sent,
# and nothing that its filter excludes.
test_cansend_candump() {
    name=cansend-candump
    t0=$(uptime_cs)
    : > "$WORK/candump.out"
    candump -L -T 2000 "$IFACE,123:7FF" > "$WORK/candump.out" 2> "$WORK/candump.err" &
    cpid=$!
    if ! candump_ready "$WORK/candump.out" 123#FF; then
        stop_bg "$cpid"
        fail "$name (candump printed nothing of the marker frames in 5 s: $(head -c 200 "$WORK/candump.err"))"
        return
    fi
    ok=1
    for fr in 123#DEADBEEF 124#0102 123#R 123#0011223344556677; do
        cansend "$IFACE" "$fr" || { ok=0; fail "$name (cansend $fr failed)"; }
    done
    # candump ends 2 s after the last frame it received (-T 2000).
    wait "$cpid"
    crc=$?
    [ $ok -eq 1 ] || return
    # What came after the markers (123#FF, sent until candump showed one).
    got=$(awk '{print $3}' "$WORK/candump.out" | grep -v '^123#FF$' | tr '\n' ' ')
    want="123#DEADBEEF 123#R 123#0011223344556677 "
    if [ $crc -eq 0 ] && [ "$got" = "$want" ]; then
        pass "$name (3 frames through the filter, 1 filtered out; $(elapsed "$t0"))"
    else
        fail "$name (candump rc=$crc, got '$got', want '$want'; $(head -c 200 "$WORK/candump.err"))"
    fi
}

# 100,000 frames between two raw sockets, none lost, in order, intact.
test_raw_100k() {
    name=raw-100k-frames
    t0=$(uptime_cs)
    out=$("$VT" blast --iface "$IFACE" --id 7E2 --count 100000 --sender-cpu $((NCPU - 1)) 2>&1)
    rc=$?
    if [ $rc -eq 0 ]; then
        pass "$name ($(echo "$out" | tr '\n' ' '); $(elapsed "$t0"))"
    else
        fail "$name (rc=$rc: $(echo "$out" | tr '\n' ' '))"
    fi
}

# --- run ----------------------------------------------------------------------
info "suite on $IFACE ($(uname -r), $(grep -c ^processor /proc/cpuinfo) cpus, responders: ${RT_FW:-normal priority (no chrt)}; clients: ${RT:-normal priority}; the watchdog test's client: ${RT_APART:-normal priority})"
test_raw_echo_latency
test_cansend_candump
test_raw_100k

if [ -n "$SPARKY_FW" ]; then
    . "$(dirname "$0")/suite-fw.sh"
fi

echo "@@DONE passed=$passed failed=$failed"
[ "$failed" -eq 0 ]
