# suite-plant.sh - closed loop on the bus: sparky-fw balances the full model
# that `sparky-dyn plant` runs in real time (tests/vcan/README.md, Closed
# loop on the bus).  Sourced by suite-fw.sh (POSIX sh) when SPARKY_DYN is
# set, after node 1 has stopped.  Uses pass/fail/notrun/info/field/
# wait_for_line/elapsed from suite.sh, RT_FW, RT_APART.
#
# One run: node PLANT_NODE (sparky-fw at PLANT_RATE Hz, sensors_required 1,
# the gains of `sparky-dyn gains --rate-hz PLANT_RATE` loaded with `can
# param set`) and the plant on the controller's CPU at its priority; the
# host (plant-host: velocity Commands every 20 ms) beside the plant.  The
# plant holds the robot at rest leaning PLANT_PHI0 (--hold: on a stand)
# until the node goes active, at the host's first Command; released, it
# falls in well under a second unless the node balances it.  The host asks
# 0 m/s for 10.5 s, drives at PLANT_DRIVE_MPS for 2 s, then stops; the
# watchdog's balanced stop runs for PLANT_HOLD_S; then `can estop`.  Three
# tests read the run: the plant's notes of the node's state changes, its
# summary and its CSV.
# The rate: at 1 kHz the node's stale bound (3 ticks, 3 ms) is shorter than
# the stalls this emulated VM gives its processes (tens of ms on a busy
# machine), and so is 100 Hz's; at 50 Hz it is 60 ms.  The gains are
# designed for that loop: torque weight PLANT_GAINS_R, whose delay margin
# covers the bus's one-tick delay and a stall of two more ticks
# (README.md, Closed loop on the bus).
PLANT_NODE=4
PLANT_RATE=${PLANT_RATE:-50}
PLANT_GAINS_R=${PLANT_GAINS_R:-10}
# The pitch band and drift of standing, the speed of "stopped".
PLANT_BAND_RAD=${PLANT_BAND_RAD:-0.02}
PLANT_DRIFT_M=${PLANT_DRIFT_M:-0.05}
PLANT_STOP_MPS=${PLANT_STOP_MPS:-0.02}
# The balanced stop decelerates on the ramp ctrl_accel_max: the robot
# leans back to brake, so its band is wider, well short of the fall.
PLANT_STOP_BAND_RAD=${PLANT_STOP_BAND_RAD:-0.15}
PLANT_DRIVE_MPS=0.3
PLANT_PHI0=0.01
# The fall: beyond 0.3 rad, short of the lean (0.51 rad) at which the
# hand (in the source's pose, the full model's start) would reach the
# floor and the full model end.
PLANT_FALL_RAD=0.3
PLANT_WATCHDOG_S=0.5
PLANT_HOLD_S=4
PLANT_DURATION_S=40
PDYN=$SPARKY_DYN
# The plant on the first CPU at the controller's priority, beside the host
# (which sleeps between its Commands): the board and the node are two
# machines, and on one vCPU the plant's integration delayed the node's ticks.
PLANT_RT=$(echo "$RT_APART" | sed 's/chrt -f 40/chrt -f 50/')
# Tolerances the plant's integration keeps pace with in the VM.
PLANT_TOL=${PLANT_TOL:---rtol 1e-8 --atol 1e-10}

plant_param() {
    "$PDYN" can param set --timeout 5 --iface "$IFACE" --node "$PLANT_NODE" --name "$1" --value "$2" > "$WORK/plant-param.out" 2>&1
}

# gains_key KEY: the value of KEY in the gains file.
gains_key() { sed -n "s/^$1 = \([^ ]*\).*/\1/p" "$WORK/${PLANT_GAINS_FILE:-plant-gains.txt}"; }

# plant_node [ARGS]: start the node (ARGS: more of its options) and load
# its closed loop.  0, or 1 with PR_WHY.
plant_node() {
    $RT_FW "$SPARKY_FW" --iface "$IFACE" --node "$PLANT_NODE" --rate "$PLANT_RATE" "$@" > "$WORK/fw-plant.log" 2>&1 &
    PN_PID=$!
    n=0
    until "$FC" version --iface "$IFACE" --node "$PLANT_NODE" > /dev/null 2>&1; do
        n=$((n + 1))
        [ $n -lt 50 ] || { PR_WHY="node $PLANT_NODE does not answer: $(tr '\n' ';' < "$WORK/fw-plant.log" | head -c 300)"; return 1; }
        sleep 0.1
    done
    for k in K_x K_v K_phi K_phi_dot; do
        plant_param "$k" "$(gains_key "$k")" || { PR_WHY="param set $k: $(tr '\n' ';' < "$WORK/plant-param.out")"; return 1; }
    done
    plant_param sensors_required 1 && plant_param watchdog_s "$PLANT_WATCHDOG_S" ||
        { PR_WHY="param set: $(tr '\n' ';' < "$WORK/plant-param.out")"; return 1; }
}

plant_stop_node() {
    kill -TERM "$PN_PID" 2> /dev/null
    wait "$PN_PID" 2> /dev/null
    PN_PID=""
}

# note_t FROM TO: the plant's time of the node's state change FROM -> TO
# ("" when it did not happen).
note_t() {
    sed -n "s/^sparky-dyn: plant: t = \([0-9.]*\) s: node $PLANT_NODE $1 -> $2,.*/\1/p" "$WORK/plant.err" | head -n 1
}

# csv_window T0 T1: largest |phi|, x range, |v| at the end over T0 <= t <= T1
# of the plant's CSV: "maxphi xmin xmax vend n".
csv_window() {
    awk -F, -v a="$1" -v b="$2" '
        NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
        $c["t"] + 0 >= a + 0 && $c["t"] + 0 <= b + 0 {
            p = $c["phi"] + 0; if (p < 0) p = -p; if (p > m) m = p
            x = $c["x"] + 0; if (n == 0 || x < lo) lo = x; if (n == 0 || x > hi) hi = x
            v = $c["v"] + 0; n++
        }
        END { printf "%.5f %.5f %.5f %.5f %d\n", m, lo, hi, v, n }' "$WORK/plant.csv"
}

# plant_run: one closed-loop run; sets PR_RC (0 ran, 1 broken: PR_WHY, 3
# the machine starved it: PR_WHY) and leaves plant.err, plant.csv.
plant_run() {
    PR_WHY=""
    rm -f "$WORK/plant.csv"
    : > "$WORK/plant.err"
    if ! plant_node --quiet; then
        plant_stop_node
        PR_RC=1
        return
    fi
    $PLANT_RT "$PDYN" plant --iface "$IFACE" --node "$PLANT_NODE" --duration "$PLANT_DURATION_S" $PLANT_TOL \
        --hold 20 --phi "$PLANT_PHI0" --fall-pitch "$PLANT_FALL_RAD" \
        -o "$WORK/plant.csv" > /dev/null 2> "$WORK/plant.err" &
    pp=$!
    wait_for_line "$WORK/plant.err" "node $PLANT_NODE .* -> idle" 50
    $RT_APART "$TOOLS/plant-host" --iface "$IFACE" --node "$PLANT_NODE" --period-ms 20 \
        --phase 0:10500 --phase "$PLANT_DRIVE_MPS:2000" --max-gap-ms 400 \
        > "$WORK/plant-host.out" 2>&1
    PR_HOST=$?
    sleep "$PLANT_HOLD_S"
    PR_HB=$("$PDYN" can monitor --iface "$IFACE" --node "$PLANT_NODE" --duration 0.5 2> /dev/null | grep ' Heartbeat ' | tail -n 1)
    "$PDYN" can estop --iface "$IFACE" --node "$PLANT_NODE" > "$WORK/plant-estop.out" 2>&1
    PR_ESTOP=$?
    wait "$pp"
    PR_PLANT=$?
    plant_stop_node
    PR_SUM=$(grep 'plant: summary:' "$WORK/plant.err")
    PR_RC=0
    # A sensor fault (FaultBits bit 4) after the plant itself went 2 of the
    # node's 3 stale ticks without sending (max_gap_ms; the third goes to
    # the delivery and the node's own tick, which the same VM delays), or
    # with the host stopped for the watchdog, is the machine's: the test's
    # precondition did not hold.  A sensor fault without is a failure.
    late=$(field max_gap_ms "$PR_SUM")
    bound=$(awk -v r="$PLANT_RATE" 'BEGIN { print 2000 / r }')
    sensor=$(awk -v b="$(field FaultBits "$PR_HB")" 'BEGIN { print (int(b / 16) % 2) }')
    if [ "$PR_HOST" -eq 3 ] || { [ "$sensor" = 1 ] && awk -v l="${late:-0}" -v b="$bound" 'BEGIN { exit !(l + 0 >= b + 0) }'; }; then
        PR_RC=3
        PR_WHY="host rc=$PR_HOST ($(tr '\n' ';' < "$WORK/plant-host.out")); plant's longest gap between samples ${late:-?} ms (at least $bound ms: 2 ticks), node's FaultBits $(field FaultBits "$PR_HB")"
    fi
}

plant_figures() {
    if [ -n "$LS_SUFFIX" ]; then
        ls_figures
        return
    fi
    echo "loop at $PLANT_RATE Hz (node and plant; 1 kHz is not held in this emulated VM, see README; gains --r $PLANT_GAINS_R, delay margin $(sed -n 's/.*delay margin \([0-9.e-]*\) s.*/\1/p' "$WORK/plant-gains.txt") s); plant: ticks=$(field ticks "$PR_SUM") late=$(field late "$PR_SUM") missed=$(field missed "$PR_SUM") max_late_ms=$(field max_late_ms "$PR_SUM") max_gap_ms=$(field max_gap_ms "$PR_SUM") frames_out=$(field frames_out "$PR_SUM") drive_in=$(field drive_in "$PR_SUM") rejects=$(field rejects "$PR_SUM") held=$(field held "$PR_SUM") lost=$(field lost "$PR_SUM") work_mean_ms=$(field work_mean_ms "$PR_SUM") work_max_ms=$(field work_max_ms "$PR_SUM") age1=$(field age1 "$PR_SUM") age2=$(field age2 "$PR_SUM") age3plus=$(field age3plus "$PR_SUM")"
}

# (1) Standing balanced for 10 s at 0 m/s from the release (t = 0).
test_plant_stand() {
    name=plant-stand-balanced-10s$LS_SUFFIX
    if ! grep -q "^sparky-dyn: plant: holding, .* node $PLANT_NODE idle -> active" "$WORK/plant.err"; then
        fail "$name (the node never went active: $(tr '\n' ';' < "$WORK/plant.err" | head -c 600))"
        return
    fi
    ta=0
    tw=0
    tb=10
    set -- $(csv_window "$tw" "$tb")
    drift=$(awk -v l="$2" -v h="$3" 'BEGIN { printf "%.4f", h - l }')
    ok=$(awk -v m="$1" -v d="$drift" -v n="$5" -v bm="$PLANT_BAND_RAD" -v bd="$PLANT_DRIFT_M" \
        -v want="$(awk -v r=10 'BEGIN { print 0.9 * r / 0.01 }')" 'BEGIN { print (n >= want && m <= bm && d <= bd) ? 1 : 0 }')
    fault=$(note_t active fault)
    early=$(awk -v f="${fault:-1e9}" -v b="$tb" 'BEGIN { print (f + 0 < b + 0) ? 1 : 0 }')
    if [ "$ok" = 1 ] && [ "$early" = 0 ]; then
        pass "$name (released leaning $PLANT_PHI0 rad when the node went active; over 10 s: largest |pitch| $1 rad (band $PLANT_BAND_RAD), drift $drift m (at most $PLANT_DRIFT_M), $5 rows; $(plant_figures))"
    else
        fail "$name (released leaning $PLANT_PHI0 rad; over 10 s: largest |pitch| $1 rad (band $PLANT_BAND_RAD), drift $drift m (at most $PLANT_DRIFT_M), $5 rows; a fault at t = ${fault:-none}; $(plant_figures))"
    fi
}

# (2) The host's Commands stop: the watchdog's balanced stop.
test_plant_watchdog_stop() {
    name=plant-watchdog-balanced-stop$LS_SUFFIX
    tf=$(note_t active fault)
    te=$(note_t fault estop)
    bits=$(field FaultBits "$PR_HB")
    if [ -z "$tf" ] || [ -z "$te" ]; then
        fail "$name (state changes: fault at '${tf:-none}', estop at '${te:-none}'; heartbeat '$PR_HB'; $(tr '\n' ';' < "$WORK/plant.err" | head -c 600))"
        return
    fi
    set -- $(csv_window "$(awk -v f="$tf" 'BEGIN { print f - 0.2 }')" "$tf")
    v_before=$4
    set -- $(csv_window "$tf" "$te")
    nz=$(field nonzero_fault "$PR_SUM")
    ok=$(awk -v m="$1" -v v="$4" -v vb="$v_before" -v bm="$PLANT_STOP_BAND_RAD" -v bs="$PLANT_STOP_MPS" -v nz="${nz:-0}" \
        -v want="$PLANT_DRIVE_MPS" 'BEGIN { if (v < 0) v = -v; print (m <= bm && v <= bs && vb >= want / 2 && nz > 0) ? 1 : 0 }')
    if [ "$ok" = 1 ] && [ "$bits" = 1 ]; then
        pass "$name (Commands stopped at $PLANT_DRIVE_MPS m/s; fault watchdog at t = $tf s (Heartbeat FaultBits $bits), v $v_before m/s before; balanced stop for $(awk -v a="$tf" -v b="$te" 'BEGIN { printf "%.2f", b - a }') s: largest |pitch| $1 rad (band $PLANT_STOP_BAND_RAD), travel $(awk -v l="$2" -v h="$3" 'BEGIN { printf "%.3f", h - l }') m, |v| $4 m/s at the Estop (at most $PLANT_STOP_MPS); $nz DriveTorques in FAULT not 0 (balancing))"
    else
        fail "$name (fault at t = $tf s, FaultBits '${bits:-?}' (want 1: watchdog); v before $v_before m/s (want about $PLANT_DRIVE_MPS); largest |pitch| $1 rad (band $PLANT_STOP_BAND_RAD); v at the Estop $4 m/s (at most $PLANT_STOP_MPS); non-zero torques in FAULT ${nz:-?}; $(plant_figures))"
    fi
}

# (3) Estop: torque off at once, and the plant reports the fall it causes.
test_plant_estop_fall() {
    name=plant-estop-torque-off-fall$LS_SUFFIX
    te=$(note_t '[a-z()]*' estop)
    line=$(grep "^sparky-dyn: plant: t = .* node $PLANT_NODE [a-z()]* -> estop" "$WORK/plant.err" | head -n 1)
    at=$(echo "$line" | sed -n 's/.*DriveTorque \([-0-9.]*\) N\*m (before: \([-0-9.]*\) N\*m).*/\1 \2/p')
    set -- $at
    tq=${1:-?}
    before=${2:-?}
    nz=$(field nonzero_estop "$PR_SUM")
    fall=$(sed -n 's/^sparky-dyn: plant: event fall: the robot fell at t = \([0-9.]*\) s.*/\1/p' "$WORK/plant.err")
    ok=$(awk -v t="$tq" -v nz="${nz:-1}" -v f="${fall:-0}" -v e="${te:-1e9}" -v rc="$PR_PLANT" \
        'BEGIN { ok = (t == "0.00" || t == "-0.00") && nz == 0 && f + 0 > e + 0 && rc == 1; print ok ? 1 : 0 }')
    if [ "$ok" = 1 ] && [ "$PR_ESTOP" -eq 0 ]; then
        pass "$name (Estop at t = $te s: DriveTorque $tq N*m in that tick (before: $before N*m), no torque in ESTOP after ($(field estop "$PR_SUM") DriveTorques, 0 not 0); the plant reports the fall at t = $fall s, $(awk -v a="$te" -v b="$fall" 'BEGIN { printf "%.2f", b - a }') s later, exit status $PR_PLANT; $(plant_figures))"
    else
        fail "$name (can estop rc=$PR_ESTOP; estop at '${te:-none}' with DriveTorque '$tq' (before '$before'); non-zero in ESTOP '${nz:-?}'; fall at '${fall:-none}'; plant exit $PR_PLANT; $(tr '\n' ';' < "$WORK/plant.err" | tail -c 600))"
    fi
}

test_plant() {
    t0=$(uptime_cs)
    if ! "$PDYN" gains --rate-hz "$PLANT_RATE" --r "$PLANT_GAINS_R" -o "$WORK/plant-gains.txt" 2> "$WORK/plant-gains.err"; then
        fail "plant-gains (sparky-dyn gains --rate-hz $PLANT_RATE --r $PLANT_GAINS_R: $(tr '\n' ';' < "$WORK/plant-gains.err"))"
        return
    fi
    try=1
    while :; do
        plant_run
        [ "$PR_RC" -eq 3 ] && [ $try -lt 3 ] || break
        info "plant: run $try starved by the machine, trying again: $PR_WHY"
        try=$((try + 1))
    done
    if [ "$PR_RC" -eq 1 ]; then
        fail "plant-setup ($PR_WHY)"
    elif [ "$PR_RC" -eq 3 ]; then
        notrun "plant-stand-balanced-10s, plant-watchdog-balanced-stop, plant-estop-torque-off-fall: the machine starved the loop in all $try runs: $PR_WHY"
    else
        test_plant_stand
        test_plant_watchdog_stop
        test_plant_estop_fall
    fi
    info "plant: run $try, $(elapsed "$t0"); notes: $(grep -v 'summary' "$WORK/plant.err" | tr '\n' ';' | head -c 800)"
    info "plant: $PR_SUM"
}

test_plant

# --- the same three tests at 1 kHz in lockstep --------------------------------
# The plant is the bench's sync producer (plant --lockstep): per tick the
# sensor frames, then Sync; the node (sparky-fw --tick sync) ticks once per
# Sync and the plant waits for its DriveTorque before it integrates the
# next millisecond.  Simulated time runs as fast as the bus allows, and the
# VM's stalls stop the whole bench instead of ageing the samples: the loop
# runs at the controller's own rate with the default gains.  The host
# (plant-host --sync) and its Estop follow the bench's time too.  Timing is
# virtual here: the real-time tests above keep 50 Hz.
PLANT_LS_RATE=${PLANT_LS_RATE:-1000}
# Wall time the plant waits for a tick's DriveTorque, and the node for a
# Sync: far beyond this VM's stalls (up to about 140 ms seen).
PLANT_LS_WAIT_S=${PLANT_LS_WAIT_S:-2}
PLANT_LS_SYNC_TIMEOUT_MS=${PLANT_LS_SYNC_TIMEOUT_MS:-5000}
# Plant, node and host on one vCPU (the node's), all at the controller's
# priority: in lockstep they take turns, and a hand-over between two vCPUs
# waits for the other vCPU's thread of the emulator (the first runs across
# two vCPUs, on a busy machine: 3.5 ms a tick waiting for the DriveTorque,
# against 0.5 ms on a quiet one).  The host at a lower priority starved:
# the plant and the node take turns without a moment in which both wait.
PLANT_LS_RT=$RT_FW
# The flood's cangen on the other vCPU (on the loop's it would only get
# what the three leave).
PLANT_FLOOD_PIN=$(echo "$RT_APART" | sed 's/ *chrt -f [0-9]*//')

ls_figures() {
    echo "lockstep at $PLANT_LS_RATE Hz (default gains, delay margin $(sed -n 's/.*delay margin \([0-9.e-]*\) s.*/\1/p' "$WORK/plant-ls-gains.txt") s); $(echo "$PR_LS" | sed 's/^sparky-dyn: plant: lockstep: //'); plant: ticks=$(field ticks "$PR_SUM") hold_ticks=$(field hold_ticks "$PR_SUM") frames_out=$(field frames_out "$PR_SUM") drive_in=$(field drive_in "$PR_SUM") rejects=$(field rejects "$PR_SUM") held=$(field held "$PR_SUM") lost=$(field lost "$PR_SUM") age0=$(field age0 "$PR_SUM") age1=$(field age1 "$PR_SUM") age2=$(field age2 "$PR_SUM") age3plus=$(field age3plus "$PR_SUM"); node: $(grep 'sparky-fw: sync:' "$WORK/fw-plant.log" | sed 's/^sparky-fw: sync: //')"
}

# ls_run: the lockstep run; PR_RC 0 ran, 1 broken (PR_WHY).
ls_run() {
    PR_WHY=""
    rm -f "$WORK/plant.csv"
    : > "$WORK/plant.err"
    PLANT_RATE=$PLANT_LS_RATE
    PLANT_GAINS_FILE=plant-ls-gains.txt
    if ! plant_node --tick sync --sync-timeout-ms "$PLANT_LS_SYNC_TIMEOUT_MS"; then
        plant_stop_node
        PR_RC=1
        return
    fi
    "$PDYN" can monitor --iface "$IFACE" --node "$PLANT_NODE" --duration 600 > "$WORK/plant-mon.out" 2> /dev/null &
    mon=$!
    $PLANT_LS_RT "$PDYN" plant --iface "$IFACE" --node "$PLANT_NODE" --duration 20 $PLANT_TOL \
        --lockstep --lockstep-timeout "$PLANT_LS_WAIT_S" \
        --hold 20 --phi "$PLANT_PHI0" --fall-pitch "$PLANT_FALL_RAD" \
        -o "$WORK/plant.csv" > /dev/null 2> "$WORK/plant.err" &
    pp=$!
    wait_for_line "$WORK/plant.err" "node $PLANT_NODE .* -> idle" 50
    $PLANT_LS_RT "$TOOLS/plant-host" --iface "$IFACE" --node "$PLANT_NODE" --period-ms 20 --sync \
        --phase 0:10500 --phase "$PLANT_DRIVE_MPS:2000" --max-gap-ms 400 \
        --estop-after-ms $((PLANT_HOLD_S * 1000)) > "$WORK/plant-host.out" 2>&1
    PR_HOST=$?
    wait "$pp"
    PR_PLANT=$?
    kill "$mon" 2> /dev/null
    wait "$mon" 2> /dev/null
    plant_stop_node
    PLANT_RATE=$PLANT_LS_RATE_WAS
    PLANT_GAINS_FILE=
    PR_HB=$(grep ' Heartbeat ' "$WORK/plant-mon.out" | grep -v 'State=estop' | tail -n 1)
    PR_ESTOP=$PR_HOST
    PR_SUM=$(grep 'plant: summary:' "$WORK/plant.err")
    PR_LS=$(grep 'plant: lockstep:' "$WORK/plant.err")
    PR_RC=0
    if [ "$PR_HOST" -ne 0 ] || ! grep -q 'Estop sent' "$WORK/plant-host.out"; then
        PR_RC=1
        PR_WHY="plant-host rc=$PR_HOST: $(tr '\n' ';' < "$WORK/plant-host.out"); plant: $(tr '\n' ';' < "$WORK/plant.err" | tail -c 600)"
    fi
}

test_plant_lockstep() {
    t0=$(uptime_cs)
    if ! "$PDYN" gains -o "$WORK/plant-ls-gains.txt" 2> "$WORK/plant-gains.err"; then
        fail "plant-lockstep-gains (sparky-dyn gains: $(tr '\n' ';' < "$WORK/plant-gains.err"))"
        return
    fi
    PLANT_LS_RATE_WAS=$PLANT_RATE
    ls_run
    LS_SUFFIX=-1khz-lockstep
    if [ "$PR_RC" -ne 0 ]; then
        fail "plant-lockstep-setup ($PR_WHY)"
    else
        test_plant_stand
        test_plant_watchdog_stop
        test_plant_estop_fall
    fi
    LS_SUFFIX=
    info "plant lockstep: $(elapsed "$t0"); notes: $(grep -v 'summary\|lockstep:' "$WORK/plant.err" | tr '\n' ';' | head -c 800); node: $(tr '\n' ';' < "$WORK/fw-plant.log" | head -c 600)"
    info "plant lockstep: $PR_SUM; $PR_LS"
}

test_plant_lockstep

# --- lockstep under disturbance: lost and late samples, a flood ---------------
# The same bench, a shorter run: released, 0 m/s for 3 s, PLANT_DRIVE_MPS
# for 2 s, 0 m/s for 3 s (the host's Commands in the bench's time), then
# the watchdog's balanced stop to the end at 9 s.  Still balanced: no fault
# while the host sends (the first, the watchdog's, comes after its last
# Command), |pitch| within PLANT_STOP_BAND_RAD over the whole run, no fall,
# at rest (|v| at most PLANT_STOP_MPS) at the end.
PLANT_DIST_END_S=9
PLANT_DIST_NODE_ARGS=
PLANT_DIST_FLOOD=
PLANT_DIST_HOST_S=8
# (b) 5 % of the sensor frames dropped (each frame on its own), and the
# samples sent 0 .. 2 ms late in the bench's time (a tick's frames carry
# the sample of a tick 0, 1 or 2 earlier), both drawn from a fixed seed:
# the run is the same every time (its longest run of drops is printed:
# the node's stale bound is 3 ticks, 4 drops in a row of a part would
# fault it).
PLANT_DROP=${PLANT_DROP:-0.05}
PLANT_JITTER_S=${PLANT_JITTER_S:-0.002}
PLANT_DROP_SEED=${PLANT_DROP_SEED:-7}
# The node's stale bound for that run: 8 ticks (8 ms).  At its default, 3
# ticks, this disturbance faults the node, rightly: the first runs with it
# had 5 ticks from one frame of a part to its next within 1.5 s (2 of
# jitter, and the frames lost), and at 1 kHz even 4 drops in a row, likely
# in 9000 ticks at 5 %, are stale.
PLANT_DIST_AGE=${PLANT_DIST_AGE:-8}

# ls_dist_run EXTRA...: one disturbed run (EXTRA: the plant's options);
# PR_RC 0 ran, 1 broken (PR_WHY).
ls_dist_run() {
    PR_WHY=""
    rm -f "$WORK/plant.csv"
    : > "$WORK/plant.err"
    PLANT_RATE=$PLANT_LS_RATE
    PLANT_GAINS_FILE=plant-ls-gains.txt
    if ! plant_node --tick sync --sync-timeout-ms "$PLANT_LS_SYNC_TIMEOUT_MS" $PLANT_DIST_NODE_ARGS; then
        plant_stop_node
        PLANT_RATE=$PLANT_LS_RATE_WAS
        PLANT_GAINS_FILE=
        PR_RC=1
        return
    fi
    if [ -n "$PLANT_DIST_FLOOD" ]; then
        # after the node's set-up: its ParamReplies drown in a flood
        $PLANT_FLOOD_PIN cangen "$IFACE" -g 0 -p 10 -I 143 -L 8 -D r > "$WORK/plant-cangen.err" 2>&1 &
        cg=$!
    fi
    $PLANT_LS_RT "$PDYN" plant --iface "$IFACE" --node "$PLANT_NODE" --duration "$PLANT_DIST_END_S" $PLANT_TOL \
        --lockstep --lockstep-timeout "$PLANT_LS_WAIT_S" \
        --hold 20 --phi "$PLANT_PHI0" --fall-pitch "$PLANT_FALL_RAD" "$@" \
        -o "$WORK/plant.csv" > /dev/null 2> "$WORK/plant.err" &
    pp=$!
    wait_for_line "$WORK/plant.err" "node $PLANT_NODE .* -> idle" 50
    $PLANT_LS_RT "$TOOLS/plant-host" --iface "$IFACE" --node "$PLANT_NODE" --period-ms 20 --sync \
        --phase 0:3000 --phase "$PLANT_DRIVE_MPS:2000" --phase 0:3000 --max-gap-ms 400 \
        > "$WORK/plant-host.out" 2>&1
    PR_HOST=$?
    wait "$pp"
    PR_PLANT=$?
    plant_stop_node
    PLANT_RATE=$PLANT_LS_RATE_WAS
    PLANT_GAINS_FILE=
    PR_SUM=$(grep 'plant: summary:' "$WORK/plant.err")
    PR_LS=$(grep 'plant: lockstep:' "$WORK/plant.err")
    PR_RC=0
    if [ "$PR_HOST" -ne 0 ]; then
        PR_RC=1
        PR_WHY="plant-host rc=$PR_HOST: $(tr '\n' ';' < "$WORK/plant-host.out"); plant: $(tr '\n' ';' < "$WORK/plant.err" | tail -c 600)"
    fi
}

# dist_verdict NAME WHAT EXTRA_FIGURES: the verdict of a disturbed run.
dist_verdict() {
    name=$1
    set -- "$1" "$2" "$3" $(csv_window 0 "$PLANT_DIST_END_S")
    tf=$(note_t active fault)
    ok=$(awk -v m="$4" -v v="$7" -v n="$8" -v tf="${tf:-1e9}" -v th="$PLANT_DIST_HOST_S" -v bm="$PLANT_STOP_BAND_RAD" \
        -v bs="$PLANT_STOP_MPS" -v rc="$PR_PLANT" -v want="$(awk -v r="$PLANT_DIST_END_S" 'BEGIN { print 0.9 * r / 0.01 }')" \
        'BEGIN { if (v < 0) v = -v; print (m <= bm && v <= bs && tf + 0 >= th + 0 && rc == 0 && n >= want) ? 1 : 0 }')
    figs="$2: largest |pitch| $4 rad over ${PLANT_DIST_END_S} s (band $PLANT_STOP_BAND_RAD), travel $(awk -v l="$5" -v h="$6" 'BEGIN { printf "%.3f", h - l }') m, |v| $7 m/s at the end (at most $PLANT_STOP_MPS), $8 rows; first fault at t = ${tf:-none} s (the watchdog's, after the host's last Command at $PLANT_DIST_HOST_S s); plant exit $PR_PLANT; $3; $(ls_figures)"
    if [ "$ok" = 1 ]; then
        pass "$name ($figs)"
    else
        fail "$name ($figs; notes: $(grep -v 'summary\|lockstep:' "$WORK/plant.err" | tr '\n' ';' | head -c 600))"
    fi
}

test_plant_drop_jitter() {
    t0=$(uptime_cs)
    PLANT_DIST_NODE_ARGS="--sensor-max-age-ticks $PLANT_DIST_AGE"
    ls_dist_run --drop-sensors "$PLANT_DROP" --sensor-jitter "$PLANT_JITTER_S" --seed "$PLANT_DROP_SEED"
    PLANT_DIST_NODE_ARGS=
    LS_SUFFIX=-dist
    if [ "$PR_RC" -ne 0 ]; then
        fail "plant-lockstep-drop-jitter ($PR_WHY)"
    else
        dist_verdict plant-lockstep-drop-jitter-balanced \
            "$PLANT_DROP of the sensor frames dropped, 0 .. $PLANT_JITTER_S s late (seed $PLANT_DROP_SEED), the node's stale bound $PLANT_DIST_AGE ticks (sparky-fw --sensor-max-age-ticks)" \
            "dropped: IMU $(field dropped_imu "$PR_LS"), wheel $(field dropped_wheel "$PR_LS") of $(field syncs "$PR_LS") each, longest time from one frame of a part to its next $(field longest_gap_ticks "$PR_LS") ticks (stale from $((PLANT_DIST_AGE + 1)))"
    fi
    LS_SUFFIX=
    info "plant drop+jitter: $(elapsed "$t0"); $PR_SUM; $PR_LS"
}

# (c) cangen floods the bus beside the loop at the bus's normal priority
# (as fw-cangen-flood-1khz: full rate, an unrelated id, at normal priority,
# on the other vCPU).  The node's filter drops those frames; its rejects,
# the kernel's drops and the plant's rejects are counted and printed.
test_plant_flood() {
    t0=$(uptime_cs)
    tx0=$(cat "/sys/class/net/$IFACE/statistics/tx_packets" 2> /dev/null || echo 0)
    "$PDYN" can monitor --iface "$IFACE" --node "$PLANT_NODE" --duration 600 > "$WORK/plant-mon.out" 2> /dev/null &
    mon=$!
    cg=""
    PLANT_DIST_FLOOD=1
    ls_dist_run
    PLANT_DIST_FLOOD=
    tx1=$(cat "/sys/class/net/$IFACE/statistics/tx_packets" 2> /dev/null || echo 0)
    kill "$cg" "$mon" 2> /dev/null
    wait "$cg" "$mon" 2> /dev/null
    rt=$(grep ' RejectTotalsB ' "$WORK/plant-mon.out" | tail -n 1)
    ra=$(grep ' RejectTotalsA ' "$WORK/plant-mon.out" | tail -n 1)
    bh=$(grep ' BusHealth ' "$WORK/plant-mon.out" | tail -n 1)
    LS_SUFFIX=-dist
    if [ "$PR_RC" -ne 0 ]; then
        fail "plant-lockstep-flood ($PR_WHY)"
    elif [ -z "$rt" ] || [ -z "$bh" ]; then
        fail "plant-lockstep-flood (no RejectTotals / BusHealth frame of node $PLANT_NODE seen beside the loop)"
    else
        dist_verdict plant-lockstep-flood-balanced \
            "cangen at full rate beside the loop: $((tx1 - tx0)) frames on the bus in all over $(field wall_s "$PR_LS") s" \
            "node's rejects: dlc $(field RejDlc "$ra") unknown_id $(field RejUnknownId "$ra") format $(field RejFormat "$ra") not_finite $(field RejNotFinite "$ra") range $(field RejRange "$rt") state $(field RejState "$rt") seq $(field RejSeq "$rt") overrun $(field RejOverrun "$rt"); BusHealth RxOverrun $(field RxOverrun "$bh") TxFailures $(field TxFailures "$bh"); plant's rejects $(field rejects "$PR_SUM")"
    fi
    LS_SUFFIX=
    info "plant flood: $(elapsed "$t0"); $PR_SUM; $PR_LS"
}

test_plant_drop_jitter
test_plant_flood

# (d) The error paths of lockstep: a DriveTorque that does not come, Syncs
# that stop, a node that does not tick on Syncs.  The bench as above with a
# host streaming 0 m/s; once the node is active it is stopped (SIGSTOP)
# for PLANT_LS_STALL_S, longer than the plant's wait: the plant counts the
# ticks without a DriveTorque and says so, holds the torque and goes on
# when the node is back.  Then the plant is stopped for longer than the
# node's Sync timeout: the node says it lost the Syncs, ticks on its own
# clock, its samples go stale and it faults sensor (Heartbeat FaultBits
# bit 4), torque 0: the plant, resumed, reports the fall.  Last, a plant
# with no node at all: 4 Syncs without a DriveTorque end it, exit 1.
PLANT_LS_STALL_S=0.5
PLANT_ERR_WAIT_S=0.2
PLANT_ERR_SYNC_MS=300

test_plant_lockstep_errors() {
    name=plant-lockstep-lost-drivetorque-lost-sync
    t0=$(uptime_cs)
    rm -f "$WORK/plant.csv"
    : > "$WORK/plant.err"
    PLANT_RATE=$PLANT_LS_RATE
    PLANT_GAINS_FILE=plant-ls-gains.txt
    if ! plant_node --tick sync --sync-timeout-ms "$PLANT_ERR_SYNC_MS"; then
        plant_stop_node
        PLANT_RATE=$PLANT_LS_RATE_WAS
        PLANT_GAINS_FILE=
        fail "$name (setup: $PR_WHY)"
        return
    fi
    "$PDYN" can monitor --iface "$IFACE" --node "$PLANT_NODE" --duration 600 > "$WORK/plant-mon.out" 2> /dev/null &
    mon=$!
    $PLANT_LS_RT "$PDYN" plant --iface "$IFACE" --node "$PLANT_NODE" --duration 30 $PLANT_TOL \
        --lockstep --lockstep-timeout "$PLANT_ERR_WAIT_S" \
        --hold 20 --phi "$PLANT_PHI0" --fall-pitch "$PLANT_FALL_RAD" \
        -o "$WORK/plant.csv" > /dev/null 2> "$WORK/plant.err" &
    pp=$!
    wait_for_line "$WORK/plant.err" "node $PLANT_NODE .* -> idle" 50
    $PLANT_LS_RT "$TOOLS/plant-host" --iface "$IFACE" --node "$PLANT_NODE" --period-ms 20 --sync --sync-timeout-ms 20000 \
        --phase 0:25000 > "$WORK/plant-host.out" 2>&1 &
    hp=$!
    wait_for_line "$WORK/plant.err" "node $PLANT_NODE idle -> active" 100
    sleep 1
    kill -STOP "$PN_PID"
    sleep "$PLANT_LS_STALL_S"
    kill -CONT "$PN_PID"
    sleep 1
    kill -STOP "$pp"
    sleep 1
    kill -CONT "$pp"
    wait "$pp"
    prc=$?
    kill "$hp" "$mon" 2> /dev/null
    wait "$hp" "$mon" 2> /dev/null
    plant_stop_node
    PLANT_RATE=$PLANT_LS_RATE_WAS
    PLANT_GAINS_FILE=
    sum=$(grep 'plant: lockstep:' "$WORK/plant.err")
    to=$(field drive_timeouts "$sum")
    warned=$(grep -c 'warning: --lockstep: .* no DriveTorque from node' "$WORK/plant.err")
    loss=$(grep -c 'no Sync for '"$PLANT_ERR_SYNC_MS"' ms (loss 1): ticking on the clock' "$WORK/fw-plant.log")
    bits=$(grep ' Heartbeat ' "$WORK/plant-mon.out" | grep 'State=fault' | tail -n 1)
    sensor=$(awk -v b="$(field FaultBits "$bits")" 'BEGIN { print (int(b / 16) % 2) }')
    fall=$(grep -c 'plant: event fall' "$WORK/plant.err")
    # A plant alone: no node ticks on its Syncs.
    $PLANT_LS_RT "$PDYN" plant --iface "$IFACE" --node 9 --rate 1000 --duration 5 --lockstep \
        --lockstep-timeout "$PLANT_ERR_WAIT_S" -o "$WORK/plant-alone.csv" > /dev/null 2> "$WORK/plant-alone.err"
    arc=$?
    alone=$(grep -c 'no DriveTorque from node 9 for 4 Syncs in a row' "$WORK/plant-alone.err")
    figs="node stopped $PLANT_LS_STALL_S s: $to ticks without a DriveTorque within $PLANT_ERR_WAIT_S s (drive_timeouts), said $warned time(s); plant stopped 1 s: the node's log says the loss $loss time(s), FaultBits '$(field FaultBits "$bits")' (sensor: bit 4), the plant's fall $fall, exit $prc; a plant with no node: exit $arc, '$(tr '\n' ';' < "$WORK/plant-alone.err" | head -c 300)'; $(elapsed "$t0")"
    if [ "${to:-0}" -ge 1 ] && [ "$warned" = 1 ] && [ "$loss" = 1 ] && [ "$sensor" = 1 ] && [ "$fall" = 1 ] && [ "$prc" -eq 1 ] &&
        [ "$arc" -eq 1 ] && [ "$alone" = 1 ]; then
        pass "$name ($figs)"
    else
        fail "$name ($figs; plant: $(tr '\n' ';' < "$WORK/plant.err" | tail -c 600); node: $(tr '\n' ';' < "$WORK/fw-plant.log" | tail -c 400))"
    fi
}

test_plant_lockstep_errors
