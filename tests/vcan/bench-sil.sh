#!/bin/sh
# bench-sil.sh - the measurements of `make bench-sil` (bench/sil_bench.sh),
# on a vcan bus: in the vcan harness's VM (it runs as that VM's suite, with
# the harness's /init, kernel and priorities) or on a host whose kernel has
# vcan.  POSIX sh.  A benchmark, not a test: it says what it measured; a
# measurement that could not be made is a FAIL line.
#
# One run, in this order, each on the bus alone:
#   1. timer wake-up at 1 kHz (sil-bench wakeup), the controller's priority;
#   2. the bare raw-socket echo at 1 kHz: vcan-tool ping against vcan-tool
#      echo (the priorities of suite.sh's raw-echo-latency), then sil-bench
#      echo against the same responder (kernel timestamps);
#   3. command-to-torque: sparky-fw node 1 at 1 kHz (--reply-on-command),
#      sil-bench command (torque Commands, one outstanding);
#   4. the closed loop at 1 kHz for BENCH_LOOP_S s of the plant's time:
#      node 4 balancing `sparky-dyn plant --rate 1000` (sensors_required 1),
#      plant-host's velocity Commands (0 m/s every 20 ms), sil-bench loop
#      watching.  When the robot falls (a sensor fault: the node cannot
#      balance blind) it is put back on its stand: a new plant run (--hold)
#      for the time still to go, the node's faults cleared, at most
#      BENCH_LOOP_SEGMENTS runs started within BENCH_LOOP_WALL_S s.  The node
#      ticks through all of it: its own counts cover the whole phase.
# Output: "INFO: bench-sil NAME: key=value ..." lines (bench/sil_report.py
# reads them), PASS/FAIL per measurement, and the last line
# "@@DONE passed=N failed=M".
#
# Environment: IFACE, TOOLS, SPARKY_FW, SPARKY_DYN, WORK (as suite.sh).
IFACE=${IFACE:-vcan0}
TOOLS=${TOOLS:?TOOLS must name the folder of vcan-tool and sil-bench}
WORK=${WORK:-/tmp/bench-sil}
SB="$TOOLS/sil-bench"
VT="$TOOLS/vcan-tool"
FC="$TOOLS/fw-client"
BENCH_WAKE_MS=${BENCH_WAKE_MS:-10000}
BENCH_ECHO_N=${BENCH_ECHO_N:-10000}
BENCH_CMD_N=${BENCH_CMD_N:-5000}
BENCH_LOOP_S=${BENCH_LOOP_S:-60}
BENCH_LOOP_SEGMENTS=${BENCH_LOOP_SEGMENTS:-20}
BENCH_LOOP_WALL_S=${BENCH_LOOP_WALL_S:-150}
LOOP_NODE=4
mkdir -p "$WORK" || { echo "FAIL: setup (cannot create $WORK)"; echo "@@DONE passed=0 failed=1"; exit 1; }

passed=0
failed=0
pass() { passed=$((passed + 1)); echo "PASS: $*"; }
fail() { failed=$((failed + 1)); echo "FAIL: $*"; }
info() { echo "INFO: $*"; }
field() { echo "$2" | tr ' ' '\n' | sed -n "s/^$1=//p" | head -n 1; }
wait_for_line() {
    n=0
    while [ "$n" -lt "$3" ]; do
        grep -Eq "$2" "$1" 2>/dev/null && return 0
        sleep 0.1
        n=$((n + 1))
    done
    return 1
}
stop_bg() {
    kill "$1" 2>/dev/null
    wait "$1" 2>/dev/null
}
loadavg() { cut -d ' ' -f 1-3 /proc/loadavg | tr ' ' ','; }

# The priorities and CPUs of suite.sh: the controller (and the echo
# responder) SCHED_FIFO 50, its clients SCHED_FIFO 40, on the last CPU; the
# plant at 50 and the host and the watcher at 40 on the first (suite-plant.sh).
RT=""
RT_FW=""
RT_APART=""
PLANT_RT=""
if command -v chrt > /dev/null 2>&1 && chrt -f 50 true 2>/dev/null; then
    RT="chrt -f 40"
    RT_FW="chrt -f 50"
    RT_APART="chrt -f 40"
    PLANT_RT="chrt -f 50"
fi
NCPU=$(grep -c ^processor /proc/cpuinfo)
if [ "$NCPU" -ge 2 ] && command -v taskset > /dev/null 2>&1 && taskset -c 0 true 2>/dev/null; then
    RT="taskset -c $((NCPU - 1)) $RT"
    RT_FW="taskset -c $((NCPU - 1)) $RT_FW"
    RT_APART="taskset -c 0 $RT_APART"
    PLANT_RT="taskset -c 0 $PLANT_RT"
fi

# run_line NAME CMD...: run a measurement; its "sil-bench"/"ping:" line
# becomes "INFO: bench-sil NAME: ..."; PASS or FAIL by its exit status.
run_line() {
    name=$1
    shift
    out=$("$@" 2>&1)
    rc=$?
    line=$(echo "$out" | grep -E '^(sil-bench [a-z]*|ping):' | tail -n 1 | sed 's/^[^:]*: //')
    info "bench-sil $name: rc=$rc $line"
    if [ $rc -eq 0 ] && [ -n "$line" ]; then
        pass "bench-sil-$name"
    else
        fail "bench-sil-$name (rc=$rc: $(echo "$out" | tr '\n' ';' | head -c 400))"
    fi
}

bench_wakeup() {
    run_line wakeup $RT_FW "$SB" wakeup --period-us 1000 --duration-ms "$BENCH_WAKE_MS"
}

bench_echo() {
    $RT_FW "$VT" echo --iface "$IFACE" --rx 7E0 --tx 7E1 > "$WORK/echo.out" 2>&1 &
    epid=$!
    if ! wait_for_line "$WORK/echo.out" '^echo: ready' 50; then
        fail "bench-sil-echo (the echo responder did not start: $(head -c 300 "$WORK/echo.out"))"
        stop_bg "$epid"
        return
    fi
    run_line echo-vcan-tool $RT "$VT" ping --iface "$IFACE" --tx 7E0 --rx 7E1 --count "$BENCH_ECHO_N" \
        --period-us 1000 --timeout-ms 200
    run_line echo-stamped $RT "$SB" echo --iface "$IFACE" --tx 7E0 --rx 7E1 --count "$BENCH_ECHO_N" \
        --period-us 1000 --timeout-ms 200
    stop_bg "$epid"
}

# fw_up NODE LOG: wait until the node answers VersionGet (5 s).
fw_up() {
    n=0
    until "$FC" version --iface "$IFACE" --node "$1" > /dev/null 2>&1; do
        n=$((n + 1))
        [ $n -lt 50 ] || return 1
        sleep 0.1
    done
}

# fw_stop PID LOG NAME: SIGTERM, and the node's own count of its ticks.
fw_stop() {
    kill -TERM "$1" 2>/dev/null
    wait "$1" 2>/dev/null
    info "bench-sil $3-node: $(grep 'stopped after' "$2" | tail -n 1 | sed 's/^sparky-fw: //; s/[(),]//g' |
        awk '{ printf "ticks=%s late_ticks=%s", $3, $5 }')"
}

bench_command() {
    $RT_FW "$SPARKY_FW" --iface "$IFACE" --node 1 --rate 1000 --reply-on-command --watchdog-s 1 \
        > "$WORK/fw-cmd.log" 2>&1 &
    fpid=$!
    if ! fw_up 1; then
        fail "bench-sil-command (node 1 does not answer: $(tr '\n' ';' < "$WORK/fw-cmd.log" | head -c 300))"
        stop_bg "$fpid"
        return
    fi
    run_line command $RT "$SB" command --iface "$IFACE" --node 1 --count "$BENCH_CMD_N" \
        --period-us 2000 --timeout-ms 500
    fw_stop "$fpid" "$WORK/fw-cmd.log" command
}

lparam() {
    "$SPARKY_DYN" can param set --timeout 5 --iface "$IFACE" --node "$LOOP_NODE" --name "$1" --value "$2" \
        > "$WORK/loop-param.out" 2>&1
}

gain() { sed -n "s/^$1 = \([^ ]*\).*/\1/p" "$WORK/loop-gains.txt"; }

# loop_node: node 4 at 1 kHz with the gains for 1 kHz; 0, or 1 (said).
loop_node() {
    if ! "$SPARKY_DYN" gains --rate-hz 1000 --r 10 -o "$WORK/loop-gains.txt" 2> "$WORK/loop-gains.err"; then
        fail "bench-sil-loop (sparky-dyn gains: $(tr '\n' ';' < "$WORK/loop-gains.err"))"
        return 1
    fi
    $RT_FW "$SPARKY_FW" --iface "$IFACE" --node "$LOOP_NODE" --rate 1000 > "$WORK/fw-loop.log" 2>&1 &
    LPID=$!
    if ! fw_up "$LOOP_NODE"; then
        fail "bench-sil-loop (node $LOOP_NODE does not answer: $(tr '\n' ';' < "$WORK/fw-loop.log" | head -c 300))"
        return 1
    fi
    for k in K_x K_v K_phi K_phi_dot; do
        lparam "$k" "$(gain "$k")" || { fail "bench-sil-loop (param set $k: $(tr '\n' ';' < "$WORK/loop-param.out"))"; return 1; }
    done
    lparam sensors_required 1 && lparam watchdog_s 0.5 ||
        { fail "bench-sil-loop (param set: $(tr '\n' ';' < "$WORK/loop-param.out"))"; return 1; }
    info "bench-sil loop-gains: $(sed -n 's/.*delay margin \([0-9.e-]*\) s.*/delay_margin_s=\1/p' "$WORK/loop-gains.txt" | head -n 1)"
}

# start_host K MS: plant-host's velocity Commands (0 m/s every 20 ms) for
# MS ms, in the background (HPID), after the node's faults are cleared.
start_host() {
    "$FC" idle --iface "$IFACE" --node "$LOOP_NODE" > /dev/null 2>&1
    sleep 0.6 # past watchdog_s: plant-host's Seq starts a new session
    $RT_APART "$TOOLS/plant-host" --iface "$IFACE" --node "$LOOP_NODE" --period-ms 20 --phase "0:$2" \
        > "$WORK/plant-host-$1.out" 2>&1 &
    HPID=$!
}

# release PPID ERR K MS: make the node active until the plant releases the
# robot: a node that faults while the robot is still on its stand (the
# plant's note "holding, ... -> fault") is cleared and asked again, up to 5
# times.  STAND_FAULTS counts them.
release() {
    STAND_FAULTS=0
    tries=0
    while [ $tries -lt 5 ] && kill -0 "$1" 2>/dev/null; do
        tries=$((tries + 1))
        before=$(grep -c 'holding, .* -> fault' "$2")
        start_host "$3" "$4"
        n=0
        while [ $n -lt 30 ] && kill -0 "$1" 2>/dev/null; do
            [ "$(grep -c 'holding, .* -> fault' "$2")" -gt "$before" ] && break
            grep -q '^sparky-dyn: plant: t = ' "$2" && return 0
            sleep 0.1
            n=$((n + 1))
        done
        [ "$(grep -c 'holding, .* -> fault' "$2")" -gt "$before" ] || return 0
        STAND_FAULTS=$((STAND_FAULTS + 1))
        stop_bg "$HPID"
        HPID=""
    done
    # Not released after 5 tries: end the plant's hold now, not at --hold.
    kill -TERM "$1" 2>/dev/null
}

# loop_segment K MS: one plant run of MS ms (held until the node is active).
loop_segment() {
    err="$WORK/plant-$1.err"
    : > "$err"
    secs=$(awk -v m="$2" 'BEGIN { printf "%.3f", m / 1000 }')
    $PLANT_RT "$SPARKY_DYN" plant --iface "$IFACE" --node "$LOOP_NODE" --rate 1000 --duration "$secs" \
        --rtol 1e-8 --atol 1e-10 --hold 30 --phi 0.01 --fall-pitch 0.3 -o "$WORK/plant-$1.csv" \
        > /dev/null 2> "$err" &
    ppid=$!
    wait_for_line "$err" "node $LOOP_NODE .* -> " 100
    HPID=""
    release "$ppid" "$err" "$1" "$2"
    wait "$ppid"
    prc=$?
    [ -n "$HPID" ] && stop_bg "$HPID"
    sum=$(grep 'plant: summary:' "$err" | sed 's/^.*summary: //')
    fault=$(sed -n "s/^sparky-dyn: plant: t = \([0-9.]*\) s: node $LOOP_NODE active -> fault.*/\1/p" "$err" | head -n 1)
    fall=$(sed -n 's/^sparky-dyn: plant: event fall: the robot fell at t = \([0-9.]*\) s.*/\1/p' "$err")
    info "bench-sil loop-segment: segment=$1 asked_ms=$2 plant_rc=$prc stand_faults=$STAND_FAULTS fault_t=${fault:-none} fall_t=${fall:-none} ${sum:-no_summary=1}"
    SEG_TICKS=$(field ticks "$sum")
}

bench_loop() {
    if ! loop_node; then
        [ -n "${LPID:-}" ] && stop_bg "$LPID"
        return
    fi
    $RT_APART "$SB" loop --iface "$IFACE" --node "$LOOP_NODE" \
        --duration-ms $(( (BENCH_LOOP_WALL_S + 120) * 1000 )) > "$WORK/loop.out" 2>&1 &
    wpid=$!
    left=$((BENCH_LOOP_S * 1000))
    seg=0
    t0=$(cut -d ' ' -f 1 /proc/uptime)
    wall_s() { awk -v a="$t0" -v b="$(cut -d ' ' -f 1 /proc/uptime)" 'BEGIN { printf "%.1f", b - a }'; }
    while [ "$left" -ge 500 ] && [ "$seg" -lt "$BENCH_LOOP_SEGMENTS" ] &&
        awk -v w="$(wall_s)" -v m="$BENCH_LOOP_WALL_S" 'BEGIN { exit !(w + 0 < m + 0) }'; do
        seg=$((seg + 1))
        SEG_TICKS=""
        loop_segment "$seg" "$left"
        left=$((left - ${SEG_TICKS:-0}))
    done
    wall=$(wall_s)
    stop_bg "$wpid"
    info "bench-sil loop-watch: $(grep '^sil-bench loop:' "$WORK/loop.out" | sed 's/^[^:]*: //')"
    info "bench-sil loop-total: segments=$seg plant_ms_left=$left wall_s=$wall"
    fw_stop "$LPID" "$WORK/fw-loop.log" loop
    if grep -q '^sil-bench loop:' "$WORK/loop.out"; then
        pass "bench-sil-loop ($seg plant run(s), $((BENCH_LOOP_S * 1000 - left)) ms of plant time in ${wall} s)"
    else
        fail "bench-sil-loop (the watcher said nothing: $(tr '\n' ';' < "$WORK/loop.out" | head -c 300))"
    fi
}

info "bench-sil vm: kernel=$(uname -r) cpus=$NCPU loadavg_start=$(loadavg) controller=${RT_FW:-normal} clients=${RT:-normal} plant=${PLANT_RT:-normal}"
bench_wakeup
bench_echo
if [ -n "${SPARKY_FW:-}" ]; then
    bench_command
    if [ -n "${SPARKY_DYN:-}" ]; then
        bench_loop
    else
        fail "bench-sil-loop (SPARKY_DYN is not set)"
    fi
else
    fail "bench-sil-command (SPARKY_FW is not set)"
fi
info "bench-sil vm-end: loadavg_end=$(loadavg)"
echo "@@DONE passed=$passed failed=$failed"
[ "$failed" -eq 0 ]
