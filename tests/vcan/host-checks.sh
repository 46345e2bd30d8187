# host-checks.sh - checks run on the host after the suite, sourced by run.sh
# (bash).  Reads the captures the suite sent back as "@@C <name> <line>"
# lines of $LOG and adds PASS/FAIL lines (and counts) of its own.

# Every frame of a capture decodes with data/sparky.dbc: no unknown id, no
# wrong length, no decoding error.
# host_check_decode CAPTURE TEST: decode the capture CAPTURE as test TEST.
host_check_decode() {
    local capname=$1 name=$2 cap="$VCAN_DIR/$1.log" dec="$VCAN_DIR/$1.decoded"
    sed -n "s/^@@C $capname //p" "$LOG" > "$cap"
    local frames
    frames=$(grep -c '#' "$cap")
    if [ "$frames" -eq 0 ]; then
        echo "FAIL: $name (the capture is empty)"
        failed=$((failed + 1))
        return
    fi
    if [ -z "$VENV_PY" ] || ! "$VENV_PY" -c 'import cantools' 2> /dev/null; then
        echo "FAIL: $name (no python with cantools at '$VENV_PY')"
        failed=$((failed + 1))
        return
    fi
    if ! "$VENV_PY" -m cantools decode --single-line "$DBC" < "$cap" > "$dec" 2>&1; then
        echo "FAIL: $name (cantools decode failed: $(tail -n 3 "$dec" | tr '\n' ' '))"
        failed=$((failed + 1))
        return
    fi
    # A decoded line reads "(ts) iface ID#DATA :: Name(signals...)".
    local good bad names
    good=$(grep -cE ' :: [A-Za-z][A-Za-z0-9_]*\(' "$dec")
    bad=$(grep -vE ' :: [A-Za-z][A-Za-z0-9_]*\(' "$dec" | grep -c .)
    names=$(sed -n 's/.* :: \([A-Za-z][A-Za-z0-9_]*\)(.*/\1/p' "$dec" | sort | uniq -c | awk '{printf "%s%s=%s", sep, $2, $1; sep=","}')
    if [ "$bad" -eq 0 ] && [ "$good" -eq "$frames" ]; then
        echo "PASS: $name ($frames frames decoded with $(basename "$DBC"), none unknown: $names)"
        passed=$((passed + 1))
    else
        echo "FAIL: $name ($bad of $frames lines not decoded, e.g.: $(grep -vE ' :: [A-Za-z][A-Za-z0-9_]*\(' "$dec" | head -n 3 | tr '\n' '|'))"
        failed=$((failed + 1))
    fi
}

# The node's clock in each telemetry group (TelemetryStatus.UptimeMs), as
# cantools decodes it from the capture of one sparky-fw run: never goes
# back (two groups may share a millisecond at high rates), and advances.
# host_check_telemetry_uptime CAPTURE TEST (after host_check_decode CAPTURE).
host_check_telemetry_uptime() {
    local dec="$VCAN_DIR/$1.decoded" name=$2 res
    if [ ! -s "$dec" ]; then
        echo "FAIL: $name (no decoded capture)"
        failed=$((failed + 1))
        return
    fi
    res=$(sed -n 's/.* :: TelemetryStatus(.*UptimeMs: \([0-9][0-9]*\) ms).*/\1/p' "$dec" | awk '
        NR == 1 { first = $1 }
        NR > 1 && $1 < prev { back++ }
        { prev = $1 }
        END { printf "%d %d %d %d\n", NR, back + 0, first + 0, prev + 0 }')
    set -- $res
    if [ "$1" -ge 2 ] && [ "$2" -eq 0 ] && [ "$4" -gt "$3" ]; then
        echo "PASS: $name ($1 TelemetryStatus frames, UptimeMs from $3 to $4 ms, never going back)"
        passed=$((passed + 1))
    else
        echo "FAIL: $name ($1 TelemetryStatus frames, $2 steps back, UptimeMs from $3 to $4 ms)"
        failed=$((failed + 1))
    fi
}

host_checks() {
    # candump's capture of the basic firmware tests.
    host_check_decode candump candump-cantools-decode
    host_check_telemetry_uptime candump telemetry-uptime-on-the-bus
    # sparky-dyn can log's file: candump's format, so cantools reads it too.
    if grep -q '^PASS: dyn-log-candump-format' "$LOG"; then
        host_check_decode dynlog dyn-log-cantools-decode
    fi
}
