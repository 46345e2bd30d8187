#!/bin/bash
# opt-compare.sh MAKE BUILD
#
# make firmware-opt-compare: the library's flash size against its instruction
# counts on the emulated Cortex-M4F for three ways of compiling lib/src for
# the MCU (firmware/stm32.mk ARM_LIB_OPT and ARM_LIB_OPT_<file>):
#   O2     every library object -O2 (the default)
#   Os     every library object -Os
#   mixed  -Os, but dynamics.c and model.c (the linearisation, the forward
#          solution, sparky_model_forward: the tick's work) -O2
# Each is built and measured by `make firmware-report` in its own tree
# BUILD-opt-NAME (a minute or so each, one after the other).  Prints one
# table; exit status 1 when a build or a report failed (its log is named).
set -u
[ $# -eq 2 ] || { echo "usage: opt-compare.sh MAKE BUILD" >&2; exit 2; }
make=$1 base=$2
names="O2 Os mixed"
declare -A opts=(
  [O2]="ARM_LIB_OPT=-O2 ARM_LIB_OPT_dynamics=-O2 ARM_LIB_OPT_model=-O2"
  [Os]="ARM_LIB_OPT=-Os ARM_LIB_OPT_dynamics=-Os ARM_LIB_OPT_model=-Os"
  [mixed]="ARM_LIB_OPT=-Os ARM_LIB_OPT_dynamics=-O2 ARM_LIB_OPT_model=-O2"
)
funcs="sparky_model_forward sparky_model_linearize sparky_linear_torque_range sparky_linear_evaluate sparky_model_init"
fail=0
rows=()
for n in $names; do
  b=$base-opt-$n
  log=$b/opt-compare.log
  mkdir -p "$b"
  # shellcheck disable=SC2086 # the options are words
  if ! nice $make --no-print-directory BUILD="$b" ${opts[$n]} firmware-report > "$log" 2>&1; then
    echo "opt-compare: $n: firmware-report failed (log: $log)"
    fail=1
    continue
  fi
  rep=$b/firmware/report.txt ilog=$b/firmware/icount.log
  flash=$(sed -n 's/^flash image (what the core links): .*= \([0-9]*\) B.*/\1/p' "$rep")
  row=$(printf "%-6s %6s B" "$n" "$flash")
  for f in $funcs; do
    row="$row $(printf "%7s" "$(awk -v f="$f" '$1 == "icount-summary" && $2 == f { print $3 }' "$ilog")")"
  done
  tick=$(sed -n 's/^icount-core: min \([0-9]*\), mean \([0-9]*\), max \([0-9]*\).*/\1 \2 \3/p' "$ilog")
  rows+=("$row $(printf "%6s %6s %6s" $tick)")
done
echo "library flash (linked in the flash image) and instructions per call on the emulated Cortex-M4F:"
printf "%-6s %8s %7s %7s %7s %7s %7s %6s %6s %6s\n" opt flash m_fwd m_lin l_range l_eval m_init "tick" mean max
for r in "${rows[@]}"; do echo "$r"; done
echo "(m_fwd sparky_model_forward, m_lin sparky_model_linearize, l_range sparky_linear_torque_range,"
echo " l_eval sparky_linear_evaluate, m_init sparky_model_init; tick: fw_core_tick's quietest scripted tick)"
exit $fail
