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

host_checks() {
    # candump's capture of the basic firmware tests.
    host_check_decode candump candump-cantools-decode
    # sparky-dyn can log's file: candump's format, so cantools reads it too.
    if grep -q '^PASS: dyn-log-candump-format' "$LOG"; then
        host_check_decode dynlog dyn-log-cantools-decode
    fi
}
