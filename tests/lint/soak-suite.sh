#!/bin/sh
# soak-suite.sh - the soak test body: runs ON the vcan bus (in the vcan
# harness's VM, or on a host whose kernel has vcan), POSIX sh / busybox.
#
#   IFACE=vcan0 TOOLS=DIR SPARKY_FW=PATH SOAK_SECONDS=600 WORK=DIR sh soak-suite.sh
#
# sparky-fw runs as node 1 at 1 kHz; fw-client (tests/vcan) streams torque
# Commands at 1 kHz for SOAK_SECONDS with reply-on-command, while cangen
# loads the bus with two other nodes' frames (background traffic, 200 Hz each by default,
# random payloads) and a sampler reads sparky-fw's resident memory (Rss of
# /proc/PID/smaps_rollup) every 10 s.
# Results, as PASS:/FAIL:/INFO: lines, then "N passed, N failed":
#   soak-stream    every Command answered (zero lost), no telemetry or
#                  heartbeat gap, no fault; latency median/p99/max reported
#                  (fw-client's figures; its stricter rate and bound checks are
#                  reported as INFO lines);
#   soak-memory    Rss flat after the first minute (growth <= SOAK_RSS_SLACK_KB,
#                  default 64 kB), first/last/max samples reported;
#   soak-alive     sparky-fw still running at the end and exits on SIGTERM.
set -u
IFACE=${IFACE:-vcan0}
TOOLS=${TOOLS:?TOOLS (the harness programs) is required}
SPARKY_FW=${SPARKY_FW:?SPARKY_FW (the firmware port) is required}
SOAK_SECONDS=${SOAK_SECONDS:-600}
SLACK_KB=${SOAK_RSS_SLACK_KB:-64}
WORK=${WORK:-/tmp/soak}
NODE=1
mkdir -p "$WORK"
pass=0 fail=0
ok() { echo "PASS: $*"; pass=$((pass + 1)); }
bad() { echo "FAIL: $*"; fail=$((fail + 1)); }
fc() { "$TOOLS/fw-client" "$@" --iface "$IFACE" --node "$NODE"; }

"$SPARKY_FW" --iface "$IFACE" --node "$NODE" --rate 1000 > "$WORK/fw.log" 2>&1 &
fw=$!
n=0
until fc version > /dev/null 2>&1; do
    n=$((n + 1))
    if [ $n -gt 50 ] || ! kill -0 $fw 2> /dev/null; then
        bad "soak-start (sparky-fw does not answer: $(head -c 300 "$WORK/fw.log"))"
        echo "$pass passed, $fail failed"
        exit 1
    fi
    sleep 0.1
done
echo "INFO: soak: sparky-fw pid $fw on $IFACE, $SOAK_SECONDS s"

# Background traffic: node 10's Command id (0x143) and node 20's ParamGet
# (0x286), random data, SOAK_GAP_MS (default 5 ms) between frames of each.
GAP_MS=${SOAK_GAP_MS:-5}
cangen "$IFACE" -g "$GAP_MS" -I 143 -L 8 -D r > /dev/null 2>&1 &
g1=$!
cangen "$IFACE" -g "$GAP_MS" -I 286 -L 8 -D r > /dev/null 2>&1 &
g2=$!

# Memory sampler.
: > "$WORK/rss.txt"
(
    t=0
    while kill -0 $fw 2> /dev/null; do
        # smaps_rollup walks the page tables; VmRSS in status is a cached
        # per-task counter, too coarse for a process this small.
        rss=$(awk '/^Rss:/ { print $2 }' /proc/$fw/smaps_rollup 2> /dev/null)
        [ -n "$rss" ] || rss=$(awk '/^VmRSS:/ { print $2 }' /proc/$fw/status 2> /dev/null)
        [ -n "$rss" ] && echo "$t $rss" >> "$WORK/rss.txt"
        [ $t = 0 ] && echo "INFO: soak: sparky-fw at start: $(grep -E '^(Rss|Pss|Anonymous):' /proc/$fw/smaps_rollup | tr -s ' \t' ' ' | tr '\n' ';')$(grep -E '^VmSize' /proc/$fw/status | tr -s ' \t' ' ')"
        sleep 10
        t=$((t + 10))
    done
) &
sampler=$!

out=$(fc stream --rate-hz 1000 --duration-ms $((SOAK_SECONDS * 1000)) --bound-ms 50 2>&1)
rc=$?
kill $g1 $g2 2> /dev/null
line=$(echo "$out" | grep '^fw-client stream:' | grep 'sent=' | sed 's/^fw-client stream: //')
# The soak's criteria: every Command answered (lost=0), no telemetry or
# heartbeat gap, no fault.  fw-client's stricter checks (rate kept, every
# answer within the bound, no frame rejected) are reported, not required:
# a TCG VM stalls now and then, and a stall turns background frames into
# counted overruns.
field() { echo "$line" | tr ' ' '\n' | sed -n "s/^$1=//p" | head -n 1; }
lost=$(field lost) gaps=$(field tlm_gaps) hbg=$(field hb_gaps) faults=$(field faults)
if [ -n "$line" ] && [ "$lost" = 0 ] && [ "$gaps" = 0 ] && [ "$hbg" = 0 ] && [ "$faults" = 0 ]; then
    ok "soak-stream (zero lost Commands; $line)"
elif [ $rc -eq 3 ]; then
    # fw-client's exit 3: the machine stopped the client itself (for longer
    # than the watchdog, typically); the firmware then faults as it must.
    bad "soak-stream (INCONCLUSIVE: the machine stalled the client; rerun on an idle machine; $line)"
else
    bad "soak-stream ($line)"
fi
echo "$out" | grep -e FAIL -e 'does not count' | sed 's/^fw-client stream: \(FAIL \)\{0,1\}/INFO: soak: fw-client says: /'

# Memory: compare every sample after the first minute with the one at 60 s.
kill $sampler 2> /dev/null
mem=$(awk -v slack="$SLACK_KB" '
    NR == 1 { first = $2 }
    { last = $2; if ($2 > max) max = $2; n++ }
    $1 >= 60 && base == "" { base = $2 }
    END {
        if (n < 2 || base == "") { print "few"; exit }
        grow = max - base
        printf "%s first %d kB, at 60 s %d kB, last %d kB, max %d kB, %d samples\n",
            (grow <= slack ? "flat" : "grows"), first, base, last, max, n
    }' "$WORK/rss.txt")
case "$mem" in
flat*) ok "soak-memory (Rss ${mem#flat })" ;;
grows*) bad "soak-memory (Rss ${mem#grows }: more than $SLACK_KB kB growth after the first minute)" ;;
*) bad "soak-memory (too few samples: run longer than 70 s)" ;;
esac

if kill -0 $fw 2> /dev/null; then
    kill -TERM $fw
    n=0
    while kill -0 $fw 2> /dev/null && [ $n -lt 30 ]; do
        sleep 0.1
        n=$((n + 1))
    done
    if kill -0 $fw 2> /dev/null; then
        bad "soak-alive (sparky-fw ignored SIGTERM)"
        kill -KILL $fw 2> /dev/null
    else
        ok "soak-alive (sparky-fw ran the whole soak and exited on SIGTERM)"
    fi
else
    bad "soak-alive (sparky-fw died: $(tail -n 5 "$WORK/fw.log" | tr '\n' ';'))"
fi
echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
