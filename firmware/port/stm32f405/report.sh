#!/bin/bash
# report.sh QEMU_COMMAND BUILD_FIRMWARE_DIR ARM_OBJ_DIR LIB_STACK_LIMIT
#
# The firmware report (make firmware-report), also written to
# BUILD_FIRMWARE_DIR/report.txt:
#   1. flash and RAM use of the flash image and of the self-test image;
#   2. the library's code size as linked (from the map files);
#   3. the worst stack use per function (.su files of the MCU build);
#   4. the branch check of the library's hot path from the disassembly of the
#      linked self-test image: every HOT function of sparky.h and every
#      function they call (followed through bl), no conditional branch
#      (b<cond>), no cbz/cbnz, no table branch, no backward branch (loop), no
#      indirect branch other than a return; IT blocks are allowed;
#      unconditional forward branches (jumps over literal pools, fixed for
#      every input) are listed separately;
#   5. instructions per call of each hot function and of the core's tick,
#      measured on the emulated core (qemu -icount shift=10, SysTick);
#   6. the budgets of issue 6, each MET or NOT MET.
# The budgets (300 instructions, 2 % tick, 4 KiB, 256 B stack) are goals:
# reported MET or NOT MET, they do not change the exit status.  The
# fixed-cost properties do (the same ones make check-mcu-fixed-cost checks,
# see check-fixed-cost.sh): exit status 1 when a hot-path function branches,
# when a HOT function's instruction count varies between inputs or is not
# measured, or when a tool or the measurement failed; 0 otherwise.
set -u
qemu=$1 fwb=$2 armobj=$3 lib_stack=$4
elf=$fwb/sparky-stm32f405.elf
map=$fwb/sparky-stm32f405.map
telf=$fwb/sparky-stm32f405-selftest.elf
tmap=$fwb/sparky-stm32f405-selftest.map
out=$fwb/report.txt
for f in "$elf" "$map" "$telf" "$tmap"; do
  [ -f "$f" ] || { echo "report: $f missing (make firmware and the self-test image first: make firmware-report)"; exit 1; }
done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# The HOT functions as sparky.h marks them, as the float build's symbols.
hot=$(python3 "$(dirname "$0")/hot_functions.py" lib/include/sparky/sparky.h) || { echo "report: cannot list the HOT functions of sparky.h"; exit 1; }
hot_syms=$(echo "$hot" | sed 's/^sparky_/sparky_f32_/' | tr '\n' ' ')

{
echo "== firmware report: STM32F405 (Cortex-M4F), sparky $(sed -n 's/^#define SPARKY_VERSION_STRING "\(.*\)"/\1/p' lib/include/sparky/sparky.h)"
echo "toolchain: $(arm-none-eabi-gcc --version | head -1); $($qemu -version 2>/dev/null | head -1 || true)"

# ---- 1. memory --------------------------------------------------------------
echo
echo "== 1. memory use (arm-none-eabi-size -A; flash 1024 KiB, RAM 128 KiB)"
for f in "$elf" "$telf"; do
  arm-none-eabi-size -A "$f" | awk -v name="$(basename "$f")" '
    $1 ~ /^\.(isr_vector|text|ARM\.extab|ARM\.exidx|init_array|preinit_array|fini_array)$/ { flash += $2 }
    $1 == ".data" { flash += $2; ram += $2 }
    $1 == ".bss" { ram += $2; bss = $2 }
    $1 == ".stack" { stack = $2 }
    END { printf "%-34s flash %7d B (%5.1f KiB)   RAM %6d B static (.data+.bss; .bss %d) + %d B stack reserved\n",
                 name, flash, flash/1024, ram, bss, stack }'
done

# ---- 2. library code size ---------------------------------------------------
echo
echo "== 2. library code size as linked (input sections from $armobj/lib/*.o, from the map files)"
libsize() { # map -> "text rodata"
  awk -v dir="$armobj/lib/" '
    function hex(h,   i, c, v) { sub(/^0x/, "", h); v = 0; h = tolower(h); for (i = 1; i <= length(h); i++) { c = index("0123456789abcdef", substr(h, i, 1)); if (c == 0) break; v = v * 16 + c - 1 }; return v }
    /^Linker script and memory map/ { live = 1; next }
    !live { next }
    /^ \.(text|rodata)[^ ]*$/ { sec = $1; getline; if (index($0, dir) && $2 ~ /^0x/) add(sec, $2); next }
    /^ \.(text|rodata)[^ ]* +0x/ { if (index($0, dir)) add($1, $3) }
    function add(s, h) { v = hex(h); if (s ~ /^\.text/) t += v; else r += v }
    END { printf "%d %d\n", t, r }' "$1"
}
read -r lt lr < <(libsize "$map")
read -r tt tr < <(libsize "$tmap")
echo "flash image (what the core calls):      code $lt B + read-only data $lr B = $((lt + lr)) B"
echo "self-test image (every HOT function):   code $tt B + read-only data $tr B = $((tt + tr)) B"
echo "per function (self-test image):"
arm-none-eabi-nm -S --size-sort "$telf" | awk '$3 ~ /^[tT]$/' > "$tmp/syms"
for o in "$armobj"/lib/*.o; do arm-none-eabi-nm --defined-only "$o" | awk '$2 ~ /^[tT]$/ {print $3}'; done | sort -u > "$tmp/libsyms"
awk 'function hex(h,   i, c, v) { sub(/^0x/, "", h); v = 0; h = tolower(h); for (i = 1; i <= length(h); i++) { c = index("0123456789abcdef", substr(h, i, 1)); if (c == 0) break; v = v * 16 + c - 1 }; return v } NR==FNR { lib[$1] = 1; next } ($4 in lib) { printf "  %-34s %5d B\n", $4, hex($2) }' "$tmp/libsyms" "$tmp/syms" | sort -k2 -n -r

# ---- 3. stack ------------------------------------------------------------------
echo
echo "== 3. stack use per function (-fstack-usage; build limits: library $lib_stack B, port/core 512 B, self-test 1024 B)"
echo "library (goal <= 256 B per call):"
cat "$armobj"/lib/*.su | awk -F'\t' '{ split($1, a, ":"); printf "  %-34s %4d B %s\n", a[4], $2, $3 }' | sort -k2 -n -r
libmax=$(cat "$armobj"/lib/*.su | awk -F'\t' '$2 > m { m = $2 } END { print m + 0 }')
echo "core and port, the 8 largest:"
cat "$armobj"/fw/*/*.su "$armobj"/port/*.su 2>/dev/null | awk -F'\t' '{ split($1, a, ":"); printf "  %-34s %4d B %s\n", a[4], $2, $3 }' | sort -k2 -n -r | head -8

echo "worst call chains (-fcallgraph-info=su; indirect calls through fw_hw assumed to reach any HAL function):"
python3 "$(dirname "$0")/stackdepth.py" main,fw_core_tick,TIM2_IRQHandler,sparky_f32_forward,sparky_f32_inverse,sparky_f32_torque_range,sparky_f32_envelope,sparky_f32_push_pull \
  hal_send,hal_receive,hal_now_us,hal_set_torque,hal_cycles,hal_bus_status bxcan \
  "$armobj"/lib/*.ci "$armobj"/fw/*/*.ci "$armobj"/port/*.ci | sed 's/^/  /' | tee "$tmp/depth"
main_depth=$(awk '$2 == "main" { print $3 }' "$tmp/depth")
stack_reserved=$(arm-none-eabi-size -A "$elf" | awk '$1 == ".stack" { print $2 }')
echo "  main's worst chain + one interrupt with FP context (104 B stacked by the core) vs the $stack_reserved B reserved"

# ---- 4. branch check ----------------------------------------------------------
echo
echo "== 4. branch check of the hot path (disassembly of $(basename "$telf"))"
"$(dirname "$0")/branchcheck.sh" "$telf" $hot_syms > "$tmp/branches"
cat "$tmp/branches"
branch_verdict=$(sed -n 's/^branch-check: .*: \(PASS\|FAIL\)$/\1/p' "$tmp/branches")

# ---- 5. instruction counts ------------------------------------------------------
echo
echo "== 5. instructions per call on the emulated Cortex-M4F (qemu -icount shift=10, SysTick; 16 inputs per function:"
echo "   normal push / lift-push / lift-pull, rest, NaN theta, theta 0 (singular), theta beyond the trig domain,"
echo "   infinite torque, NaN parameter, negative friction, enums out of range, over-torque with tipping,"
echo "   theta in trig quadrants 1, 2, 3 and negative; sin/cos/sincos also 26 more x: every quadrant of both"
echo "   signs and its edges, the domain limit and beyond, NaN, +-inf, -0, subnormal, 3e38)"
timeout 300 $qemu -icount shift=10 -semihosting-config enable=on,target=native,arg=count -kernel "$telf" > "$tmp/icount.log" 2>&1
irc=$?
cp "$tmp/icount.log" "$fwb/icount.log"
grep '^icount-calibration' "$tmp/icount.log"
awk '/^icount-summary / { printf "  %-24s %6d instructions  %s%s\n", $2, $3, $4, ($4 == "same" ? " for every input" : " (min " $5 ", max " $6 ")") }' "$tmp/icount.log"
grep '^icount-core' "$tmp/icount.log"
echo "(counts include the wrapper's argument set-up, a few instructions; icount exit status $irc:"
echo " 0 = every library function had the same count for every input)"
fwd=$(awk '$1 == "icount-summary" && $2 == "sparky_forward" { print $3 }' "$tmp/icount.log")
tick_max=$(awk '$1 == "icount-summary" && $2 == "fw_core_tick" { print $6 }' "$tmp/icount.log")
tick_min=$(awk '$1 == "icount-summary" && $2 == "fw_core_tick" { print $5 }' "$tmp/icount.log")
varies=$(awk '$1 == "icount-summary" && $2 != "fw_core_tick" && $4 != "same" { printf " %s", $2 }' "$tmp/icount.log")

# ---- 6. budgets -------------------------------------------------------------------
echo
echo "== 6. budgets (issue 6)"
verdict() { if [ "$1" = 1 ]; then echo "MET"; else echo "NOT MET"; fi; }
[ -n "$fwd" ] || fwd=999999
[ -n "$tick_max" ] || tick_max=999999
[ -n "$tick_min" ] || tick_min=999999
echo "forward dynamics + constraints (sparky_forward) <= 300 instructions per call: $fwd -> $(verdict $((fwd <= 300)))"
echo "whole control tick <= 2 % of 168 MHz at 1 kHz = 3360 cycles: fw_core_tick executes $tick_min..$tick_max instructions"
echo "  over the scripted ticks (cycles >= instructions on the Cortex-M4; VDIV/VSQRT take 14 cycles, loads 2)"
echo "  -> $(verdict $((tick_max <= 3360))) (the quietest tick alone: $(verdict $((tick_min <= 3360))))"
echo "library code <= 4 KiB of flash: $((lt + lr)) B linked in the flash image, $((tt + tr)) B with every HOT function -> flash image $(verdict $((lt + lr <= 4096))), all HOT functions $(verdict $((tt + tr <= 4096)))"
libchain=$(awk '$2 ~ /^sparky_f32_/ && $3 > m { m = $3 } END { print m + 0 }' "$tmp/depth")
echo "library stack <= 256 B per call: largest single frame $libmax B -> $(verdict $((libmax <= 256))); whole call"
echo "  (the function and everything it calls, worst HOT entry point) $libchain B -> $(verdict $((libchain <= 256)))"
echo "main stack: worst chain ${main_depth:-?} B + 104 B exception frame <= $stack_reserved B reserved -> $(verdict $(( ${main_depth:-999999} + 104 <= stack_reserved )))"
echo "no heap in the flash image: $(if arm-none-eabi-nm "$elf" | grep -qw -e malloc -e _sbrk -e _malloc_r; then echo "malloc/_sbrk linked -> NOT MET"; else echo "no malloc/_sbrk linked -> MET"; fi)"
echo "hot path without branches or loops: $branch_verdict -> $(verdict $([ "$branch_verdict" = PASS ] && echo 1 || echo 0))"
echo "same instruction count for every input: $(if [ -z "$varies" ]; then echo "all equal -> MET"; else echo "varies for$varies -> NOT MET"; fi)"
} 2>&1 | tee "$out.tmp"
mv "$out.tmp" "$out"
echo "(report written to $out)"
echo
echo "== fixed-cost properties (must hold; the same checks as make check-mcu-fixed-cost)"
"$(dirname "$0")/check-fixed-cost.sh" "$qemu" "$telf" "$fwb/fixed-cost" "$fwb/icount.log"
