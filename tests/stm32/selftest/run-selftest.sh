#!/bin/bash
# run-selftest.sh QEMU_COMMAND SELFTEST.elf LOG [FLASH.elf [BOARD.elf TIMER]]
#
# Runs the self-test image under qemu (semihosting), keeps the full output
# (every reference vector) in LOG and prints everything else.  Passes only
# with BOTH qemu's exit status 0 (the image's own status) AND the image's
# "selftest: PASS" line: a broken start-up can exit 0 with no output.
# With FLASH.elf, also a smoke run of the flash image (no semihosting: it never
# exits): 4 s under qemu with -no-reboot, so a fault (whose handler resets the
# MCU) or a return from main ends qemu early.  It passes when qemu is still
# running at the end, and qemu's log of accesses to unmodelled devices shows the
# bounded CAN set-up, the tick loop reading the DWT cycle counter, and the
# independent watchdog's start sequence and its refresh after a completed
# tick (qemu 7.2 does not model the IWDG: its registers at 0x40003000 are an
# unimplemented device there, labelled I2S2ext, so no reset can be seen).
# FLASH.elf is the flash image ticking on a timer qemu models (TIM2).  With
# BOARD.elf, the flash image as built for the board, ticking on TIM<TIMER>:
# 2 s under qemu, it must still be running and, when TIMER is 7 (which qemu
# 7.2 does not model: "timer[7]", an unimplemented device), have programmed
# TIM7 (its ARR) and started it (CR1 = URS | CEN).
# What qemu cannot show is printed by the image as "check NOT TESTED" and
# counted apart, never as a pass.
# The last line is "N passed, N failed" (the image's checks plus these).
set -u
qemu=$1 elf=$2 log=$3 flash=${4:-} board=${5:-} timer=${6:-}
mkdir -p "$(dirname "$log")"
start=$(date +%s.%N)
timeout 120 $qemu -kernel "$elf" >"$log.tmp" 2>&1
rc=$?
end=$(date +%s.%N)
mv "$log.tmp" "$log"
grep -v '^vec ' "$log" | grep -v '^[0-9]* passed, [0-9]* failed$'
nvec=$(grep -c '^vec ' "$log")
echo "run: $nvec reference values printed (all in $log), qemu exit status $rc, $(awk -v a="$start" -v b="$end" 'BEGIN{printf "%.2f", b-a}') s"
read -r img_pass img_fail < <(sed -n 's/^\([0-9]*\) passed, \([0-9]*\) failed$/\1 \2/p' "$log" | tail -1)
img_pass=${img_pass:-0} img_fail=${img_fail:-0}
pass=$img_pass fail=$img_fail
if [ "$rc" -eq 0 ]; then echo "check ok: qemu exit status 0"; pass=$((pass+1));
else echo "check FAILED: qemu exit status $rc (124: timed out)"; fail=$((fail+1)); fi
if grep -qx 'selftest: PASS' "$log"; then echo "check ok: PASS line present"; pass=$((pass+1));
else echo "check FAILED: no 'selftest: PASS' line"; fail=$((fail+1)); fi
if [ -n "$flash" ]; then
  flog="${log%.log}-flash.log"
  timeout 4 $qemu -no-reboot -d unimp,guest_errors -kernel "$flash" > /dev/null 2> "$flog"
  frc=$?
  can_polls=$(grep -c 'CAN1: unimplemented device read  (size 4, offset 0x004)' "$flog")
  dwt_reads=$(grep -c 'Read of unassigned area of PPB: offset 0x1004' "$flog")
  echo "flash image: qemu status $frc after 4 s (124: still running), $can_polls polls of CAN1 MSR, $dwt_reads DWT CYCCNT reads (log $flog)"
  # IWDG KR = 0xCCCC (start), 0x5555 (unlock), PR, RLR, then KR = 0xAAAA
  # (reload) at the start and after each completed tick, in this order.
  wdg=$(sed -n 's/^\(IWDG\|I2S2ext\): unimplemented device write (size 4, offset \(0x00[048]\), value \(0x0000[0-9a-f]*\))$/\2=\3/p' "$flog" |
    grep -E '^0x000=0x0000(cccc|5555|aaaa)$|^0x00[48]=' | tr '\n' ' ')
  refreshes=$(echo "$wdg" | tr ' ' '\n' | grep -c '^0x000=0x0000aaaa$')
  echo "flash image: IWDG writes: ${wdg:-none}"
  case "$wdg" in
    "0x000=0x0000cccc 0x000=0x00005555 0x004="*" 0x008="*" 0x000=0x0000aaaa 0x000=0x0000aaaa"*)
      echo "check ok: flash image starts the IWDG (start, unlock, prescaler, reload) and refreshes it after completed ticks ($((refreshes - 1)) ticks)"
      pass=$((pass+1)) ;;
    *)
      echo "check FAILED: flash image did not start the IWDG and refresh it after a completed tick"
      fail=$((fail+1)) ;;
  esac
  if [ "$frc" -eq 124 ] && [ "$can_polls" -ge 1 ] && [ "$dwt_reads" -ge 2 ]; then
    echo "check ok: flash image boots, gives up on the missing bxCAN after its bounded wait, and runs its tick loop without a fault or reset"
    pass=$((pass+1))
  else
    echo "check FAILED: flash image did not keep running its tick loop under qemu"
    fail=$((fail+1))
  fi
fi
if [ -n "$board" ]; then
  blog="${log%.log}-board.log"
  timeout 2 $qemu -no-reboot -d unimp,guest_errors -kernel "$board" > /dev/null 2> "$blog"
  brc=$?
  if [ "$timer" = 7 ]; then
    arr=$(grep -c '^timer\[7\]: unimplemented device write (size 4, offset 0x02c, value ' "$blog")
    cen=$(grep -c '^timer\[7\]: unimplemented device write (size 4, offset 0x000, value 0x00000005)$' "$blog")
  else
    arr=1 cen=1
  fi
  echo "board image (tick on TIM$timer): qemu status $brc after 2 s (124: still running) (log $blog)"
  if [ "$brc" -eq 124 ] && [ "$arr" -ge 1 ] && [ "$cen" -ge 1 ]; then
    echo "check ok: board image boots and starts its tick on TIM$timer without a fault"
    pass=$((pass+1))
  else
    echo "check FAILED: board image did not start its tick on TIM$timer (or faulted)"
    fail=$((fail+1))
  fi
fi
untested=$(sed -n 's/^\([0-9]*\) not tested under this emulator.*/\1/p' "$log" | tail -1)
echo "not tested under qemu (not counted as passes): ${untested:-?} (the PLL path, TIM2's period, the DWT counter: see README.md)"
echo "not tested under qemu: the IWDG's countdown and reset (not modelled; tests/stm32/test_iwdg.c runs the driver against a model)"
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ] && [ "$img_pass" -gt 0 ]
