#!/usr/bin/env bash
# test_fw_cli.sh SPARKY_FW - the Linux port's command line and its error
# paths that need no CAN bus.  Prints one line per test and
# "N passed, N failed".
set -u
FW=$1
pass=0 fail=0
ok() { echo "ok: $*"; pass=$((pass + 1)); }
ko() { echo "FAIL: $*"; fail=$((fail + 1)); }
expect() {
  local rc=$1 pat=$2 name=$3
  shift 4
  local out got
  out=$(timeout 10 "$FW" "$@" 2>&1)
  got=$?
  if [ "$got" -eq "$rc" ] && echo "$out" | grep -Eq -- "$pat"; then ok "$name"; else ko "$name (rc=$got, want $rc; output: $(echo "$out" | head -c 300))"; fi
}
expect 0 "usage: sparky-fw --iface IFACE --node N" "--help" -- --help
expect 0 "^sparky-fw 1\.5\.0 \(protocol 1\.5, build [0-9a-f]{6}\)" "--version" -- --version
expect 2 "--iface and --node are required" "no arguments" --
expect 2 "--node: '0' is not a whole number in \[1, 63\]" "node 0" -- --iface vcan0 --node 0
expect 2 "--node: '1.5' is not a whole number" "fractional node" -- --iface vcan0 --node 1.5
# Whole numbers in digits, numbers decimal, as in sparky-dyn.
expect 2 "--node: '1e0' is not a whole number in \[1, 63\] \(in digits\)" "node 1e0 (digits only)" -- --iface vcan0 --node 1e0
expect 2 "--rate: '0x10' is not a whole number in \[1, 10000\]" "rate 0x10 (digits only)" -- --iface vcan0 --node 1 --rate 0x10
expect 2 "--watchdog-s: '0x1p-3' is not a number in \[0.001, 60\]" "a hexadecimal float refused" -- --iface vcan0 --node 1 --watchdog-s 0x1p-3
# --option=VALUE, as sparky-dyn takes it.
expect 2 "--node: '0' is not a whole number" "--node=VALUE is read" -- --iface=vcan0 --node=0
expect 2 "option '--node' given twice" "--node and --node=V given twice" -- --iface vcan0 --node 1 --node=2
expect 2 "--quiet takes no value" "a flag with =VALUE" -- --quiet=1
expect 2 "unknown option '--nod=1'" "a prefix with =VALUE is unknown" -- --iface vcan0 --nod=1
expect 2 "unexpected argument 'extra'" "a stray argument" -- --iface vcan0 --node 1 extra
expect 2 "--rate: missing value" "an option without its value" -- --iface vcan0 --node 1 --rate
expect 2 "--rate: '20000' is not a whole number in \[1, 10000\]" "rate too high" -- --iface vcan0 --node 1 --rate 20000
expect 2 "rates must not exceed --rate" "telemetry faster than the tick" -- --iface vcan0 --node 1 --rate 100 --telemetry-hz 200
expect 2 "--telemetry-hz: '0.05' is neither 0 \(off\) nor in \[0.1, 10000\]" "telemetry between off and 0.1 Hz" -- --iface vcan0 --node 1 --telemetry-hz 0.05
expect 2 "neither zero nor ramp" "bad timeout action" -- --iface vcan0 --node 1 --timeout-action coast
expect 2 "unknown option '--frob'" "unknown option" -- --iface vcan0 --node 1 --frob x
expect 2 "--watchdog-s: 'abc' is not a number" "watchdog not a number" -- --iface vcan0 --node 1 --watchdog-s abc
expect 2 "--iface: 'waytoolonganame0' is not a network interface name" "an interface name over 15 characters" -- --iface waytoolonganame0 --node 1
expect 2 "--iface: '' is not a network interface name" "an empty interface name" -- --iface "" --node 1
expect 2 "--iface: 'can/0' is not a network interface name" "a '/' in the interface name" -- --iface can/0 --node 1
expect 2 "option '--rate' given twice" "an option given twice" -- --iface vcan0 --node 1 --rate 1000 --rate 500
expect 2 "option '--reply-on-command' given twice" "a flag given twice" -- --iface vcan0 --node 1 --reply-on-command --reply-on-command
# The tick source (--tick sync: one tick per Sync of a simulated bench).
expect 2 "--tick: 'bus' is neither clock nor sync" "a tick source neither clock nor sync" -- --iface vcan0 --node 1 --tick bus
expect 2 "--sync-timeout-ms needs --tick sync" "a Sync timeout without --tick sync" -- --iface vcan0 --node 1 --sync-timeout-ms 500
expect 2 "--sync-timeout-ms needs --tick sync" "a Sync timeout with --tick clock" -- --iface vcan0 --node 1 --tick clock --sync-timeout-ms 500
expect 2 "--sync-timeout-ms: '0' is not a whole number in \[1, 60000\]" "a Sync timeout of 0" -- --iface vcan0 --node 1 --tick sync --sync-timeout-ms 0
expect 2 "--sync-timeout-ms: '1.5' is not a whole number" "a fractional Sync timeout" -- --iface vcan0 --node 1 --tick sync --sync-timeout-ms 1.5
expect 2 "option '--tick' given twice" "--tick given twice" -- --iface vcan0 --node 1 --tick sync --tick clock
expect 0 "--tick SOURCE" "--help names --tick" -- --help
expect 2 "--sensor-max-age-ticks: '0' is not a whole number in \[1, 1000\]" "a stale bound of 0 ticks" -- --iface vcan0 --node 1 --sensor-max-age-ticks 0
expect 2 "--sensor-max-age-ticks: '1001' is not a whole number in \[1, 1000\]" "a stale bound over 1000 ticks" -- --iface vcan0 --node 1 --sensor-max-age-ticks 1001
# An error is one line and a hint, not the whole usage text.
out=$(timeout 10 "$FW" --iface vcan0 --node 0 2>&1)
if [ "$(echo "$out" | wc -l)" -eq 2 ] && echo "$out" | tail -n 1 | grep -q "try 'sparky-fw --help'"; then
  ok "a usage error: the message and a hint (2 lines)"
else
  ko "a usage error should be the message and a hint: $(echo "$out" | head -c 300)"
fi
# Where the kernel has no CAN: a clear error and status 1 at once.  Where it
# has CAN but not this interface: a clear message, retries, and a clean stop
# at --duration (status 0).
out=$(timeout 10 "$FW" --iface=sparkytest0 --node=1 --duration=0.3 2>&1)
rc=$?
if [ $rc -eq 1 ] && echo "$out" | grep -q "no SocketCAN support"; then
  ok "no SocketCAN in this kernel: clear error, status 1"
elif [ $rc -eq 0 ] && echo "$out" | grep -q "no such interface" && echo "$out" | grep -q "stopped after"; then
  ok "missing interface: clear error, retried, clean stop"
else
  ko "missing CAN / interface (rc=$rc: $(echo "$out" | head -c 300))"
fi
# --param-file: created erased before the bus is opened (two 4096-byte
# slots of 0xFF), a file of another size refused, no --node without a saved
# boot_node_id refused, an unwritable place said.
pf=$(mktemp -d)
expect 2 "no --node, and $pf/p.bin has no saved boot_node_id" "--param-file without --node nor a saved id" -- --iface vcan0 --param-file "$pf/p.bin"
if [ "$(wc -c < "$pf/p.bin")" -eq 8192 ] && [ "$(tr -d '\377' < "$pf/p.bin" | wc -c)" -eq 0 ] && [ -z "$(ls "$pf" | grep -v '^p.bin$')" ]; then
  ok "--param-file: a missing file is created erased (8192 bytes of 0xFF, no temporary left)"
else ko "--param-file: created file: $(ls -l "$pf")"; fi
printf 'not a store' > "$pf/bad.bin"
expect 1 "not a parameter file \(8192 bytes expected\)" "--param-file of another size refused" -- --iface vcan0 --node 1 --param-file "$pf/bad.bin"
expect 1 "--param-file: $pf/none/p.bin: cannot create" "--param-file in a missing directory" -- --iface vcan0 --node 1 --param-file "$pf/none/p.bin"
rm -rf "$pf"
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
