#!/usr/bin/env bash
# fixedcost.sh - instructions per call of the library's HOT functions under
# callgrind, over the 16 input cases of bench/fixedcost.c (normal, NaN,
# infinite, singular, subnormal, invalid parameters, bad enums, ill-posed),
# in both precisions; and the floating-point operation count of one
# sparky_forward() call (bench/flops.py).
#
# Usage: bench/fixedcost.sh [--smoke] [--out FILE]
#   --smoke: only sparky_forward, both precisions.
# Prints a table; with --out, "key value" lines.  Fails when any function's
# count differs between inputs (min != max) or a case's flags are wrong.
set -euo pipefail
BIN=${BIN:-build/bin}
PY=${PY:-python3}
smoke=0
out=""
while [ $# -gt 0 ]; do
  case "$1" in
    --smoke) smoke=1 ;;
    --out) out=$2; shift ;;
    *) echo "usage: $0 [--smoke] [--out FILE]" >&2; exit 2 ;;
  esac
  shift
done
command -v valgrind >/dev/null || { echo "fixedcost: valgrind not installed (make deps)" >&2; exit 1; }
if [ $smoke = 1 ]; then fns="forward model_forward"; else fns="forward model_forward linearize inverse torque_range envelope push_pull params_check sincos"; fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
kv=$tmp/kv
: > "$kv"
fail=0
printf '%-6s %-14s %8s %8s %6s  %s\n' build function min max cases verdict
for prec in d f; do
  if [ $prec = d ]; then exe=$BIN/bench_fixedcost; pre=sparky_; else exe=$BIN/bench_fixedcost_f32; pre=sparky_f32_; fi
  for fn in $fns; do
    dir=$tmp/$prec-$fn
    mkdir -p "$dir"
    extra=()
    if [ "$fn" = forward ] || [ "$fn" = model_forward ]; then
      extra=(--dump-instr=yes --dump-line=no --compress-pos=no --compress-strings=no)
    fi
    if ! valgrind --tool=callgrind --collect-atstart=no --toggle-collect="$pre$fn" "${extra[@]}" \
        --callgrind-out-file="$dir/cg.out" "$exe" "$fn" > "$dir/stdout" 2> "$dir/stderr"; then
      echo "fixedcost: $exe $fn failed under callgrind:" >&2
      tail -n 5 "$dir/stderr" >&2
      fail=$((fail + 1))
      continue
    fi
    ncase=$(wc -l < "$dir/stdout")
    counts=$(for f in "$dir"/cg.out.*; do sed -n 's/^totals: //p' "$f"; done | sort -n)
    ndump=$(echo "$counts" | grep -c . || true)
    min=$(echo "$counts" | head -n 1)
    max=$(echo "$counts" | tail -n 1)
    verdict=ok
    if [ "$ndump" != "$ncase" ] || [ "$ncase" -lt 16 ] || [ -z "$min" ] || [ "$min" -le 0 ]; then
      verdict="FAILED (dumps $ndump, cases $ncase)"; fail=$((fail + 1))
    elif [ "$min" != "$max" ]; then
      verdict="FAILED: count depends on the input"; fail=$((fail + 1))
    fi
    printf '%-6s %-14s %8s %8s %6s  %s\n' $prec "$fn" "$min" "$max" "$ncase" "$verdict"
    echo "ir_${prec}_${fn}_min $min" >> "$kv"
    echo "ir_${prec}_${fn}_max $max" >> "$kv"
    echo "ir_${prec}_${fn}_cases $ncase" >> "$kv"
    if [ "$fn" = forward ] || [ "$fn" = model_forward ]; then
      # cg.out.1 is the first case (normal-forward): one call.
      if ! $PY bench/flops.py "$exe" "$dir/cg.out.1" 1 > "$dir/flops"; then
        fail=$((fail + 1))
      else
        if [ "$fn" = forward ]; then fpre=fp_${prec}_; else fpre=fp_model_${prec}_; fi
        sed "s/^/$fpre/" "$dir/flops" >> "$kv"
        f=$(sed -n 's/^flops //p' "$dir/flops")
        echo "        flops per call ($prec): $f  ($(tr '\n' ' ' < "$dir/flops"))"
        if ! [ "${f%.*}" -gt 50 ] 2>/dev/null; then echo "fixedcost: implausible flop count '$f'" >&2; fail=$((fail + 1)); fi
      fi
    fi
  done
done
if [ -n "$out" ]; then cp "$kv" "$out"; fi
echo "fixed cost: $fail problem(s)"
[ $fail -eq 0 ]
