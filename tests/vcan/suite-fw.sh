# suite-fw.sh - the firmware tests of the vcan suite, sourced by suite.sh
# (POSIX sh) when SPARKY_FW names the firmware's Linux port.  Uses pass/fail/
# info/field/stop_bg/wait_for_line/elapsed from suite.sh.
#
# The firmware runs as node $NODE at $FW_RATE Hz; fw-client (tests/vcan/
# fw_client.c) drives it through the DBC's generated packing code, and
# can-utils talk to it as clients this project did not write.
NODE=1
FW_RATE=${FW_RATE:-1000}
FC="$TOOLS/fw-client"
FW_LOG="$WORK/sparky-fw.log"
# The stated bound of the flood test: every Command answered within this.
FLOOD_BOUND_MS=${FLOOD_BOUND_MS:-50}
FW_PID=""

# fw-client at the clients' priority and CPU (FC_RT; RT unless a test says).
FC_RT=$RT
fc() { $FC_RT "$FC" "$@" --iface "$IFACE" --node "$NODE"; }

# run_fc NAME SCENARIO ARGS...: one fw-client scenario as one named test.
run_fc() {
    name=$1
    shift
    t0=$(uptime_cs)
    out=$(fc "$@" 2>&1)
    rc=$?
    if [ $rc -eq 0 ]; then
        pass "$name ($(echo "$out" | sed 's/^fw-client [a-z]*: //' | tr '\n' ';' | sed 's/;$//'); $(elapsed "$t0"))"
    else
        fail "$name (rc=$rc: $(echo "$out" | tr '\n' ';'))"
    fi
    LAST_OUT=$out
    return $rc
}

# run_fc_stream NAME ARGS...: a scenario that can tell a run the machine
# starved (exit 3: stream, when the client could not keep the rate and
# nothing else went wrong; stream and watchdog, when the client could not
# send for most of the watchdog); such a run is reported and tried again, up
# to 3 runs in all.
run_fc_stream() {
    rname=$1
    shift
    try=1
    while :; do
        t0=$(uptime_cs)
        out=$(fc "$@" 2>&1)
        rc=$?
        [ $rc -eq 3 ] && [ $try -lt 3 ] || break
        info "$rname: run $try starved by the machine, trying again: $(echo "$out" | sed 's/^fw-client [a-z]*: //' | tr '\n' ';')"
        try=$((try + 1))
    done
    LAST_OUT=$out
    if [ $rc -eq 0 ]; then
        pass "$rname ($(echo "$out" | sed 's/^fw-client [a-z]*: //' | tr '\n' ';' | sed 's/;$//'); run $try; $(elapsed "$t0"))"
    elif [ $rc -eq 3 ]; then
        # Exit 3 says nothing else went wrong: the test's precondition (a
        # client keeping its rate) never held on this machine.
        notrun "$rname: the machine starved the client in all $try runs, so the test's precondition did not hold (nothing lost, rejected or late): $(echo "$out" | sed 's/^fw-client [a-z]*: //' | tr '\n' ';')"
    else
        fail "$rname (rc=$rc, run $try: $(echo "$out" | tr '\n' ';'))"
    fi
    return $rc
}

fw_alive() { [ -n "$FW_PID" ] && kill -0 "$FW_PID" 2>/dev/null; }

start_fw() {
    name=${1:-fw-start}
    t0=$(uptime_cs)
    $RT_FW "$SPARKY_FW" --iface "$IFACE" --node "$NODE" --rate "$FW_RATE" > "$FW_LOG" 2>&1 &
    FW_PID=$!
    n=0
    while [ $n -lt 50 ]; do
        if ! fw_alive; then
            fail "$name (sparky-fw exited at once: $(tr '\n' ';' < "$FW_LOG" | head -c 400))"
            FW_PID=""
            return 1
        fi
        if fc version > /dev/null 2>&1; then
            pass "$name (sparky-fw --iface $IFACE --node $NODE --rate $FW_RATE answers VersionGet; $(elapsed "$t0"))"
            return 0
        fi
        n=$((n + 1))
        sleep 0.1
    done
    fail "$name (sparky-fw does not answer within 5 s: $(tr '\n' ';' < "$FW_LOG" | head -c 400))"
    return 1
}

# can-utils as clients: cansend's queries reach the firmware and candump
# sees the answers.
test_cansend_answered() {
    name=cansend-firmware-answers
    t0=$(uptime_cs)
    ok=1
    why=""
    # VersionGet (id 0x28 for node 1) -> Version (0x29).  cansend repeats the
    # query until the candump started for the answer has printed one (it may
    # not be listening yet when the first answer goes by).
    : > "$WORK/cs-ver.out"
    candump -L -n 1 -T 6000 "$IFACE,029:7FF" > "$WORK/cs-ver.out" 2>&1 &
    c1=$!
    candump_ready "$WORK/cs-ver.out" 028#5A00000000000000 || { ok=0; why="$why cansend VersionGet got no answer in 5 s;"; }
    stop_bg "$c1"
    ver=$(awk '{print $3}' "$WORK/cs-ver.out")
    case "$ver" in
    029#????????????????) ;;
    *) ok=0; why="$why no Version answer to cansend's VersionGet (got '$ver');" ;;
    esac
    # ParamGet telemetry_hz (id 35 = 0x23, token 0x77) -> ParamReply (0x27): id, token, status ok.
    : > "$WORK/cs-par.out"
    candump -L -n 1 -T 6000 "$IFACE,027:7FF" > "$WORK/cs-par.out" 2>&1 &
    c2=$!
    candump_ready "$WORK/cs-par.out" 026#2377000000000000 || { ok=0; why="$why cansend ParamGet got no answer in 5 s;"; }
    stop_bg "$c2"
    par=$(awk '{print $3}' "$WORK/cs-par.out")
    case "$par" in
    027#237700*) ;;
    *) ok=0; why="$why no ok ParamReply to cansend's ParamGet (got '$par');" ;;
    esac
    # An idle Command with Seq 0xA5 (accepted in IDLE): the next Heartbeat (0x22) echoes it.
    fc idle > /dev/null 2>&1
    sleep 0.3 # past watchdog_s: a new session, so any Seq is accepted
    cansend "$IFACE" 023#00A5000000000000 || { ok=0; why="$why cansend Command failed;"; }
    candump -L -n 2 -T 3000 "$IFACE,022:7FF" > "$WORK/cs-hb.out" 2>&1
    hb=$(awk 'END {print $3}' "$WORK/cs-hb.out")
    case "$hb" in
    022#????A5*) ;;
    *) ok=0; why="$why Heartbeat does not echo cansend's Command Seq A5 (got '$hb');" ;;
    esac
    if [ $ok -eq 1 ]; then
        pass "$name (VersionGet -> $ver; ParamGet -> $par; Command Seq A5 -> Heartbeat $hb; $(elapsed "$t0"))"
    else
        fail "$name ($why)"
    fi
}

# The DBC's VERSION line ("sparky-can 1.2") gives the protocol version.
dbc_protocol() {
    sed -n 's/^VERSION "[^0-9]*\([0-9][0-9]*\.[0-9][0-9]*\)".*/\1/p' "$DBC_FILE" 2>/dev/null | head -n 1
}

test_basic_with_capture() {
    # Everything on the bus during these tests goes to the host, which decodes
    # it with cantools and the DBC (test candump-cantools-decode in run.sh).
    candump -L "$IFACE" > "$WORK/capture.log" 2> "$WORK/capture.err" &
    cap=$!
    sleep 0.3
    proto=$(dbc_protocol)
    if [ -n "$proto" ]; then
        run_fc fw-version version --expect-protocol "$proto"
    else
        fail "fw-version (cannot read the protocol version from sparky.dbc)"
    fi
    run_fc fw-heartbeat-seq heartbeat --duration-ms 1500
    run_fc fw-param-set-get param
    run_fc fw-command-telemetry-roundtrip roundtrip --count 20
    test_cansend_answered
    sleep 0.2
    stop_bg "$cap"
    lines=$(grep -c '#' "$WORK/capture.log")
    info "candump -L captured $lines frames during the basic tests (sent to the host for decoding)"
    # Every line, in order; busybox sed prefixes them for run.sh.
    sed 's/^/@@C candump /' "$WORK/capture.log"
}

test_load() {
    name=fw-load-1khz-10s
    if run_fc_stream "$name" stream --rate-hz 1000 --duration-ms 10000 --bound-ms 1000; then
        line=$(echo "$LAST_OUT" | grep '^fw-client stream:')
        med=$(field median_us "$line")
        p99=$(field p99_us "$line")
        max=$(field max_us "$line")
        if [ -n "$ECHO_MEDIAN" ]; then
            ratio=$(awk -v a="$med" -v b="$ECHO_MEDIAN" -v c="$p99" -v d="$ECHO_P99" -v e="$max" -v f="$ECHO_MAX" \
                'BEGIN { printf "median %.2f, p99 %.2f, max %.2f", a / b, c / d, e / f }')
            info "latency at 1 kHz, Command -> TelemetryTorque through sparky-fw (which answers at the end of its next 1 ms tick) vs a bare raw-socket echo, both measured in this run: firmware median ${med} us, p99 ${p99} us, max ${max} us; echo median ${ECHO_MEDIAN} us, p99 ${ECHO_P99} us, max ${ECHO_MAX} us; firmware/echo ratio: $ratio"
        else
            fail "fw-latency-ratio (no bare echo latency from raw-echo-latency to compare with)"
        fi
    fi
}

# The flood must be at least what a saturated 1 Mbit/s bus carries: a
# classic frame with 8 data bytes is 111 to ~135 bits, so 7400 to 9000
# frames/s.  (vcan has no bit rate: cangen -g 0 goes as fast as the CPU.)
FLOOD_MIN_FPS=${FLOOD_MIN_FPS:-7000}
test_flood() {
    name=fw-cangen-flood-1khz
    t0=$(uptime_cs)
    # cangen at full rate (-g 0, no gap; polling on ENOBUFS) on the Command
    # id of another node (0x143: node 10), random data.  It runs at normal
    # priority on the controller's CPU, below the controller and its client
    # (see LOADPIN in suite.sh).
    $LOADPIN cangen "$IFACE" -g 0 -p 10 -I 143 -L 8 -D r > "$WORK/cangen.err" 2>&1 &
    g1=$!
    sleep 0.3
    try=1
    best_fps=0
    while :; do
        # The bus's own frame count (every frame on a vcan is one tx packet),
        # less the stream's own frames (~3000 Commands, ~3000 replies, ~1700
        # periodic, ~300 of set-up), over the stream's time.
        tx0=$(cat "/sys/class/net/$IFACE/statistics/tx_packets")
        ta=$(uptime_cs)
        out=$(fc stream --rate-hz 1000 --duration-ms 3000 --bound-ms "$FLOOD_BOUND_MS" 2>&1)
        rc=$?
        tb=$(uptime_cs)
        tx1=$(cat "/sys/class/net/$IFACE/statistics/tx_packets")
        flood=$(( tx1 - tx0 - 8000 ))
        fps=$(( flood * 100 / (tb - ta + 1) ))
        [ "$fps" -gt "$best_fps" ] && best_fps=$fps
        starved=0
        [ $rc -eq 3 ] && starved=1
        [ $rc -eq 0 ] && [ "$fps" -lt "$FLOOD_MIN_FPS" ] && starved=1
        [ $starved -eq 1 ] && [ $try -lt 3 ] || break
        info "$name: run $try starved by the machine (flood ${fps} frames/s), trying again: $(echo "$out" | sed 's/^fw-client [a-z]*: //' | tr '\n' ';')"
        try=$((try + 1))
    done
    kill "$g1" 2>/dev/null
    wait "$g1" 2>/dev/null
    if [ $rc -eq 0 ] && [ "$fps" -ge "$FLOOD_MIN_FPS" ]; then
        pass "$name (cangen at full rate: about ${flood} unrelated frames, ${fps} frames/s (at least ${FLOOD_MIN_FPS}, a saturated 1 Mbit/s bus); $((tx1 - tx0)) frames on the bus in all; no Command lost, each answered within the stated bound of ${FLOOD_BOUND_MS} ms: $(echo "$out" | sed 's/^fw-client [a-z]*: //' | tr '\n' ' '); run $try; $(elapsed "$t0"))"
    elif [ $rc -eq 0 ]; then
        # The node kept every promise under the flood this machine could
        # make; the saturated-bus case itself could not be set up here.
        pass "$name at the flood this machine gave (about ${flood} unrelated frames, ${fps} frames/s): no Command lost, each answered within the stated bound of ${FLOOD_BOUND_MS} ms: $(echo "$out" | sed 's/^fw-client [a-z]*: //' | tr '\n' ' '); run $try; $(elapsed "$t0"))"
        notrun "$name at a saturated bus (${FLOOD_MIN_FPS} frames/s or more): in $try runs cangen reached at most ${best_fps} frames/s; cangen did not get the CPU for a full-rate flood (the machine: the node lost and delayed nothing)"
    elif [ $rc -eq 3 ]; then
        notrun "$name: the machine starved the stream's client in all $try runs (flood at most ${best_fps} frames/s), so the test's precondition did not hold (nothing lost, rejected or late): $(echo "$out" | sed 's/^fw-client [a-z]*: //' | tr '\n' ';')"
    else
        fail "$name (bound ${FLOOD_BOUND_MS} ms, flood ${fps} frames/s; rc=$rc, run $try: $(echo "$out" | tr '\n' ';'))"
    fi
}

test_iface_down_up() {
    name=fw-iface-down-up
    t0=$(uptime_cs)
    before=$(wc -l < "$FW_LOG")
    ip link set "$IFACE" down || { fail "$name (cannot take $IFACE down)"; return; }
    sleep 1
    alive_down=no
    fw_alive && alive_down=yes
    ip link set "$IFACE" up || { fail "$name (cannot bring $IFACE up)"; return; }
    msg=$(tail -n +$((before + 1)) "$FW_LOG" | head -n 3 | tr '\n' ';')
    out=$(fc recover --timeout-ms 5000 2>&1)
    rc=$?
    if [ "$alive_down" = yes ] && fw_alive && [ $rc -eq 0 ] && [ -n "$msg" ]; then
        pass "$name (sparky-fw said: '$msg'; $(echo "$out" | sed 's/^fw-client [a-z]*: //' | tr '\n' ' '); $(elapsed "$t0"))"
    else
        fail "$name (alive while down: $alive_down; alive after: $(fw_alive && echo yes || echo no); message: '${msg:-none}'; recover rc=$rc: $(echo "$out" | tr '\n' ';'))"
    fi
}

# restart_fw: a fresh node (its Rejects counters saturate at 255 and count
# since boot) for the fault tests; the old one must exit cleanly.
restart_fw() {
    name=fw-restart
    if ! fw_alive; then
        fail "$name (sparky-fw died before the fault tests: $(tail -n 5 "$FW_LOG" | tr '\n' ';'))"
        cat "$FW_LOG" >> "$WORK/sparky-fw.log.1"
        start_fw fw-start-again
        return
    fi
    kill -TERM "$FW_PID"
    wait "$FW_PID"
    rc=$?
    FW_PID=""
    cat "$FW_LOG" >> "$WORK/sparky-fw.log.1"
    if [ $rc -ne 0 ]; then
        fail "$name (sparky-fw exit status $rc on SIGTERM: $(tail -n 3 "$FW_LOG" | tr '\n' ';'))"
    else
        pass "$name (exit status 0 on SIGTERM; started again for the fault tests, counters from zero)"
    fi
    start_fw fw-start-again
}

stop_fw() {
    name=fw-clean-exit
    if ! fw_alive; then
        fail "$name (sparky-fw died during the tests: $(tail -n 5 "$FW_LOG" | tr '\n' ';'))"
        return
    fi
    kill -TERM "$FW_PID"
    n=0
    while fw_alive && [ $n -lt 30 ]; do sleep 0.1; n=$((n + 1)); done
    if fw_alive; then
        kill -KILL "$FW_PID" 2>/dev/null
        wait "$FW_PID" 2>/dev/null
        fail "$name (sparky-fw ignored SIGTERM for 3 s)"
        return
    fi
    wait "$FW_PID"
    rc=$?
    touch "$WORK/sparky-fw.log.1"
    if grep -q -E 'ERROR: (Address|Undefined|Leak)Sanitizer|runtime error:' "$FW_LOG" "$WORK/sparky-fw.log.1"; then
        fail "$name (sanitizer report in the firmware's log: $(grep -h -m 3 -E 'Sanitizer|runtime error' "$FW_LOG" "$WORK/sparky-fw.log.1" | tr '\n' ';'))"
    elif [ $rc -eq 0 ] || [ $rc -eq 143 ]; then
        pass "$name (alive through every test, exit status $rc on SIGTERM, no sanitizer report)"
    else
        fail "$name (exit status $rc on SIGTERM: $(tail -n 3 "$FW_LOG" | tr '\n' ';'))"
    fi
    FW_PID=""
}

# ask FILTER FRAME: send FRAME (cansend) until candump has seen one frame
# with id FILTER; prints that frame as ID#DATA ("" when none came).
ask() {
    : > "$WORK/ask.out"
    candump -L -n 1 -T 6000 "$IFACE,$1:7FF" > "$WORK/ask.out" 2>&1 &
    apid=$!
    candump_ready "$WORK/ask.out" "$2" || true
    stop_bg "$apid"
    awk '{print $3}' "$WORK/ask.out"
}

# boot_reply ID ARGS...: start sparky-fw ARGS in the background (pid in
# SP_PID: call it in this shell, not in $(...)) and put the ParamStoreReply
# (ID) it sends at boot in BOOT_REPLY.
boot_reply() {
    id=$1
    shift
    : > "$WORK/boot.out"
    candump -L -n 1 -T 5000 "$IFACE,$id:7FF" > "$WORK/boot.out" 2>&1 &
    bpid=$!
    sleep 0.5
    "$SPARKY_FW" --iface "$IFACE" --quiet "$@" > "$WORK/fw-saved.log" 2>&1 &
    SP_PID=$!
    wait "$bpid" 2>/dev/null
    BOOT_REPLY=$(awk '{print $3}' "$WORK/boot.out")
}

stop_sp() { [ -n "$SP_PID" ] && kill -TERM "$SP_PID" 2>/dev/null && wait "$SP_PID" 2>/dev/null; SP_PID=""; }

# Saved parameters on the bus (docs/protocol.md, Saved parameters): a node
# with --param-file saves T_max and boot_node_id (ParamSave), comes back
# after a restart on the saved node id with the saved T_max, erases
# (ParamErase) and boots on the defaults again.  A second sparky-fw, on
# node 3 then 9, beside the one under test (node 1).
test_saved_params() {
    name=fw-saved-params
    t0=$(uptime_cs)
    pf="$WORK/params.bin"
    rm -f "$pf"
    ok=1
    why=""
    boot_reply 079 --node 3 --param-file "$pf"
    r=$BOOT_REPLY
    case "$r" in 079#000205*) ;; *) ok=0; why="$why boot on an empty file: '$r' (want Op 2, Status 5 defaults);" ;; esac
    r=$(ask 067 065#0D0100000000A041) # ParamSet T_max = 20
    [ "$r" = "067#0D0100000000A041" ] || { ok=0; why="$why ParamSet T_max: '$r';"; }
    r=$(ask 067 065#2802000000001041) # ParamSet boot_node_id = 9
    [ "$r" = "067#2802000000001041" ] || { ok=0; why="$why ParamSet boot_node_id: '$r';"; }
    r=$(ask 079 077#2A00000000000000) # ParamSave
    case "$r" in 079#2A0000*) ;; *) ok=0; why="$why ParamSave: '$r' (want Token 2A, Op 0, Status 0);" ;; esac
    stop_sp
    boot_reply 139 --param-file "$pf"
    r=$BOOT_REPLY
    case "$r" in 139#000200*) ;; *) ok=0; why="$why restart without --node: '$r' (want node 9, Op 2, Status 0);" ;; esac
    r=$(ask 127 126#0D05000000000000) # ParamGet T_max on node 9
    [ "$r" = "127#0D0500000000A041" ] || { ok=0; why="$why ParamGet T_max after the restart: '$r' (want 20);" ;}
    r=$(ask 139 138#2B00000000000000) # ParamErase
    case "$r" in 139#2B010000*) ;; *) ok=0; why="$why ParamErase: '$r' (want Op 1, Status 0, 0 copies);" ;; esac
    stop_sp
    boot_reply 079 --node 3 --param-file "$pf"
    r=$BOOT_REPLY
    case "$r" in 079#000205*) ;; *) ok=0; why="$why boot after the erase: '$r' (want Status 5 defaults);" ;; esac
    r=$(ask 067 066#0D06000000000000) # ParamGet T_max: the default again
    case "$r" in 067#0D060000*) [ "$r" != "067#0D0600000000A041" ] || { ok=0; why="$why T_max still 20 after the erase;"; } ;;
    *) ok=0; why="$why ParamGet after the erase: '$r';" ;; esac
    stop_sp
    if [ $ok -eq 1 ]; then
        pass "$name (save, restart on the saved node 9 with T_max 20, erase, defaults again; $(elapsed "$t0"))"
    else
        fail "$name ($why sparky-fw: $(tr '\n' ';' < "$WORK/fw-saved.log" | head -c 300))"
    fi
}

# A plant's sensor frames (SensorImu, SensorWheel) every tick, DriveTorque
# back every tick, and the stale fault when they stop (fw-client sensors), on
# a second sparky-fw (node 2) ticking at SENSOR_RATE.  The stale bound is 3
# ticks: 3 ms at 1 kHz, shorter than the stalls an emulated VM gives its
# clients (tests/vcan/README.md, Sensors on the bus); at 50 Hz it is 60 ms.
SENSOR_RATE=${SENSOR_RATE:-50}
test_sensors() {
    t0=$(uptime_cs)
    "$SPARKY_FW" --iface "$IFACE" --node 2 --rate "$SENSOR_RATE" --quiet > "$WORK/fw-sensors.log" 2>&1 &
    SP_PID=$!
    n=0
    until "$FC" version --iface "$IFACE" --node 2 > /dev/null 2>&1 || [ $n -ge 50 ]; do
        n=$((n + 1))
        sleep 0.1
    done
    node_was=$NODE
    NODE=2
    run_fc_stream fw-sensors-drive-stale sensors --rate-hz "$SENSOR_RATE" --duration-ms 2000
    NODE=$node_was
    stop_sp
    info "fw-sensors-drive-stale: node 2 at $SENSOR_RATE Hz ($(elapsed "$t0")); its log: $(tr '\n' ';' < "$WORK/fw-sensors.log" | head -c 300)"
}

if [ ! -x "$FC" ]; then
    fail "fw-tests ($FC is missing: the harness's firmware client was not built)"
elif start_fw; then
    test_basic_with_capture
    test_load
    test_flood
    restart_fw
    FC_RT=$RT_APART
    run_fc_stream fw-watchdog watchdog
    FC_RT=$RT
    run_fc fw-bad-frames badframes --hold-pid "$FW_PID"
    test_iface_down_up
    test_saved_params
    test_sensors
    if [ -n "$SPARKY_DYN" ]; then
        . "$(dirname "$0")/suite-dyn.sh"
    fi
    if [ -n "${SPARKY_PY:-}" ]; then
        . "$(dirname "$0")/suite-py.sh"
    fi
    stop_fw
    info "sparky-fw log: $(head -n 5 "$FW_LOG" | tr '\n' ';')"
    # The closed loop on the bus, with node 1 stopped (its 1 kHz ticks
    # would share the controller's CPU).
    if [ -n "$SPARKY_DYN" ]; then
        . "$(dirname "$0")/suite-plant.sh"
    fi
fi
