#!/bin/bash
# report.sh QEMU_COMMAND BUILD_FIRMWARE_DIR ARM_OBJ_DIR LIB_STACK_LIMIT
#
# The firmware report (make firmware-report), also written to
# BUILD_FIRMWARE_DIR/report.txt:
#   1. flash and RAM use of the flash image and of the self-test image;
#   2. the library's code size as linked (from the map files): the flash
#      image's (what the firmware links, the budget's figure), per function,
#      and the self-test image's (every HOT function) for information;
#   3. the worst stack use per function (.su files of the MCU build) and the
#      worst call chain from each entry point (stackdepth.py): the
#      firmware's, each library function the core calls, every HOT function;
#   4. the branch check of the library's hot path from the disassembly of the
#      linked self-test image: every HOT function of sparky.h and full.h and every
#      function they call (followed through bl), no conditional branch
#      (b<cond>), no cbz/cbnz, no table branch, no backward branch (loop), no
#      indirect branch other than a return; IT blocks are allowed;
#      unconditional forward branches (jumps over literal pools, fixed for
#      every input) are listed separately;
#   5. instructions per call of each hot function and of the core's tick
#      (by kind of tick), measured on the emulated core (qemu -icount
#      shift=10, SysTick);
#   6. the microcontroller budgets, each MET or NOT MET; forward dynamics +
#      constraints is sparky_model_forward (parameters checked once, at a
#      change, by sparky_model_init); the tick's budget is in cycles, judged
#      on section 7's bracket: MET when the upper estimate of every tick
#      class is within it, NOT MET when the lower estimate of one is beyond
#      it, otherwise undecided;
#   7. the cycle bracket (cyclemodel.py): the count run again under
#      -singlestep -d exec,nochain (every executed instruction) and once
#      more with -d cpu filtered to the register-based loads (their
#      addresses), each executed instruction costed from the Cortex-M4 TRM's
#      timings by its disassembly: a lower estimate (zero wait states,
#      smallest counts) and an upper one (largest counts, flash at 5 wait
#      states without the ART, fetch not overlapped), per HOT call and per
#      tick class, with the model's calibration on known streams.
# The budgets (300 instructions, 2 % tick, 4 KiB, 256 B stack) are goals:
# reported, they do not change the exit status.  The
# fixed-cost properties do (the same ones make check-mcu-fixed-cost checks,
# see check-fixed-cost.sh): exit status 1 when a hot-path function branches,
# when a HOT function's instruction count varies between inputs or is not
# measured, or when a tool or the measurement failed; 0 otherwise.  So does
# the cycle model's own check (section 7): a traced instruction it cannot
# cost, a trace that disagrees with the counts, a calibration off the TRM.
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

# The HOT functions as sparky.h and full.h mark them, as the float build's symbols.
hot=$(python3 "$(dirname "$0")/hot_functions.py" lib/include/sparky/sparky.h lib/include/sparky/full.h lib/include/sparky/ctrl.h) || { echo "report: cannot list the HOT functions of sparky.h and full.h"; exit 1; }
hot_syms=$(echo "$hot" | sed 's/^sparky_/sparky_f32_/' | tr '\n' ' ')

{
echo "== firmware report: STM32F405 (Cortex-M4F), sparky $(sed -n 's/^#define SPARKY_VERSION_STRING "\(.*\)"/\1/p' lib/include/sparky/sparky.h)"
echo "toolchain: $(arm-none-eabi-gcc --version | head -1); $($qemu -version 2>/dev/null | head -1 || true)"
echo "library objects built with: ${ARM_LIB_OPT_USED:-(not given)} (firmware/stm32.mk ARM_LIB_OPT, ARM_LIB_OPT_<file>;"
echo "  make firmware-opt-compare measures the alternatives)"
echo "loop flags after those: ${ARM_LIB_LOOPS_USED:-(none)} (firmware/stm32.mk ARM_LIB_LOOPS_<file>)"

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
read -r lt lr < <("$(dirname "$0")/libsize.sh" "$map" "$armobj/lib")
read -r tt tr < <("$(dirname "$0")/libsize.sh" "$tmap" "$armobj/lib")
echo "flash image (what the core links):      code $lt B + read-only data $lr B = $((lt + lr)) B   <- the budget's figure"
echo "self-test image (every HOT function):   code $tt B + read-only data $tr B = $((tt + tr)) B   (information)"
for o in "$armobj"/lib/*.o; do arm-none-eabi-nm --defined-only "$o" | awk '$2 ~ /^[tT]$/ {print $3}'; done | sort -u > "$tmp/libsyms"
libfuncs() { # elf -> "  name size" of the library's functions linked into it, largest first
  arm-none-eabi-nm -S --size-sort "$1" | awk '$3 ~ /^[tT]$/' > "$tmp/syms"
  awk 'function hex(h,   i, c, v) { sub(/^0x/, "", h); v = 0; h = tolower(h); for (i = 1; i <= length(h); i++) { c = index("0123456789abcdef", substr(h, i, 1)); if (c == 0) break; v = v * 16 + c - 1 }; return v } NR==FNR { lib[$1] = 1; next } ($4 in lib) { printf "  %-34s %5d B\n", $4, hex($2) }' "$tmp/libsyms" "$tmp/syms" | sort -k2 -n -r
}
echo "per function, flash image (the core's calls: model init at a parameter change; per tick linearize,"
echo "torque range, inverse, evaluate; params_validate for ParamSet):"
libfuncs "$elf"
echo "per function, self-test image (every HOT function):"
libfuncs "$telf"

# ---- 3. stack ------------------------------------------------------------------
echo
echo "== 3. stack use per function (-fstack-usage; build limits: library $lib_stack B, port/core 512 B, self-test 1024 B)"
echo "library (goal <= 256 B per call):"
cat "$armobj"/lib/*.su | awk -F'\t' '{ split($1, a, ":"); printf "  %-34s %4d B %s\n", a[4], $2, $3 }' | sort -k2 -n -r
libmax=$(cat "$armobj"/lib/*.su | awk -F'\t' '$2 > m { m = $2 } END { print m + 0 }')
echo "core and port, the 8 largest:"
cat "$armobj"/fw/*/*.su "$armobj"/port/*.su 2>/dev/null | awk -F'\t' '{ split($1, a, ":"); printf "  %-34s %4d B %s\n", a[4], $2, $3 }' | sort -k2 -n -r | head -8

echo "worst call chains (-fcallgraph-info=su; indirect calls through fw_hw assumed to reach any HAL function):"
# The firmware's own entry points, then the library functions the core calls
# (fw_core_evaluate and control(): the tick's library calls), then every HOT
# function of sparky.h and full.h as an entry point of its own.
fw_lib="sparky_f32_model_init sparky_f32_model_linearize sparky_f32_linear_torque_range sparky_f32_linear_inverse sparky_f32_linear_evaluate"
roots="main fw_core_tick fw_core_evaluate TIM2_IRQHandler $fw_lib"
for f in $hot_syms; do case " $roots " in *" $f "*) ;; *) roots="$roots $f" ;; esac; done
python3 "$(dirname "$0")/stackdepth.py" "$(echo $roots | tr ' ' ',')" \
  hal_send,hal_receive,hal_now_us,hal_set_torque,hal_cycles,hal_bus_status bxcan \
  "$armobj"/lib/*.ci "$armobj"/fw/*/*.ci "$armobj"/port/*.ci > "$tmp/depth"
awk -v fwlib=" $fw_lib " '
  $1 != "stack-depth" || $3 !~ /^[0-9]+$/ { other[++no] = $0; next }
  $2 ~ /^sparky_f32_/ && index(fwlib, " " $2 " ") { lib[++nl] = $0; next }
  $2 ~ /^sparky_f32_/ { hot[++nh] = $0; next }
  { fw[++nf] = $0 }
  END {
    print "  the firmware (main: the flash image; fw_core_tick: one tick; fw_core_evaluate: the setpoint):"
    for (i = 1; i <= nf; i++) print "    " fw[i]
    print "  the library functions the core calls (whole call, each):"
    for (i = 1; i <= nl; i++) print "    " lib[i]
    print "  every other HOT function of sparky.h and full.h as an entry point:"
    for (i = 1; i <= nh; i++) print "    " hot[i]
    for (i = 1; i <= no; i++) print "  " other[i]
  }' "$tmp/depth"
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
echo "   signs and its edges, the domain limit and beyond, NaN, +-inf, -0, subnormal, 3e38; the full model's"
echo "   functions 16 cases of their own: every contact mode, NaN/inf/out-of-domain state and input, invalid modes,"
echo "   parameters and body parameters, ill-posed, overflow, angles in every quadrant)"
timeout 300 $qemu -icount shift=10 -semihosting-config enable=on,target=native,arg=count -kernel "$telf" > "$tmp/icount.log" 2>&1
irc=$?
cp "$tmp/icount.log" "$fwb/icount.log"
grep '^icount-calibration' "$tmp/icount.log"
awk '/^icount-summary / { printf "  %-24s %6d instructions  %s%s\n", $2, $3, $4, ($4 == "same" ? " for every input" : " (min " $5 ", max " $6 ")") }' "$tmp/icount.log"
grep '^icount-core:' "$tmp/icount.log"
sed -n 's/^icount-core-class \(.*\)/  fw_core_tick, \1/p' "$tmp/icount.log"
echo "(counts include the wrapper's argument set-up, a few instructions; icount exit status $irc:"
echo " 0 = every library function had the same count for every input)"
cnt() { awk -v f="$1" '$1 == "icount-summary" && $2 == f { print $3 }' "$tmp/icount.log"; }
fwd=$(cnt sparky_model_forward)
fwd_raw=$(cnt sparky_forward)
c_lin=$(cnt sparky_model_linearize) c_rng=$(cnt sparky_linear_torque_range)
c_inv=$(cnt sparky_linear_inverse) c_ev=$(cnt sparky_linear_evaluate) c_init=$(cnt sparky_model_init)
tick_mean=$(sed -n 's/^icount-core: min [0-9]*, mean \([0-9]*\),.*/\1/p' "$tmp/icount.log")
tick_max=$(awk '$1 == "icount-summary" && $2 == "fw_core_tick" { print $6 }' "$tmp/icount.log")
tick_min=$(awk '$1 == "icount-summary" && $2 == "fw_core_tick" { print $5 }' "$tmp/icount.log")
varies=$(awk '$1 == "icount-summary" && $2 != "fw_core_tick" && $4 != "same" { printf " %s", $2 }' "$tmp/icount.log")

# The cycle model (section 7): the count run traced twice more (cycles.sh).
cyc_ok=0
"$(dirname "$0")/cycles.sh" "$qemu" "$telf" "$tmap" "$tmp/icount.log" "$tmp/cycles" && cyc_ok=1

# ---- 6. budgets -------------------------------------------------------------------
echo
echo "== 6. budgets"
verdict() { if [ "$1" = 1 ]; then echo "MET"; else echo "NOT MET"; fi; }
for v in fwd fwd_raw c_lin c_rng c_inv c_ev c_init tick_max tick_min tick_mean; do
  [ -n "${!v}" ] || printf -v "$v" '%s' 999999
done
echo "forward dynamics + constraints <= 300 instructions per call: sparky_model_forward $fwd -> $(verdict $((fwd <= 300)))"
echo "  (on a model whose parameters sparky_model_init checked once, $c_init instructions at a parameter change,"
echo "  not per call; with the check on every call, sparky_forward: $fwd_raw; on a linearisation, sparky_linear_evaluate: $c_ev)"
echo "whole control tick <= 2 % of 168 MHz at 1 kHz = 3360 cycles: fw_core_tick executes $tick_min..$tick_max instructions,"
echo "  mean $tick_mean, over the scripted ticks (cycles >= instructions on the Cortex-M4; VDIV/VSQRT take 14 cycles, loads 2)"
# Instructions are a lower bound of cycles (qemu has no cycle model and no
# DWT): a count above the budget shows it is not met; one below does not show
# it is.  The divisions and square roots the tick's library calls execute
# (static counts along the calls, exact for branch-free code) add 13 cycles each.
ndiv=$(arm-none-eabi-objdump -d --no-show-raw-insn "$elf" | awk -v roots="$fw_lib" '
  /^[0-9a-f]+ <[^>]+>:$/ { f = $2; gsub(/[<>:]/, "", f); next }
  f != "" && /\tv(div|sqrt)/ { d[f]++ }
  f != "" && match($0, /\tbl?(\.[nw])?\t[0-9a-f]+ <[^>+]+>$/) { t = substr($0, RSTART, RLENGTH); sub(/.*</, "", t); sub(/>.*/, "", t); if (t != f) { nc[f]++; callee[f, nc[f]] = t } }
  function dyn(g,   k, v) { if (g in memo) return memo[g]; v = d[g] + 0; for (k = 1; k <= nc[g]; k++) v += dyn(callee[g, k]); memo[g] = v; return v }
  END { n = split(roots, r, " "); tot = 0; for (i = 1; i <= n; i++) if (r[i] != "sparky_f32_model_init" && r[i] != "sparky_f32_linear_inverse") tot += dyn(r[i]); print tot }')
# The verdict on cycles (section 7): a class is MET when its upper estimate
# is within 3360, NOT MET when its lower one is beyond, undecided between;
# the tick as a whole MET only when every class is.  Without the cycle
# model, instructions (a lower bound of cycles) can only show NOT MET.
cyc_verdict() { # lower upper
  if [ "$2" -le 3360 ]; then echo "MET"
  elif [ "$1" -gt 3360 ]; then echo "NOT MET"
  else echo "undecided (bracket straddles the budget)"; fi
}
tick_verdict() { if [ "$1" -gt 3360 ]; then echo "NOT MET"; else echo "not shown (instructions are a lower bound of cycles; no cycle bracket)"; fi; }
awk '$1 == "icount-core-class" { printf "  %-12s %3d ticks %s instructions\n", $2, $3, $5 }' "$tmp/icount.log" > "$tmp/classes"
if [ "$cyc_ok" = 1 ] && grep -q '^cycles-verdict ' "$tmp/cycles"; then
  read -r all_lo all_hi < <(awk '$1 == "cycles-verdict" { if ($3 > lo) lo = $3; if ($4 > hi) hi = $4 } END { print lo + 0, hi + 0 }' "$tmp/cycles")
  echo "  -> $(cyc_verdict "$all_lo" "$all_hi") on cycles (section 7: worst lower estimate $all_lo, worst upper $all_hi; MET needs"
  echo "     every class's upper <= 3360, NOT MET any class's lower > 3360; per class, worst lower..worst upper):"
  while read -r name n _ range _; do
    clo= chi=
    read -r clo chi < <(awk -v c="$name" '$1 == "cycles-verdict" && $2 == c { print $3, $4 }' "$tmp/cycles")
    printf "  %-12s %3d ticks %13s instructions, worst cycles %5s..%-5s -> %s\n" "$name" "$n" "$range" "${clo:-?}" "${chi:-?}" \
      "$(if [ -n "${clo:-}" ]; then cyc_verdict "$clo" "$chi"; else tick_verdict "${range#*..}"; fi)"
  done < "$tmp/classes"
else
  echo "  -> $(tick_verdict "$tick_max"); the quietest tick: $(tick_verdict "$tick_min") (the cycle model failed: section 7)"
  while read -r name n _ range _; do
    printf "  %-12s %3d ticks %13s instructions -> %s\n" "$name" "$n" "$range" "$(tick_verdict "${range#*..}")"
  done < "$tmp/classes"
fi
echo "  (quiet: no frame in or out; sending-only: periodic frames out; receiving: 1..16 frames in; burst: beyond 16;"
echo "  boot: the first tick, once after reset: parameter check, first evaluation, Version and the heartbeat group)"
echo "  a tick evaluates only when the setpoint or the parameters changed (a Command, a ParamSet, the watchdog);"
echo "  otherwise it reuses the last evaluation: the quiet ticks run no library code.  A new setpoint at the kept"
echo "  configuration (theta, phi, contact mode, direction) keeps the linearisation and the range; the forward"
echo "  solution (sparky_linear_evaluate $c_ev) is computed when Telemetry needs it, after the torque changed."
echo "  A new configuration: sparky_model_linearize $c_lin + sparky_linear_torque_range $c_rng"
echo "  = $((c_lin + c_rng)) instructions (+ sparky_linear_inverse $c_inv in accel mode; a second one only when the"
echo "  newest Command of a tick fails it); with the forward solution $((c_lin + c_rng + c_ev)) and $ndiv VDIV/VSQRT"
echo "  (+$((13 * ndiv)) cycles beyond one per instruction);"
echo "  the rest is frames: with the defaults 6 Telemetry frames every 10th tick, 8 heartbeat-group frames"
echo "  every 100th (never in the same tick), and the decoding of what arrived; on the board, Timing.TickCycles (the DWT counter) gives the cycles"
# The budget names a share of the core as well: the sustained load of the
# tick at the default rates, for three Command patterns (section 7 builds it
# from the scripted ticks).  Information beside the verdict, which stays on
# the worst single tick.
if [ "$cyc_ok" = 1 ] && grep -q '^  cycles-share ' "$tmp/cycles"; then
  echo "  sustained share of the core (information; the verdict above is on the worst single tick), section 7:"
  awk '$1 == "cycles-share" { r = $4; sub(/\/s$/, "", r); printf "    %-6s %4s new configurations/s: %s..%s %% of the core (lower..upper; budget 2 %%)\n", $2, r, $6, $9 }' "$tmp/cycles"
  awk 'function n(x) { return x < 0 ? "over 2 % even with no new configuration" : "up to " x " new configurations/s" }
       $1 == "cycles-share-max" { printf "    %-6s within 2 %%: %s on the upper estimate, %s on the lower\n", $2, n($6), n($4) }' "$tmp/cycles"
  echo "    (a new configuration: a Command with a new setpoint at a new theta, phi, contact mode or direction;"
  echo "    none: no Command between them; stream: a Command every tick, repeating the setpoint between them;"
  echo "    every: a new setpoint every tick, a new torque or acceleration at the kept configuration between them)"
fi
echo "library code <= 4 KiB of flash: $((lt + lr)) B linked in the flash image -> $(verdict $((lt + lr <= 4096)))"
echo "  (every HOT function, as the self-test image links them: $((tt + tr)) B)"
fwchain=$(awk -v fwlib=" $fw_lib " '$1 == "stack-depth" && index(fwlib, " " $2 " ") && $3 > m { m = $3; w = $2 } END { print m + 0, w }' "$tmp/depth")
libchain=$(awk '$1 == "stack-depth" && $2 ~ /^sparky_f32_/ && $3 > m { m = $3; w = $2 } END { print m + 0, w }' "$tmp/depth")
echo "library stack <= 256 B per call: largest single frame $libmax B -> $(verdict $((libmax <= 256))); whole call (the function"
echo "  and everything it calls): as the firmware calls the library, worst ${fwchain#* } ${fwchain%% *} B -> $(verdict $((${fwchain%% *} <= 256)));"
echo "  worst HOT entry point of sparky.h and full.h, ${libchain#* } ${libchain%% *} B -> $(verdict $((${libchain%% *} <= 256)))"
echo "main stack: worst chain ${main_depth:-?} B + 104 B exception frame <= $stack_reserved B reserved -> $(verdict $(( ${main_depth:-999999} + 104 <= stack_reserved )))"
echo "no heap in the flash image: $(if arm-none-eabi-nm "$elf" | grep -qw -e malloc -e _sbrk -e _malloc_r; then echo "malloc/_sbrk linked -> NOT MET"; else echo "no malloc/_sbrk linked -> MET"; fi)"
echo "hot path without branches or loops: $branch_verdict -> $(verdict $([ "$branch_verdict" = PASS ] && echo 1 || echo 0))"
echo "same instruction count for every input: $(if [ -z "$varies" ]; then echo "all equal -> MET"; else echo "varies for$varies -> NOT MET"; fi)"

# ---- 7. cycle bracket ---------------------------------------------------------
echo
echo "== 7. cycle bracket from the executed instruction stream (cyclemodel.py; qemu -singlestep -d exec,nochain"
echo "   of the count run, load addresses from -d cpu; qemu has no cycle model: this is a model, not a measurement)"
grep -v '^cycles-verdict \|^cycles-each ' "$tmp/cycles"
grep '^cycles-each ' "$tmp/cycles" > "$fwb/cycles-per-tick.txt" || true
echo "(each tick that is not quiet: $fwb/cycles-per-tick.txt)"
} 2>&1 | tee "$out.tmp"
mv "$out.tmp" "$out"
echo "(report written to $out)"
cyc_status=$(sed -n 's/^cycles-check: //p' "$out")
echo "cycle model (section 7): ${cyc_status:-FAIL}"
echo
echo "== fixed-cost properties (must hold; the same checks as make check-mcu-fixed-cost)"
"$(dirname "$0")/check-fixed-cost.sh" "$qemu" "$telf" "$map" "$fwb/fixed-cost" "$armobj/lib" "$fwb/icount.log" "$tmp/cycles"
frc=$?
[ "${cyc_status:-FAIL}" = PASS ] || exit 1
exit "$frc"
