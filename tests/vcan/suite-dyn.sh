# suite-dyn.sh - the host tools (sparky-dyn can ...) against the running
# firmware, sourced by suite-fw.sh (POSIX sh) when SPARKY_DYN is set.
DYN="$SPARKY_DYN"

# dyn NAME CMD...: run sparky-dyn, keep its output in $OUT and status in $RC.
# At the clients' priority and CPU (DYN_RT; RT unless a test says).
DYN_RT=$RT
dyn() {
    OUT=$($DYN_RT "$DYN" can "$@" 2>&1)
    RC=$?
}
# How long `param get|set` wait for the ParamReply (--timeout; the tool's
# default is 1 s).  What these tests check is the answer, not its latency
# (the load tests bound that); a sanitized build in the emulator on a busy
# machine once took longer than 1 s to start, send and read.
PARAM_WAIT=5

oneline() { echo "$1" | tr '\n' ';' | sed 's/;$//'; }

test_dyn_version() {
    name=dyn-version
    dyn version --iface "$IFACE" --node "$NODE"
    proto=$(dbc_protocol)
    if [ $RC -eq 0 ] && echo "$OUT" | grep -q "protocol $proto,"; then
        pass "$name (sparky-dyn can version: $(oneline "$OUT"))"
    else
        fail "$name (rc=$RC, want protocol $proto: $(oneline "$OUT"))"
    fi
}

test_dyn_param() {
    name=dyn-param-set-get
    fc idle > /dev/null 2>&1
    dyn param get --timeout "$PARAM_WAIT" --iface "$IFACE" --node "$NODE" --name watchdog_s
    g0=$OUT
    r0=$RC
    dyn param set --timeout "$PARAM_WAIT" --iface "$IFACE" --node "$NODE" --name watchdog_s --value 0.2
    s1=$OUT
    r1=$RC
    dyn param get --timeout "$PARAM_WAIT" --iface "$IFACE" --node "$NODE" --name watchdog_s
    g1=$OUT
    r2=$RC
    dyn param set --timeout "$PARAM_WAIT" --iface "$IFACE" --node "$NODE" --name tick_hz --value 5
    ro=$OUT
    r3=$RC
    dyn param set --timeout "$PARAM_WAIT" --iface "$IFACE" --node "$NODE" --name watchdog_s --value nan
    nf=$OUT
    r4=$RC
    dyn param set --timeout "$PARAM_WAIT" --iface "$IFACE" --node "$NODE" --name watchdog_s --value 0.1
    r5=$RC
    # NaN is refused by the tool as a usage error, before any frame (the
    # node's own refusal of a NaN ParamSet is fw_client's param test).
    if [ $r0 -eq 0 ] && [ $r1 -eq 0 ] && [ $r2 -eq 0 ] && [ $r3 -ne 0 ] && [ $r4 -eq 2 ] && [ $r5 -eq 0 ] &&
        echo "$g1" | grep -q '^watchdog_s = 0.2' && echo "$ro" | grep -qi 'read' &&
        echo "$nf" | grep -q 'not a finite number' ; then
        pass "$name (get: $g0; set 0.2: $s1; get: $g1; read-only tick_hz refused: $(oneline "$ro"); NaN refused by the tool rc=$r4: $(oneline "$nf"))"
    else
        fail "$name (get rc=$r0 '$g0'; set rc=$r1 '$(oneline "$s1")'; get rc=$r2 '$g1'; tick_hz rc=$r3 '$(oneline "$ro")'; nan rc=$r4 '$(oneline "$nf")'; restore rc=$r5)"
    fi
}

test_dyn_send() {
    name=dyn-send-roundtrip
    fc idle > /dev/null 2>&1
    # What this checks is the tool's send and reply matching, not the
    # watchdog (fw-watchdog does): with the default 0.1 s, one stall of the
    # tool for 0.1 s on a busy emulated machine (114 ms seen) let the node's
    # watchdog stop the session, and every later Command was refused.
    dyn param set --timeout "$PARAM_WAIT" --iface "$IFACE" --node "$NODE" --name watchdog_s --value 5
    rw=$RC
    sleep 0.2
    dyn send --iface "$IFACE" --node "$NODE" --mode torque --setpoint 10 --theta 1.4 --phi 0 \
        --contact-mode push --direction forward --repeat 50 --period-ms 10 --wait-reply
    s=$OUT
    rs=$RC
    dyn send --iface "$IFACE" --node "$NODE" --mode idle
    ri=$RC
    dyn param set --timeout "$PARAM_WAIT" --iface "$IFACE" --node "$NODE" --name watchdog_s --value 0.1
    [ $rw -eq 0 ] && [ $RC -eq 0 ] || ri="$ri (watchdog_s 5 set rc=$rw, restore rc=$RC)"
    rep=$(echo "$s" | grep '^replies ')
    if [ $rs -eq 0 ] && [ "$ri" = 0 ] && echo "$rep" | grep -q '^replies 50/50'; then
        pass "$name (sparky-dyn can send --mode torque --setpoint 10 --repeat 50 --wait-reply: $(echo "$s" | grep -E '^(sent [0-9]|replies)' | tr '\n' ';'))"
    else
        fail "$name (rc=$rs, idle rc=$ri: $(echo "$s" | tail -n 5 | tr '\n' ';'))"
    fi
}

test_dyn_monitor() {
    name=dyn-monitor-heartbeat-seq
    # A listener that decodes and prints every frame on the bus (about 700 a
    # second from the node): on the controller's CPU a sanitized build in the
    # emulator read only a few hundred of them in 1.5 s (2 to 4 heartbeats),
    # so it runs on the other CPU (RT_APART, as the watchdog test's client).
    DYN_RT=$RT_APART
    dyn monitor --iface "$IFACE" --duration 1.5
    DYN_RT=$RT
    seqs=$(echo "$OUT" | grep -i 'heartbeat' | grep -o 'HbSeq[=: ]*[0-9]*' | grep -o '[0-9]*$')
    n=$(echo "$seqs" | grep -c .)
    gaps=$(echo "$seqs" | awk 'NR > 1 && $1 != (prev + 1) % 256 { g++ } { prev = $1 } END { print g + 0 }')
    # A line not decoded cleanly: can_describe()'s words for it, or the
    # printer's "!" after an out-of-range value.
    unknown=$(echo "$OUT" | grep -cE 'unknown command id|wrong length|not a Sparky|remote request|error frame|!')
    if [ $RC -eq 0 ] && [ "$n" -ge 5 ] && [ "$gaps" -eq 0 ] && [ "$unknown" -eq 0 ]; then
        pass "$name (sparky-dyn can monitor 1.5 s: $(echo "$OUT" | grep -c .) frames decoded, $n heartbeats, HbSeq $(echo "$seqs" | head -n 1)..$(echo "$seqs" | tail -n 1) without a gap; e.g. $(echo "$OUT" | grep -i -m 1 heartbeat))"
    else
        fail "$name (rc=$RC, $(echo "$OUT" | grep -c .) lines, $n heartbeats, $gaps gaps, $unknown not decoded: $(echo "$OUT" | grep -m 3 -E 'unknown command id|wrong length|not a Sparky|remote request|error frame|!' | tr '\n' ';') first lines: $(echo "$OUT" | head -n 2 | tr '\n' ';'))"
    fi
}

# monitor --node: the running node's frames under its id, nothing under
# another (no other node is on this bus).
test_dyn_monitor_node() {
    name=dyn-monitor-node-filter
    other=$((NODE % 63 + 1))
    DYN_RT=$RT_APART
    dyn monitor --iface "$IFACE" --node "$NODE" --duration 1
    r1=$RC mine=$(echo "$OUT" | grep -c .) hb=$(echo "$OUT" | grep -c "node=$NODE Heartbeat")
    strangers=$(echo "$OUT" | grep -v "node=$NODE \|node=0 EstopBroadcast" | grep -c .)
    dyn monitor --iface "$IFACE" --node "$other" --duration 1
    r2=$RC theirs=$(echo "$OUT" | grep -c .)
    DYN_RT=$RT
    if [ $r1 -eq 0 ] && [ "$hb" -ge 3 ] && [ "$strangers" -eq 0 ] && [ $r2 -eq 0 ] && [ "$theirs" -eq 0 ]; then
        pass "$name (monitor --node $NODE 1 s: $mine frames, $hb heartbeats, none of another node; --node $other: $theirs frames)"
    else
        fail "$name (--node $NODE rc=$r1: $mine frames, $hb heartbeats, $strangers of another node; --node $other rc=$r2: $theirs frames: $(echo "$OUT" | head -n 2 | tr '\n' ';'))"
    fi
}

test_dyn_log() {
    name=dyn-log-candump-format
    rm -f "$WORK/dyn.log"
    dyn log --iface "$IFACE" --output "$WORK/dyn.log" --duration 1
    lines=$(grep -c . "$WORK/dyn.log" 2>/dev/null)
    badfmt=$(grep -cvE '^\([0-9]+\.[0-9]{6}\) [a-z0-9]+ [0-9A-F]{3}#[0-9A-F]*$' "$WORK/dyn.log" 2>/dev/null)
    dec=$("$DYN" can decode --strict --input "$WORK/dyn.log" 2>&1)
    rd=$?
    if [ $RC -eq 0 ] && [ "${lines:-0}" -ge 10 ] && [ "$badfmt" -eq 0 ] && [ $rd -eq 0 ]; then
        pass "$name (sparky-dyn can log 1 s: $lines lines in candump -L format; sparky-dyn can decode --strict reads them back; sent to the host for cantools)"
        sed 's/^/@@C dynlog /' "$WORK/dyn.log"
    else
        fail "$name (rc=$RC, $lines lines, $badfmt not in candump -L format, decode rc=$rd: $(echo "$dec" | tail -n 2 | tr '\n' ';'); $(head -n 2 "$WORK/dyn.log" 2>/dev/null | tr '\n' ';'))"
    fi
}

# A receive error part-way through a capture (its interface taken down):
# the frames read until then are kept in FILE, no temporary file is left,
# and the status is 1 with a message saying so.  On its own vcan, so the
# node on $IFACE is not disturbed.
test_dyn_log_receive_error() {
    name=dyn-log-keeps-frames-on-receive-error
    dev=sdlog0
    if ! ip link add dev "$dev" type vcan 2>/dev/null || ! ip link set up "$dev"; then
        notrun "$name (cannot create a second vcan, $dev)"
        ip link del "$dev" 2>/dev/null
        return
    fi
    log="$WORK/dyn-rxerr.log"
    rm -f "$log" "$log".tmp*
    "$DYN" can log --iface "$dev" --output "$log" --duration 30 > "$WORK/dyn-rxerr.out" 2>&1 &
    pid=$!
    # The temporary file is made after the socket is bound: frames sent
    # from then on reach the capture.
    n=0
    while [ "$n" -lt 100 ] && ! ls "$log".tmp* > /dev/null 2>&1; do
        sleep 0.1
        n=$((n + 1))
    done
    sent=0
    for f in 123#01 124#0203 125#040506; do
        cansend "$dev" "$f" && sent=$((sent + 1))
    done
    sleep 0.5
    ip link set down "$dev"
    t0=$(uptime_cs)
    wait "$pid"
    rc=$?
    took=$(elapsed "$t0")
    ip link del "$dev" 2>/dev/null
    err=$(cat "$WORK/dyn-rxerr.out")
    ids=$(sed -n 's/^([0-9.]*) sdlog0 \([0-9A-F#]*\)$/\1/p' "$log" 2>/dev/null | tr '\n' ' ')
    left=$(ls "$log".tmp* 2>/dev/null | wc -l)
    if [ "$sent" -eq 3 ] && [ "$rc" -eq 1 ] && [ "$ids" = "123#01 124#0203 125#040506 " ] && [ "$left" -eq 0 ] &&
        echo "$err" | grep -q 'stopped early by a receive error; the 3 frame(s) read before it are in'; then
        pass "$name (interface down after 3 frames: status 1 in $took, the 3 frames kept in FILE, no temporary file left: $(oneline "$err"))"
    else
        fail "$name (sent $sent, rc=$rc after $took, frames kept: '$ids', $left temporary file(s) left: $(oneline "$err"))"
    fi
}

# keyvals FILE: "key=value" of a parameter file's lines, space-separated (comments dropped).
keyvals() { sed -n 's/^\([A-Za-z_0-9]*\) = \([^ #]*\).*/\1=\2/p' "$1" | tr '\n' ' ' | sed 's/ $//'; }
# pload FILE: param load of FILE; its status in $RC, its output on one line in $LINE.
pload() {
    dyn param load --timeout "$PARAM_WAIT" --iface "$IFACE" --node "$NODE" --input "$1"
    LINE=$(oneline "$OUT")
}
# pdump: param dump to standard output; its status in $RC, its key=value list in $KV.
pdump() {
    dyn param dump --timeout "$PARAM_WAIT" --iface "$IFACE" --node "$NODE"
    echo "$OUT" > "$WORK/dump.params"
    KV=$(keyvals "$WORK/dump.params")
}

# param dump, then load of a changed set that the node accepts only in one
# order (a smaller box: l_L must shrink before e_y), dump again, an invalid
# file refused before any frame, and the first dump loaded back (the other
# order): the node's model is back where it was at the end.
test_dyn_param_dump_load() {
    name=dyn-param-dump-load
    fc idle > /dev/null 2>&1
    p0="$WORK/node0.params"
    rm -f "$p0" "$WORK/dump.params" "$WORK/small.params" "$WORK/bad.params"
    dyn param dump --timeout "$PARAM_WAIT" --iface "$IFACE" --node "$NODE" --output "$p0"
    r0=$RC
    kv0=$(keyvals "$p0" 2>/dev/null)
    n0=$(echo "$kv0" | wc -w)
    "$DYN" eval --params "$p0" > /dev/null 2>&1
    re=$?
    sed -e 's/^e_y = .*/e_y = 0.1/' -e 's/^l_L = .*/l_L = 0.04/' "$p0" > "$WORK/small.params"
    pload "$WORK/small.params"
    r1=$RC l1=$LINE
    pdump
    r2=$RC kv1=$KV
    kvs=$(keyvals "$WORK/small.params")
    sed -e 's/^l_L = .*/l_L = 0.3/' "$p0" > "$WORK/bad.params"
    pload "$WORK/bad.params"
    r3=$RC l3=$LINE
    pload "$p0"
    r4=$RC l4=$LINE
    pdump
    r5=$RC kv2=$KV
    l1want="l_L: [0-9.]* -> 0.04;e_y: [0-9.]* -> 0.1;node $NODE: 2 parameter(s) written, 13 already as in"
    l4want="e_y: 0.1 -> [0-9.]*;l_L: 0.04 -> [0-9.]*;node $NODE: 2 parameter(s) written, 13 already as in"
    if [ $r0 -eq 0 ] && [ "$n0" -eq 15 ] && [ $re -eq 0 ] && [ $r1 -eq 0 ] && echo "$l1" | grep -q "^$l1want" &&
        [ $r2 -eq 0 ] && [ "$kv1" = "$kvs" ] && [ $r3 -eq 2 ] && echo "$l3" | grep -q 'the node would refuse this set' &&
        [ $r4 -eq 0 ] && echo "$l4" | grep -q "^$l4want" && [ $r5 -eq 0 ] && [ "$kv2" = "$kv0" ]; then
        pass "$name (dump: $kv0; sparky-dyn eval --params takes it; load of a smaller box: $l1; dumped back as written; l_L = 0.3 refused before the bus (rc 2); the first dump loaded back: $l4)"
    else
        fail "$name (dump rc=$r0, $n0 keys: '$kv0'; eval --params rc=$re; load rc=$r1: '$l1'; dump rc=$r2: '$kv1' want '$kvs'; bad rc=$r3: '$l3'; restore rc=$r4: '$l4'; dump rc=$r5: '$kv2')"
    fi
}

# param load of the gains file `sparky-dyn gains` writes (for the node's
# model, dumped, at its tick rate): K_x .. K_phi_dot written and read
# back, a second load writes
# nothing, a file for another rate is refused (status 1) before any write;
# the gains back to 0 (the default) at the end.
test_dyn_gains_load() {
    name=dyn-gains-load
    fc idle > /dev/null 2>&1
    g="$WORK/node.gains" g2="$WORK/other.gains" z="$WORK/zero.gains"
    pdump
    "$DYN" gains -q --params "$WORK/dump.params" --rate-hz "$FW_RATE" -o "$g" > "$WORK/gains.err" 2>&1
    rg=$?
    "$DYN" gains -q --params "$WORK/dump.params" --rate-hz $((FW_RATE / 2)) -o "$g2" >> "$WORK/gains.err" 2>&1
    rg2=$?
    printf 'rate_Hz = %s\nK_x = 0\nK_v = 0\nK_phi = 0\nK_phi_dot = 0\n' "$FW_RATE" > "$z"
    pload "$g"
    r1=$RC l1=$LINE
    pload "$g"
    r2=$RC l2=$LINE
    dyn param get --timeout "$PARAM_WAIT" --iface "$IFACE" --node "$NODE" --name K_phi
    r3=$RC got=$(echo "$OUT" | sed -n 's/^K_phi = \([^ ]*\).*/\1/p')
    want=$(sed -n 's/^K_phi = \([^ ]*\).*/\1/p' "$g")
    close=$(awk -v a="$got" -v b="$want" 'BEGIN { d = a - b; if (d < 0) d = -d; m = b < 0 ? -b : b; print (a != "" && d <= 1e-6 * m) ? 1 : 0 }')
    pload "$g2"
    r4=$RC l4=$LINE
    pload "$z"
    r5=$RC l5=$LINE
    l1want="K_x: 0 -> [-0-9.e]*;K_v: 0 -> [-0-9.e]*;K_phi: 0 -> [-0-9.e]*;K_phi_dot: 0 -> [-0-9.e]*;node $NODE: 4 gain(s) written, 0 already as in"
    if [ $rg -eq 0 ] && [ $rg2 -eq 0 ] && [ $r1 -eq 0 ] && echo "$l1" | grep -q "^$l1want" && [ $r2 -eq 0 ] &&
        echo "$l2" | grep -q "^node $NODE: 0 gain(s) written, 4 already as in" && [ $r3 -eq 0 ] && [ "$close" = 1 ] &&
        [ $r4 -eq 1 ] && echo "$l4" | grep -q "is not node $NODE's tick_hz $FW_RATE" && [ $r5 -eq 0 ] &&
        echo "$l5" | grep -q "node $NODE: 4 gain(s) written"; then
        pass "$name (load of sparky-dyn gains --rate-hz $FW_RATE: $l1; again: $l2; K_phi read back $got; another rate: $l4; zeros: $l5)"
    else
        fail "$name (gains rc=$rg/$rg2 '$(oneline "$(cat "$WORK/gains.err")")'; load rc=$r1 '$l1'; again rc=$r2 '$l2'; get rc=$r3 '$got' want '$want'; other rate rc=$r4 '$l4'; zeros rc=$r5 '$l5')"
    fi
}

# param save / erase (ParamSave, ParamErase): the node under test has no
# store (no_store, status 1); a second sparky-fw on node 3 with
# --param-file saves, refuses a save while ACTIVE, and erases.
test_dyn_param_store() {
    name=dyn-param-save-erase
    pf="$WORK/dyn-params.bin"
    rm -f "$pf"
    dyn param save --iface "$IFACE" --node "$NODE"
    r0=$RC
    o0=$(oneline "$OUT")
    boot_reply 079 --node 3 --param-file "$pf"
    dyn param save --iface "$IFACE" --node 3
    r1=$RC
    o1=$(oneline "$OUT")
    dyn param set --timeout "$PARAM_WAIT" --iface "$IFACE" --node 3 --name watchdog_s --value 5
    rw=$RC
    dyn send --iface "$IFACE" --node 3 --mode torque --setpoint 1 --theta 1.4 --phi 0
    ra=$RC
    dyn param save --iface "$IFACE" --node 3
    r2=$RC
    o2=$(oneline "$OUT")
    dyn send --iface "$IFACE" --node 3 --mode idle
    dyn param erase --iface "$IFACE" --node 3
    r3=$RC
    o3=$(oneline "$OUT")
    stop_sp
    if [ $r0 -eq 1 ] && echo "$o0" | grep -q 'no_store' && [ $r1 -eq 0 ] &&
        echo "$o1" | grep -q '^node 3: param save: ok (copy 1, valid copies: 1)' &&
        [ $rw -eq 0 ] && [ $ra -eq 0 ] && [ $r2 -eq 1 ] && echo "$o2" | grep -q 'wrong_state.*ACTIVE' &&
        [ $r3 -eq 0 ] && echo "$o3" | grep -q '^node 3: param erase: ok (valid copies: 0'; then
        pass "$name (no store: $o0; save: $o1; while ACTIVE: $o2; erase: $o3)"
    else
        fail "$name (no store rc=$r0 '$o0'; save rc=$r1 '$o1'; watchdog rc=$rw, torque rc=$ra; ACTIVE save rc=$r2 '$o2'; erase rc=$r3 '$o3')"
    fi
}

test_dyn_version
test_dyn_param
test_dyn_param_dump_load
test_dyn_gains_load
test_dyn_param_store
test_dyn_send
test_dyn_monitor
test_dyn_monitor_node
test_dyn_log
test_dyn_log_receive_error
