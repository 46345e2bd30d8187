#!/usr/bin/env bash
# test_can_cli.sh SPARKY_DYN PYTHON DBC - end-to-end tests of the host tools
# (`sparky-dyn can ...`) that need no CAN bus: usage errors, the clear error where the kernel has no CAN
# (or the interface does not exist), the parameter table, and decoding of
# candump logs checked against cantools decoding the same log with the DBC.
# Prints one line per test and "N passed, N failed".
set -u
DYN=$1 PY=$2 DBC=$3
# T ARGS: sparky-dyn can ARGS
T() { "$DYN" can "$@"; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
pass=0 fail=0
ok() { echo "ok: $*"; pass=$((pass + 1)); }
ko() { echo "FAIL: $*"; fail=$((fail + 1)); }

# expect RC PATTERN NAME -- ARGS: exit status RC and PATTERN (grep -E) in stdout+stderr.
expect() {
  local rc=$1 pat=$2 name=$3
  shift 4
  local out got
  out=$(T "$@" 2>&1)
  got=$?
  if [ "$got" -eq "$rc" ] && echo "$out" | grep -Eq -- "$pat"; then ok "$name"; else ko "$name (rc=$got, want $rc; output: $(echo "$out" | head -c 300))"; fi
}

expect 2 "usage: sparky-dyn can" "no subcommand is a usage error" --
expect 0 "param get --iface" "help" -- --help
for sub in "param" "param get" "param set" "param list" "param save" "param erase" "send" "monitor" "log" "decode" "estop" "clear-faults" \
  "version"; do
  # shellcheck disable=SC2086 # the subcommand's words are meant to split
  expect 0 "^usage: sparky-dyn can" "$sub --help: the usage, status 0" -- $sub --help
done
expect 2 "unknown subcommand" "unknown subcommand" -- frobnicate
expect 2 "--iface is required" "send without --iface" -- send --node 1 --mode idle
expect 2 "not a whole number in \[1, 63\] \(in digits\)" "node out of range" -- send --iface vcan0 --node 64 --mode idle
# Whole numbers are digits, numbers decimal, as in the rest of sparky-dyn.
for v in 1e0 0x3 +3 " 3" 3.0; do
  expect 2 "--node: '.{1,3}' is not a whole number in \[1, 63\]" "node '$v' refused (digits only)" -- send --iface vcan0 --node "$v" --mode idle
done
expect 2 "--count: '1e3' is not a whole number in \[1, 1000000000000\]" "count 1e3 refused" -- monitor --iface vcan0 --count 1e3
expect 2 "--seq: '-0' is not a whole number in \[0, 255\]" "seq -0 refused" -- send --iface vcan0 --node 1 --mode idle --seq -0
expect 2 "--setpoint \(N\*m\): '0x1p0' is not a number" "a hexadecimal float setpoint refused" -- send --iface vcan0 --node 1 --mode torque --setpoint 0x1p0
expect 2 "--value: '0x10' is not a number" "a hexadecimal param value refused" -- param set --iface vcan0 --node 1 --name T_max --value 0x10
# --option=VALUE, as getopt_long takes it elsewhere in sparky-dyn.
expect 1 "no SocketCAN support|no such interface" "--option=VALUE forms accepted" -- send --iface=sparkytest0 --node=1 --mode=idle --seq=1
expect 2 "option '--node' given twice" "--node and --node=V given twice" -- send --iface vcan0 --node 1 --node=2 --mode idle
expect 2 "option '--strict' takes no value" "a flag with =VALUE" -- decode --strict=1 --input /dev/null
expect 2 "--iface: '' is not a network interface name" "--iface= (empty)" -- monitor --iface=
expect 2 "unknown option '--nod=1'" "a prefix with =VALUE is unknown" -- send --iface vcan0 --nod=1 --mode idle
expect 2 "not one of idle torque accel velocity" "bad mode" -- send --iface vcan0 --node 1 --mode fast
expect 2 "setpoint.*required" "torque without setpoint" -- send --iface vcan0 --node 1 --mode torque
expect 2 "not a number in \[-300, 300\]" "torque setpoint beyond the DBC range" -- send --iface vcan0 --node 1 --mode torque --setpoint 301
expect 2 "theta.*not a number" "theta beyond the DBC range" -- send --iface vcan0 --node 1 --mode torque --setpoint 1 --theta 0
# Each range is the DBC's signal range (data/sparky.dbc, through the generated code).
expect 2 "--setpoint \(m/s\^2\): '30.5' is not a number in \[-30, 30\]" "accel setpoint beyond the DBC range" -- send --iface vcan0 --node 1 --mode accel --setpoint 30.5
expect 2 "--theta \(rad\): '3.14' is not a number in \[0.002, 3.1396\]" "theta above the DBC range" -- send --iface vcan0 --node 1 --mode torque --setpoint 1 --theta 3.14
expect 2 "--phi \(rad\): '-1.6' is not a number in \[-1.5708, 1.5708\]" "phi below the DBC range" -- send --iface vcan0 --node 1 --mode torque --setpoint 1 --phi -1.6
expect 2 "--seq: '256' is not a whole number in \[0, 255\]" "seq beyond the DBC range" -- send --iface vcan0 --node 1 --mode idle --seq 256
expect 2 "--id: '256' is not a whole number in \[0, 255\]" "param id beyond the DBC range" -- param get --iface vcan0 --node 1 --id 256
# The command line is parsed as in the rest of sparky-dyn.
expect 2 "unexpected argument 'extra'" "a positional argument" -- send --iface vcan0 --node 1 --mode idle extra
expect 2 "unknown option '-q'" "a short option can does not take" -- decode -q --input /dev/null
expect 2 "option '--help' takes no value" "--help=1" -- monitor --help=1
expect 0 "^usage: sparky-dyn can" "-h: the usage" -- version -h
expect 0 "^usage: sparky-dyn can" "-h and --help together" -- decode -h --help
expect 2 "unknown name 'nope'" "param get unknown name" -- param get --iface vcan0 --node 1 --name nope
expect 2 "--value is required" "param set without value" -- param set --iface vcan0 --node 1 --name T_max
expect 2 "needs get, set, list, dump, load, save or erase" "param without operation" -- param
expect 0 "^13 +T_max +Nm" "param list has T_max" -- param list
expect 0 "^39 +node_id .*read-only" "param list has read-only node_id" -- param list
expect 2 "needs a value" "option without value" -- monitor --iface
expect 2 "--iface: 'waytoolonganame0' is not a network interface name" "an interface name over 15 characters" -- monitor --iface waytoolonganame0
expect 2 "--iface: '' is not a network interface name" "an empty interface name" -- monitor --iface ""
expect 2 "option '--node' given twice" "an option given twice" -- send --iface vcan0 --node 1 --node 2 --mode idle
expect 2 "option '--strict' given twice" "a flag given twice" -- decode --strict --strict --input /dev/null
expect 2 "--output is required" "log without --output" -- log --iface vcan0
expect 2 "--node: '64' is not a whole number in \[1, 63\]" "decode --node 64" -- decode --node 64 --input /dev/null
expect 2 "--node: '0' is not a whole number in \[1, 63\]" "monitor --node 0" -- monitor --iface vcan0 --node 0
expect 2 "log does not take --node" "log --node (candump filters do that)" -- log --iface vcan0 --node 1 --output x
# Conflicting or meaningless options: usage errors found before any socket
# is opened (so status 2 also where the kernel has no CAN, not 1).
expect 2 "param get: --name and --id exclude each other" "param get with --name and --id" -- param get --iface vcan0 --node 1 --name T_max --id 3
expect 2 "param set: --name and --id exclude each other" "param set with --name and --id" -- param set --iface vcan0 --node 1 --name T_max --id 13 --value 20
expect 2 "estop: --node and --all exclude each other" "estop with --all and --node" -- estop --iface vcan0 --all --node 1
expect 2 "send: --setpoint: --mode idle takes none" "send idle with a setpoint" -- send --iface vcan0 --node 1 --mode idle --setpoint 5
# The node takes none of these from an idle Command (docs/protocol.md).
for o in "--theta 1" "--phi 0.1" "--contact-mode lift-push" "--direction rest"; do
  # shellcheck disable=SC2086 # the option and its value are meant to split
  expect 2 "send: ${o%% *}: --mode idle takes none" "send idle with ${o%% *}" -- send --iface vcan0 --node 1 --mode idle $o
done
# Velocity mode (closed loop): --velocity in the DBC's range, none of the
# other modes' options (the node does not read them), and only it takes --velocity.
expect 0 "send --iface I --node N --mode idle\|torque\|accel\|velocity" "help lists --mode velocity" -- send --help
expect 2 "--velocity \(for --mode velocity\) is required" "velocity without --velocity" -- send --iface vcan0 --node 1 --mode velocity
expect 2 "--velocity \(m/s\): '5.5' is not a number in \[-5, 5\]" "velocity beyond the DBC range" -- send --iface vcan0 --node 1 --mode velocity --velocity 5.5
expect 2 "--velocity \(m/s\): 'nan' is not a number in \[-5, 5\]" "velocity NaN" -- send --iface vcan0 --node 1 --mode velocity --velocity nan
for o in "--setpoint 1" "--theta 1" "--phi 0.1" "--contact-mode lift-push" "--direction rest"; do
  # shellcheck disable=SC2086 # the option and its value are meant to split
  expect 2 "send: ${o%% *}: --mode velocity does not take it \(only torque and accel do\)" "send velocity with ${o%% *}" -- send --iface vcan0 --node 1 --mode velocity --velocity 0.1 $o
done
expect 2 "send: --velocity: --mode idle takes none \(only velocity does\)" "send idle with --velocity" -- send --iface vcan0 --node 1 --mode idle --velocity 0.1
expect 2 "send: --velocity: --mode torque does not take it \(only velocity does\)" "send torque with --velocity" -- send --iface vcan0 --node 1 --mode torque --setpoint 1 --velocity 0.1
expect 1 "no SocketCAN support|no such interface" "send velocity, valid: clear error without CAN" -- send --iface sparkytest0 --node 1 --mode velocity --velocity -0.2 --seq 1
# An option the subcommand does not take (each known to another one) is a
# usage error, not ignored.
expect 2 "estop does not take --setpoint" "estop with a setpoint" -- estop --iface vcan0 --node 1 --setpoint 5
expect 2 "param get does not take --value" "param get with a value" -- param get --iface vcan0 --node 1 --name T_max --value 3
expect 2 "param list does not take --node" "param list with a node" -- param list --node 3
expect 2 "decode does not take --iface" "decode with an interface" -- decode --input /dev/null --iface vcan0
expect 2 "monitor does not take --timeout" "monitor with a timeout" -- monitor --iface vcan0 --timeout 1
expect 2 "version does not take --clear-estop" "version with a flag of clear-faults" -- version --iface vcan0 --node 1 --clear-estop
expect 2 "send does not take --output" "send with an output file" -- send --iface vcan0 --node 1 --mode idle --output x
for v in nan NaN inf -inf 1e999 1e39; do
  expect 2 "--value: '$v' is not a finite number" "param set --value $v refused before the socket" -- param set --iface vcan0 --node 1 --name T_max --value "$v"
done

# param dump / load: the file is checked, and the output place, before the bus.
sed 's/^l_L *=.*/l_L = 0.3/' data/sparky.params > "$tmp/offface.params"
sed 's/^T_max *=.*/T_max = 400/' data/sparky.params > "$tmp/tmax.params"
sed 's/^T_max *=.*/T_max = lots/' data/sparky.params > "$tmp/syntax.params"
expect 2 "--input is required" "param load without --input" -- param load --iface vcan0 --node 1
expect 2 "param load: .*offface.params: the node would refuse this set: contact height l_L" "param load of an invalid set, before the bus" -- param load --iface vcan0 --node 1 --input "$tmp/offface.params"
expect 2 "param load: .*tmax.params: T_max = 400 is beyond the node's limits \[-1e\+06, 300\]" "param load beyond the node's limits, before the bus" -- param load --iface vcan0 --node 1 --input "$tmp/tmax.params"
expect 2 "param load: .*syntax.params.*T_max" "param load of a malformed file" -- param load --iface vcan0 --node 1 --input "$tmp/syntax.params"
expect 2 "param dump: $tmp: is a directory" "param dump to a directory, before the bus" -- param dump --iface vcan0 --node 1 --output "$tmp"
expect 2 "param dump does not take --input" "param dump with --input" -- param dump --iface vcan0 --node 1 --input x
expect 2 "param load does not take --output" "param load with --output" -- param load --iface vcan0 --node 1 --input x --output y
expect 0 "param dump --iface I --node N \[--output FILE\]" "help lists param dump" -- param --help
expect 2 "'frob' is not get, set, list, dump, load, save or erase" "param with an unknown operation" -- param frob
# param save / erase: ParamSave / ParamErase, checked before the bus.
expect 0 "param save --iface I --node N \[--timeout S \(5\)\]" "help lists param save" -- param --help
expect 0 "param erase --iface I --node N \[--timeout S \(5\)\]" "help lists param erase" -- param --help
expect 2 "--node is required" "param save without --node" -- param save --iface vcan0
expect 2 "--iface is required" "param erase without --iface" -- param erase --node 1
expect 2 "param save does not take --name" "param save with --name" -- param save --iface vcan0 --node 1 --name T_max
expect 2 "param erase does not take --value" "param erase with --value" -- param erase --iface vcan0 --node 1 --value 3
expect 2 "--timeout: '0' is not a number in \[0.001, 3600\]" "param save --timeout 0" -- param save --iface vcan0 --node 1 --timeout 0
expect 2 "unexpected argument 'now'" "param erase with a positional argument" -- param erase --iface vcan0 --node 1 now
expect 1 "no SocketCAN support|no such interface" "param dump: clear error, no file left" -- param dump --iface sparkytest0 --node 1 --output "$tmp/never.params"
expect 1 "no SocketCAN support|no such interface" "param load of a valid file: clear error" -- param load --iface sparkytest0 --node 1 --input data/sparky.params
# param load of a gains file (sparky-dyn gains): checked before the bus as a parameter file is.
"$DYN" gains -q -o "$tmp/node.gains"
sed 's/^K_v *=.*/K_v = 2e6/' "$tmp/node.gains" > "$tmp/big.gains"
grep -v '^K_phi_dot' "$tmp/node.gains" > "$tmp/short.gains"
sed 's/^K_x *=.*/K_x = fast/' "$tmp/node.gains" > "$tmp/syntax.gains"
expect 2 "param load: .*big.gains: K_v = 2000000 is beyond the node's limits \[-1e\+06, 1e\+06\]" "param load of gains beyond the node's limits, before the bus" -- param load --iface vcan0 --node 1 --input "$tmp/big.gains"
expect 2 "param load: .*short.gains: key 'K_phi_dot' is missing" "param load of a gains file without K_phi_dot" -- param load --iface vcan0 --node 1 --input "$tmp/short.gains"
expect 2 "param load: .*syntax.gains:[0-9]+: .*K_x" "param load of a malformed gains file" -- param load --iface vcan0 --node 1 --input "$tmp/syntax.gains"
expect 1 "no SocketCAN support|no such interface" "param load of a valid gains file: clear error" -- param load --iface sparkytest0 --node 1 --input "$tmp/node.gains"

# No CAN in this kernel (or no such interface): a clear error and status 1.
for sub in "send --iface sparkytest0 --node 1 --mode idle --seq 1" "param get --iface sparkytest0 --node 1 --name T_max" \
           "monitor --iface sparkytest0 --count 1" "version --iface sparkytest0 --node 1" "estop --iface sparkytest0 --all" \
           "param save --iface sparkytest0 --node 1" "param erase --iface sparkytest0 --node 1 --timeout 0.5" \
           "clear-faults --iface sparkytest0 --node 1"; do
  # shellcheck disable=SC2086
  expect 1 "no SocketCAN support|no such interface" "clear error: $sub" -- $sub
done
expect 1 "no SocketCAN support|no such interface" "log: clear error, no file left" -- log --iface sparkytest0 --output "$tmp/never.log"
if ls "$tmp" | grep -q never; then ko "log left a file behind"; else ok "log left no partial file"; fi

# Decoding: frames made by cantools (an independent encoder) from the DBC.
"$PY" - "$DBC" > "$tmp/in.log" <<'PYEOF' || ko "cantools could not encode the test frames"
import sys, cantools
db = cantools.database.load_file(sys.argv[1])
def line(t, name, sig, node=1):
    m = db.get_message_by_name(name)
    data = m.encode(sig)
    fid = m.frame_id if m.frame_id == 0 else ((node << 5) | (m.frame_id & 0x1F))
    print(f"({t:.6f}) vcan0 {fid:03X}#{data.hex().upper()}")
line(1.0, "Command", {"Mode": 1, "ContactMode": 0, "Direction": 1, "Seq": 7, "TorqueSetpoint": 5.25, "Theta": 1.2, "Phi": 0.1})
line(1.1, "Command", {"Mode": 2, "ContactMode": 2, "Direction": 2, "Seq": 8, "AccelSetpoint": -0.5, "Theta": 1.0, "Phi": -0.2})
line(1.2, "Heartbeat", {"State": 2, "ControlMode": 1, "WatchdogExpired": 0, "HbSeq": 9, "CmdSeqEcho": 7, "FaultBits": 0, "LimiterBits": 32, "Uptime": 12.3})
line(1.3, "ParamReply", {"ParamId": 13, "Token": 5, "Status": 4, "Error": 8, "Value": 30.0})
line(1.4, "TelemetryForces", {"FLx": 120.5, "FLy": -3.2, "FOx": -60.0, "FOy": 147.1}, node=5)
line(1.5, "Version", {"ProtocolMajor": 1, "ProtocolMinor": 0, "FirmwareMajor": 1, "FirmwareMinor": 0, "FirmwarePatch": 0, "BuildId": 0xABCDEF})
line(1.6, "EstopBroadcast", {"Source": 3})
PYEOF
out=$(T decode --strict --input "$tmp/in.log" 2>"$tmp/strict.err"); rc=$?
[ $rc -eq 0 ] && grep -q "7 frame(s), 0 not decoded cleanly, 0 bad line(s)" "$tmp/strict.err" && ok "decode --strict of cantools-encoded frames" || ko "decode --strict rc=$rc: $(cat "$tmp/strict.err") $out"
# --node: that node's frames and the EstopBroadcast, nothing else.
n5=$(T decode --strict --node 5 --input "$tmp/in.log" 2>"$tmp/n5.err"); rc=$?
[ $rc -eq 0 ] && [ "$(echo "$n5" | grep -c .)" -eq 2 ] && echo "$n5" | grep -q "node=5 TelemetryForces" &&
  echo "$n5" | grep -q "EstopBroadcast" && grep -q "^sparky-dyn: can: decode: 2 frame(s)" "$tmp/n5.err" &&
  ok "decode --node 5: its frame and the EstopBroadcast" || ko "decode --node 5 rc=$rc: $n5 $(cat "$tmp/n5.err")"
n1=$(T decode --node 1 --input "$tmp/in.log" 2>&1); rc=$?
[ $rc -eq 0 ] && [ "$(echo "$n1" | grep -c .)" -eq 6 ] && ! echo "$n1" | grep -q "node=5" &&
  ok "decode --node 1: its 5 frames and the EstopBroadcast" || ko "decode --node 1 rc=$rc: $n1"
out2=$(T decode --strict "--input=$tmp/in.log" 2>/dev/null); rc=$?
[ $rc -eq 0 ] && [ "$out2" = "$out" ] && ok "decode --input=FILE: the same as --input FILE" || ko "decode --input=FILE rc=$rc"
for pat in "node=1 Command Mode=torque ContactMode=push Direction=forward Seq=7 TorqueSetpoint=5.25Nm Theta=1.2rad Phi=0.1rad" \
           "node=1 Command Mode=accel ContactMode=lift_pull Direction=backward Seq=8 AccelSetpoint=-0.5m/s\^2" \
           "node=1 Heartbeat State=active ControlMode=torque .*HbSeq=9 CmdSeqEcho=7 .*LimiterBits=32 Uptime=12.3s" \
           "node=1 ParamReply ParamId=T_max Token=5 Status=invalid Error=8 Value=30" \
           "node=5 TelemetryForces FLx=120.5N FLy=-3.2N FOx=-60N FOy=147.1N" \
           "BuildId=11259375" "node=0 EstopBroadcast Source=3"; do
  if echo "$out" | grep -Eq -- "$pat"; then ok "decoded: $pat"; else ko "not decoded: $pat"; fi
done

# The log lines the tools write are candump -L lines that cantools decodes too.
echo "$out" | awk '{print $1, $2, $3}' > "$tmp/relog.log"
if cmp -s "$tmp/in.log" "$tmp/relog.log"; then ok "log format round trip (candump -L)"; else ko "log format differs: $(diff "$tmp/in.log" "$tmp/relog.log" | head -5)"; fi
cdec=$("$PY" -m cantools decode "$DBC" < "$tmp/relog.log" 2>&1)
if echo "$cdec" | grep -q "TorqueSetpoint: 5.25 Nm" && echo "$cdec" | grep -q "Status: invalid"; then ok "cantools decodes the tools' log lines"; else ko "cantools decode: $(echo "$cdec" | head -5)"; fi

# Bad frames are reported, and --strict fails on them.
printf '(2.0) vcan0 023#1901\n(2.1) vcan0 03F#0000000000000000\n(2.2) vcan0 023#0301000000000000\nnot a frame\n' > "$tmp/bad.log"
out=$(T decode --input "$tmp/bad.log" 2>&1); rc=$?
echo "$out" | grep -q "Command: wrong length 2" && ok "decode: wrong length reported" || ko "decode: wrong length: $out"
echo "$out" | grep -q "unknown command id 0x1F" && ok "decode: unknown id reported" || ko "decode: unknown id: $out"
echo "$out" | grep -q "line 4: not a candump line" && ok "decode: bad line reported" || ko "decode: bad line: $out"
[ $rc -eq 1 ] && ok "decode: bad line gives status 1" || ko "decode: bad line rc=$rc"
printf '(2.2) vcan0 023#0D01000000000000\n' | T decode --strict >/dev/null 2>&1
[ $? -eq 1 ] && ok "decode --strict fails on a frame that does not decode (contact mode 3)" || ko "decode --strict accepted contact mode 3"
# The default candump format is read too.
printf '  vcan0  027   [8]  0D 07 00 00 00 00 F0 41\n' | T decode | grep -q "ParamReply ParamId=T_max Token=7 Status=ok Error=0 Value=30" \
  && ok "decode: default candump format" || ko "decode: default candump format"
# A value-table name that happens to contain "unknown" is a clean decode;
# an out-of-range value is not.
out=$(printf '(2.3) vcan0 027#0D07010000000000\n' | T decode --strict 2>&1); rc=$?
[ $rc -eq 0 ] && echo "$out" | grep -q "Status=unknown_id" && ok "decode --strict accepts ParamReply Status=unknown_id" \
  || ko "decode --strict on Status=unknown_id: rc=$rc $out"
out=$(printf '(2.4) vcan0 027#0D07090000000000\n' | T decode --strict 2>&1); rc=$?
[ $rc -eq 1 ] && echo "$out" | grep -q "Status=9!" && ok "decode --strict fails on an out-of-range status" \
  || ko "decode --strict on Status=9: rc=$rc $out"

# Control bytes from a log line, an option value or a file name reach the
# terminal as \xNN in the one-line message, never raw.
# expect_escaped RC SHOWN NAME -- ARGS: status RC, SHOWN (fixed text) on
# stderr, and no byte below 0x20 but the newlines there.
expect_escaped() {
  local rc=$1 shown=$2 name=$3
  shift 4
  local got
  T "$@" > /dev/null 2> "$tmp/esc.err"
  got=$?
  local raw
  raw=$(tr -d '\n' < "$tmp/esc.err" | tr -d '\040-\377' | wc -c)
  if [ "$got" -eq "$rc" ] && grep -qF -- "$shown" "$tmp/esc.err" && [ "$raw" -eq 0 ]; then ok "$name"
  else ko "$name (rc=$got, want $rc; $raw raw control byte(s); stderr: $(od -c "$tmp/esc.err" | head -n 4))"; fi
}
printf '(1.0) vcan0 023#00\nnot\033[2J a line\r\n' > "$tmp/ctl.log"
expect_escaped 1 'line 2: not a candump line: not\x1b[2J a line' "decode: a bad line's control bytes escaped" -- decode --input "$tmp/ctl.log"
expect_escaped 2 "--count: '1\x1b[31m' is not a whole number" "a whole-number option's control bytes escaped" -- monitor --iface vcan0 --count "$(printf '1\033[31m')"
expect_escaped 2 "--duration: '1\x1b[31m' is not a number" "a number option's control bytes escaped" -- monitor --iface vcan0 --duration "$(printf '1\033[31m')"
expect_escaped 2 "--mode: '\x07idle' is not one of idle torque accel" "an enumeration option's control bytes escaped" -- send --iface vcan0 --node 1 --mode "$(printf '\007idle')"
expect_escaped 2 "unknown name 'T\x09max'" "a parameter name's control bytes escaped" -- param get --iface vcan0 --node 1 --name "$(printf 'T\tmax')"
expect_escaped 2 "--iface: 'can\x1b0' is not a network interface name" "an interface name's control bytes escaped" -- monitor --iface "$(printf 'can\0330')"
expect_escaped 2 "unknown option '--x\x1b'" "an unknown option's control bytes escaped" -- decode "$(printf -- '--x\033')"
expect_escaped 1 "decode: $tmp/no\x0adir/f:" "a file name's control bytes escaped" -- decode --input "$(printf '%s/no\ndir/f' "$tmp")"

# A line longer than decode's 1023-character buffer is one bad line (not
# split into several with wrong numbers, not echoed whole); the next line is
# read as line 2; a 1023-character last line without a newline is whole.
{
  printf '(1.0) vcan0 023#%02000d\n' 0
  printf '(1.5) vcan0 027#0D07000000000000\n'
  printf 'y%.0s' $(seq 300); printf '\n'
  printf '(2.0) vcan0 027#0D07000000000000%991s' '' # 1023 characters
} > "$tmp/long.log"
out=$(T decode --strict --input "$tmp/long.log" 2> "$tmp/long.err"); rc=$?
if [ $rc -eq 1 ] && grep -q "line 1: longer than 1023 characters" "$tmp/long.err" &&
  grep -q "line 3: not a candump line: y\{120\}\.\.\.$" "$tmp/long.err" &&
  grep -q "2 frame(s), 0 not decoded cleanly, 2 bad line(s)" "$tmp/long.err" &&
  [ "$(echo "$out" | grep -c 'ParamReply ParamId=T_max')" -eq 2 ] && [ "$(wc -c < "$tmp/long.err")" -lt 600 ]; then
  ok "decode: an overlong line is one bad line, quoted lines cut at 120 characters"
else
  ko "decode of overlong lines: rc=$rc; stderr: $(head -c 400 "$tmp/long.err"); stdout: $out"
fi

# NUL bytes: fgets() took "023#00<NUL>junk" for "023#00" (decoded, status
# 0), a NUL-filled file for empty lines (status 0, nothing said), and
# /dev/zero spun for ever without a word.  A line with a NUL is a bad line,
# reported at once and counted; the lines after it are still decoded.
{
  printf '(1.0) vcan0 023#00\000junk\n'
  printf '(1.5) vcan0 027#0D07000000000000\n'
  head -c 1000 /dev/zero
} > "$tmp/nul.log"
out=$(T decode --strict --input "$tmp/nul.log" 2> "$tmp/nul.err"); rc=$?
if [ $rc -eq 1 ] && grep -q "line 1: NUL byte, not a candump line" "$tmp/nul.err" &&
  grep -q "line 3: NUL byte, not a candump line" "$tmp/nul.err" &&
  grep -q "1 frame(s), 0 not decoded cleanly, 2 bad line(s)" "$tmp/nul.err" &&
  [ "$(echo "$out" | grep -c .)" -eq 1 ] && echo "$out" | grep -q "ParamReply ParamId=T_max"; then
  ok "decode: a line with a NUL byte is one bad line, status 1"
else
  ko "decode of NUL bytes: rc=$rc; stderr: $(head -c 400 "$tmp/nul.err" | od -c | head -5); stdout: $out"
fi
# Standard output that fails (a full disk): said, status 1, not a silent 0.
printf '(1.0) vcan0 027#0D07000000000000\n' > "$tmp/one.log"
T decode --input "$tmp/one.log" > /dev/full 2> "$tmp/full.err"; rc=$?
if [ $rc -eq 1 ] && grep -q "decode: standard output: write error: No space left on device" "$tmp/full.err"; then
  ok "decode to /dev/full: write error said, status 1"
else
  ko "decode to /dev/full: rc=$rc; stderr: $(head -c 300 "$tmp/full.err")"
fi
# Line by line into a pipe: the first line arrives while the input is still open.
{ printf '(1.0) vcan0 027#0D07000000000000\n'; sleep 3; } | T decode > "$tmp/live.out" 2>&1 &
live=$!
sleep 1
if grep -q "ParamReply ParamId=T_max" "$tmp/live.out"; then
  ok "decode: each line written as it is decoded (input a pipe still open, output a file)"
else
  ko "decode: nothing written after 1 s (output held back in a buffer?): $(head -c 200 "$tmp/live.out")"
fi
wait $live
head -c 1000 /dev/zero > "$tmp/zero.log"
T decode --input "$tmp/zero.log" > "$tmp/zero.out" 2> "$tmp/zero.err"; rc=$?
if [ $rc -eq 1 ] && grep -q "line 1: NUL byte" "$tmp/zero.err" && [ ! -s "$tmp/zero.out" ]; then
  ok "decode: a file of NUL bytes is reported, status 1"
else
  ko "decode of a file of NUL bytes: rc=$rc; stderr: $(head -c 300 "$tmp/zero.err")"
fi
# /dev/zero is one line that never ends: it is reported within a second (then
# skipped up to a line break that never comes, so timeout ends the run), once.
timeout 1 "$DYN" can decode --input /dev/zero > "$tmp/zero.out" 2> "$tmp/zero.err"; rc=$?
if grep -q "line 1: NUL byte, not a candump line" "$tmp/zero.err" && [ "$(wc -l < "$tmp/zero.err")" -eq 1 ] &&
  [ ! -s "$tmp/zero.out" ]; then
  ok "decode --input /dev/zero: the bad line is reported at once (rc=$rc)"
else
  ko "decode --input /dev/zero: rc=$rc; stderr: $(head -c 300 "$tmp/zero.err")"
fi
# A stream: a bad line is reported while the pipe is still open (decode
# makes progress line by line, with no limit on the total).
( printf 'x\000y\n'; sleep 1.5 ) | timeout 1 "$DYN" can decode > /dev/null 2> "$tmp/pipe.err"
if grep -q "line 1: NUL byte" "$tmp/pipe.err"; then
  ok "decode from a pipe still open: the NUL line is reported at once"
else
  ko "decode from an open pipe: stderr: $(head -c 300 "$tmp/pipe.err")"
fi

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
