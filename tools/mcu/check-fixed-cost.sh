#!/bin/bash
# check-fixed-cost.sh [--write] QEMU_COMMAND SELFTEST.elf FLASH.map OUT_DIR LIB_OBJ_DIR [ICOUNT_LOG [CYCLES]]
#
# make check-mcu-fixed-cost: the fixed-cost properties of the library's hot
# path on the Cortex-M4F, which must hold, and the committed costs:
#   1. branch check: no HOT function of sparky.h and full.h
#      (hot_functions.py) and nothing it calls has a conditional, table,
#      indirect or backward branch in the disassembly of SELFTEST.elf
#      (branchcheck.sh);
#   2. the self-test image's count mode runs under qemu -icount shift=10
#      with exit status 0 and a usable calibration;
#   3. each HOT function has been measured (an icount-summary line) and
#      executed the same number of instructions for every input (16 cases:
#      every direction and mode, rest, NaN/inf inputs, singular theta, theta
#      in every trig quadrant, invalid parameters, out-of-range enums;
#      sin/cos/sincos 26 more x values covering every quadrant; the full
#      model's functions 16 cases of their own: every mode of every
#      contact, NaN/inf/out-of-domain state and input, invalid modes,
#      invalid parameters and body parameters, ill-posed and overflowing
#      cases, angles in every quadrant, each checked to raise its flags);
#   4. the cycle model (cycles.sh, SELFTEST.map beside SELFTEST.elf) runs
#      and passes its own checks, giving each tick class's upper estimate;
#   5. docs/mcu-costs.md is, byte for byte, what mcu_costs.py renders from
#      the instructions measured in 3, the deepest stack of each whole call
#      (stackdepth.py over LIB_OBJ_DIR's -fcallgraph-info files), the
#      library's flash in the flash image (libsize.sh on FLASH.map; the
#      library sources it does not link are named, with their bytes in
#      SELFTEST.map) and the
#      highest tick rate at which every class of 4 fits its budget (the
#      limit `make firmware` puts on FW_TICK_HZ).  The file is for the
#      library at -O2: with other settings (ARM_LIB_OPT_USED, as
#      firmware/stm32.mk passes it) it is said not to be compared, and that
#      counts neither as a pass nor as a failure.
# --write (make mcu-costs): 5 writes docs/mcu-costs.md instead, and only when
# 1-4 passed, so the file never records a count that varies or a hot path
# that branches; at other settings than -O2 it fails rather than write.
# With ICOUNT_LOG (and CYCLES, cyclemodel.py's output for that run), those
# are checked instead of running qemu again (firmware-report passes its
# own).  Logs go to OUT_DIR.
# Ends with "N passed, N failed"; exit status 0 only when nothing failed.
set -u
write=0
[ "${1:-}" = --write ] && { write=1; shift; }
[ $# -ge 5 ] || { echo "usage: check-fixed-cost.sh [--write] QEMU_COMMAND SELFTEST.elf FLASH.map OUT_DIR LIB_OBJ_DIR [ICOUNT_LOG [CYCLES]]" >&2; exit 2; }
qemu=$1 telf=$2 fmap=$3 out=$4 libobj=$5 ilog=${6:-} cycles=${7:-}
here=$(dirname "$0")
costs=docs/mcu-costs.md
pass=0 fail=0
ok() { echo "check ok: $*"; pass=$((pass + 1)); }
bad() { echo "check FAILED: $*"; fail=$((fail + 1)); }
mkdir -p "$out"
if [ ! -f "$telf" ]; then
  bad "$telf missing (build the self-test image: make check-mcu-fixed-cost)"
  echo "$pass passed, $fail failed"
  exit 1
fi

headers="lib/include/sparky/sparky.h lib/include/sparky/full.h lib/include/sparky/ctrl.h"
if ! hot=$(python3 "$here/hot_functions.py" $headers); then
  bad "cannot list the HOT functions of $headers"
  echo "$pass passed, $fail failed"
  exit 1
fi
hot_syms=$(echo "$hot" | sed 's/^sparky_/sparky_f32_/' | tr '\n' ' ')
echo "HOT functions (sparky.h, full.h): $(echo "$hot" | tr '\n' ' ')"

# 1. branches
"$here/branchcheck.sh" "$telf" $hot_syms > "$out/branchcheck.txt" 2>&1
brc=$?
if [ "$brc" -eq 0 ]; then
  ok "$(tail -1 "$out/branchcheck.txt")"
else
  # The offending functions and their branch instructions only.
  awk '/^  [^ ]/ { fn = $0; on = 0; if ($0 ~ /NOT FOUND/) print; next }
       /^    BRANCHES:/ { print fn; on = 1; next }
       /^    forward jumps/ { on = 0; next }
       on { print } /^branch-check/ { print }' "$out/branchcheck.txt" | head -40
  bad "hot path has data-dependent branches (full listing: $out/branchcheck.txt)"
fi

# 2. the count run
if [ -z "$ilog" ]; then
  ilog=$out/icount.log
  timeout 300 $qemu -icount shift=10 -semihosting-config enable=on,target=native,arg=count \
    -kernel "$telf" > "$ilog.tmp" 2>&1
  irc=$?
  mv "$ilog.tmp" "$ilog"
  if [ "$irc" -eq 0 ]; then ok "count run under qemu -icount: exit status 0"
  else bad "count run under qemu -icount: exit status $irc (124: timed out; 1: a count varied; 2: no usable counter; 4: a full-model case did not raise its flags, see icount-full-case lines; 1 and 4 OR-ed)"; fi
fi
if [ ! -f "$ilog" ]; then
  bad "no count log $ilog"
  echo "$pass passed, $fail failed"
  exit 1
fi
cal=$(grep '^icount-calibration' "$ilog")
if [ -n "$cal" ] && ! grep -q 'does not advance' "$ilog"; then ok "calibration: ${cal#icount-calibration: }"
else bad "no usable icount calibration in $ilog"; fi

# 3. every HOT function measured, same count for every input
for f in $hot; do
  line=$(awk -v f="$f" '$1 == "icount-summary" && $2 == f' "$ilog")
  if [ -z "$line" ]; then
    bad "$f: not measured (no icount-summary line; add it to tests/stm32/selftest/icount.c)"
    continue
  fi
  read -r _ _ n verdict lo hi ncases <<< "$line"
  if [ "$verdict" = same ] && [ "$lo" = "$hi" ]; then
    ok "$f: $n instructions for each of $ncases inputs"
  else
    awk -v f="$f" '$1 == "icount" && $2 == f { printf "    %s %s\n", $3, $4 }' "$ilog"
    bad "$f: instruction count varies between inputs (min $lo, max $hi over $ncases inputs)"
  fi
done

# 4. the cycle model
if [ -z "$cycles" ]; then
  cycles=$out/cycles.txt
  "$here/cycles.sh" "$qemu" "$telf" "${telf%.elf}.map" "$ilog" "$cycles"
fi
if grep -qx 'cycles-check: PASS' "$cycles" 2>/dev/null; then
  ok "cycle model: $(awk '$1 == "cycles-verdict" { printf "%s%s ..%s", sep, $2, $4; sep = ", " }' "$cycles") upper cycles"
else
  grep '^cycles-check FAILED' "$cycles" 2>/dev/null | head -10
  bad "cycle model failed (full output: $cycles)"
fi
if read -r lcode lrodata < <("$here/libsize.sh" "$fmap" "$libobj"); then
  ok "library in the flash image: $((lcode + lrodata)) B"
else
  lcode=x lrodata=x
  bad "cannot read the library's size from $fmap"
fi
# The library sources the flash image does not link at all, with their
# bytes in the self-test image: the table says the flash figure is not theirs.
unlinked=
for o in "$libobj"/*.o; do
  read -r fc fr < <("$here/libsize.sh" "$fmap" "$libobj" "$(basename "$o")") || continue
  read -r tc tr < <("$here/libsize.sh" "${telf%.elf}.map" "$libobj" "$(basename "$o")") || continue
  if [ $((fc + fr)) -eq 0 ] && [ $((tc + tr)) -gt 0 ]; then
    unlinked="$unlinked${unlinked:+,}$(basename "$o" .o).c=$((tc + tr))"
  fi
done

# 5. docs/mcu-costs.md
opts=$(echo "${ARM_LIB_OPT_USED:-}" | tr ' ' '\n' | sed -n 's/^[^:]*://p' | sort -u | tr '\n' ' ')
shown=${opts% }
if [ "$opts" != "-O2 " ]; then
  if [ "$write" = 1 ]; then
    bad "$costs not written: it is for the library at -O2; this build: ${shown:-not given, ARM_LIB_OPT_USED unset}"
  else
    echo "not compared: $costs (it is for the library at -O2; this build: ${shown:-not given, ARM_LIB_OPT_USED unset})"
  fi
elif [ "$write" = 1 ] && [ "$fail" -gt 0 ]; then
  bad "$costs not written: the checks above failed"
else
  python3 "$here/stackdepth.py" "$(echo $hot_syms | tr ' ' ',')" "" "" "$libobj"/*.ci > "$out/stackdepth.txt" 2>&1
  mode=check; [ "$write" = 1 ] && mode=write
  python3 "$here/mcu_costs.py" --unlinked "$unlinked" $mode "$costs" "$ilog" "$out/stackdepth.txt" "$cycles" \
    firmware/port/stm32f405/tick.h "$lcode" "$lrodata" $hot > "$out/mcu_costs.txt" 2>&1
  mrc=$?
  if [ "$mrc" -eq 0 ]; then
    ok "$(sed -n 's/^ok: //p' "$out/mcu_costs.txt" | tail -1)"
  elif [ "$write" = 1 ]; then
    cat "$out/mcu_costs.txt"
    bad "$costs not written (full listing: $out/mcu_costs.txt)"
  else
    grep -v '^ok: ' "$out/mcu_costs.txt" | head -60
    bad "$costs is not what was measured: run make mcu-costs and say in the commit message why each figure changed, every growth above all (full listing: $out/mcu_costs.txt)"
  fi
fi
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ] && [ "$pass" -gt 0 ]
