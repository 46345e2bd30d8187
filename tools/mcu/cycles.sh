#!/bin/bash
# cycles.sh QEMU_COMMAND SELFTEST.elf SELFTEST.map ICOUNT_LOG OUT
#
# The cycle bracket of cyclemodel.py for the self-test image's count mode:
# the count run twice more under qemu -singlestep, side by side, once with
# -d exec,nochain (the instruction stream outside the archive members, i.e.
# newlib) and once with -d cpu filtered to the register-based loads (their
# addresses); cyclemodel.py then costs each executed instruction (about
# 100 MB of trace each, in a temporary folder removed at the end).
# ICOUNT_LOG is the log of a plain count run of the same image.  Writes
# cyclemodel.py's output to OUT, which ends with "cycles-check: PASS|FAIL";
# exit status 0 only when the runs and the model succeeded.
set -u
[ $# -eq 5 ] || { echo "usage: cycles.sh QEMU_COMMAND SELFTEST.elf SELFTEST.map ICOUNT_LOG OUT" >&2; exit 2; }
qemu=$1 telf=$2 tmap=$3 ilog=$4 out=$5
here=$(dirname "$0")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if ! filter=$(python3 "$here/cyclemodel.py" --filter "$telf" "$tmap") || [ -z "$filter" ] ||
   ! code=$(python3 "$here/cyclemodel.py" --code-filter "$tmap") || [ -z "$code" ]; then
  echo "cycles-check FAILED: cyclemodel.py --filter $telf $tmap / --code-filter $tmap" > "$out"
  exit 1
fi
timeout 300 $qemu -icount shift=10 -singlestep -d exec,nochain -dfilter "$code" -D "$tmp/trace.log" \
  -semihosting-config enable=on,target=native,arg=count -kernel "$telf" > "$tmp/trace-count.log" 2>&1 &
tpid=$!
timeout 300 $qemu -icount shift=10 -singlestep -d exec,cpu,nochain -dfilter "$filter" -D "$tmp/regs.log" \
  -semihosting-config enable=on,target=native,arg=count -kernel "$telf" > "$tmp/regs-count.log" 2>&1
rrc=$?
wait "$tpid"
trc=$?
if [ "$trc" -ne 0 ] || [ "$rrc" -ne 0 ]; then
  echo "cycles-check FAILED: traced runs ended with status $trc (trace) and $rrc (registers)" > "$out"
  exit 1
fi
python3 "$here/cyclemodel.py" "$telf" "$tmp/trace.log" "$ilog" --regs "$tmp/regs.log" > "$out" 2>&1
