#!/bin/sh
# tests/stm32/build_vars.sh MAKE BUILD - the STM32F405 image follows its build
# variables (FW_NODE_ID, FW_TICK_HZ, FW_TICK_TIMER): a changed value rebuilds the port, the
# defaults again give the same image bit for bit, nothing is rebuilt when
# nothing changed, and a value the port cannot run is refused before anything
# is compiled, with the image left as it was: a node id or rate out of range,
# and a rate above the tick budget's highest (docs/mcu-costs.md), which is
# itself accepted.  Ends with the restored default image in BUILD (the
# suites after this one use it).
set -u
MAKE=$1
BUILD=$2
ELF=$BUILD/firmware/sparky-stm32f405.elf
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
pass=0
fail=0
ok() { echo "ok: $1"; pass=$((pass + 1)); }
bad() { echo "FAIL: $1"; fail=$((fail + 1)); }
# The tick budget's highest rate, the next rate the port could run above it.
max=$(sed -n 's/^Highest tick rate at which every class fits: \([0-9]*\) Hz .*/\1/p' docs/mcu-costs.md)
over=
r=$((${max:-10000} + 1))
while [ "$r" -le 10000 ] && [ -z "$over" ]; do
  [ $((1000000 % r)) -eq 0 ] && over=$r
  r=$((r + 1))
done
fw() { $MAKE --no-print-directory BUILD="$BUILD" firmware "$@" >"$tmp/out" 2>"$tmp/err"; }

if fw && cp "$ELF" "$tmp/default.elf"; then
  ok "default image built"
else
  bad "default image: $(tail -3 "$tmp/err")"
  echo "$pass passed, $fail failed"
  exit 1
fi
# A rate other than the default that the budget allows: its highest, or
# 500 Hz when the highest is the default itself.
if [ -z "$max" ] || [ "$max" -lt 1000 ]; then
  bad "docs/mcu-costs.md gives the highest tick rate '$max': below the default 1000 Hz"
fi
other=${max:-500}
[ "$other" -eq 1000 ] && other=500
if fw FW_TICK_HZ="$other" && ! cmp -s "$ELF" "$tmp/default.elf"; then
  ok "FW_TICK_HZ=$other (within the tick budget's highest, ${max:-?} Hz) after a default build gives another image"
else
  bad "FW_TICK_HZ=$other after a default build was refused or left the image as it was: $(tail -1 "$tmp/err")"
fi
if [ -n "$max" ] && [ "$max" -ne "$other" ]; then
  if fw FW_TICK_HZ="$max"; then
    ok "FW_TICK_HZ=$max (the tick budget's highest) accepted"
  else
    bad "FW_TICK_HZ=$max (the tick budget's highest) refused: $(tail -1 "$tmp/err")"
  fi
fi
fw FW_TICK_HZ="$other" || bad "FW_TICK_HZ=$other refused the second time"
cp "$ELF" "$tmp/tick.elf"
if fw FW_TICK_HZ="$other" FW_NODE_ID=5 && ! cmp -s "$ELF" "$tmp/tick.elf" && ! cmp -s "$ELF" "$tmp/default.elf"; then
  ok "FW_NODE_ID=5 gives a third image"
else
  bad "FW_NODE_ID=5 did not change the image"
fi
if fw FW_TICK_TIMER=2 && ! cmp -s "$ELF" "$tmp/default.elf" &&
  arm-none-eabi-nm "$ELF" | grep -q ' T TIM2_IRQHandler$'; then
  ok "FW_TICK_TIMER=2 gives another image, ticking on TIM2"
else
  bad "FW_TICK_TIMER=2 did not give an image with the tick on TIM2"
fi
if fw && cmp -s "$ELF" "$tmp/default.elf" && arm-none-eabi-nm "$ELF" | grep -q ' T TIM7_IRQHandler$'; then
  ok "the defaults again give the default image bit for bit (the tick on TIM7)"
else
  bad "the defaults again did not give the default image"
fi
if fw && ! grep -q 'arm-none-eabi-gcc' "$tmp/out"; then
  ok "nothing compiled when nothing changed"
else
  bad "objects compiled again with nothing changed: $(grep -c 'arm-none-eabi-gcc' "$tmp/out")"
fi
if [ -z "$over" ]; then
  echo "not tested: a rate above the tick budget's highest ($max Hz: no higher rate divides 1 MHz)"
fi
for v in ${over:+FW_TICK_HZ=$over} FW_TICK_HZ=3001 FW_TICK_HZ=50 FW_TICK_HZ=20000 FW_TICK_HZ=1e3 FW_TICK_HZ= FW_NODE_ID=0 FW_NODE_ID=64 \
  FW_NODE_ID=0x3 FW_TICK_TIMER=6 FW_TICK_TIMER=1 FW_TICK_TIMER=; do
  if fw "$v"; then
    bad "$v accepted"
  elif grep -q "^firmware: ${v%%=*}=" "$tmp/err" && ! grep -q 'arm-none-eabi-gcc' "$tmp/out" &&
    cmp -s "$ELF" "$tmp/default.elf"; then
    ok "$v refused before compiling: $(grep '^firmware:' "$tmp/err")"
  else
    bad "$v: refused without the message, or after compiling, or the image changed"
  fi
done
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
