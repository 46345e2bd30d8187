#!/usr/bin/env bash
# run.sh - instruction counts per call of every hot-path function, under
# valgrind's callgrind, for the double and the float build.
#
#   tests/fixedcost/run.sh OUTDIR DRIVER_DOUBLE DRIVER_FLOAT
#
# Each driver calls every function once per input through a wrapper fcw_<f>
# (driver.c; fcw_sine for sparky_sin: no wrapper's name may begin with
# another's, or callgrind's --dump-after options interfere).  Callgrind collects only inside the wrappers
# (--toggle-collect='fcw_*', --collect-atstart=no) and dumps one profile
# part after every wrapper call (--dump-after=fcw_<f>, --combine-dumps=yes),
# so each part's "summary:" is the exact instruction count of one call
# (library function plus the wrapper's constant call/return overhead).
#
# Prints "FUNCTION: instructions per call: min N max N" per function and
# precision (FUNCTION is the library's symbol: sparky_* double,
# sparky_f32_* float), then "instructions per call: min N max N" for the
# function with the widest spread (min == max there means every function is
# fixed-cost), then, last, "N passed, N failed" (functions with min == max).
# Exits non-zero if any function's count varies or a call went uncounted.
set -euo pipefail

out=$1
shift
funcs=(sincos sine cos params_check linearize forward inverse residuals torque_range envelope push_pull
       corner_tip_lift model_init model_forward model_linearize linear_evaluate linear_torque_range
       linear_inverse linear_envelope body_params_check full_model_init full_evaluate full_impulse
       full_energy control_loop ctrl_step ctrl_reset ctrl_set_phase ctrl_push_reset ctrl_push_step)
mkdir -p "$out"
dump_opts=()
for f in "${funcs[@]}"; do dump_opts+=("--dump-after=fcw_$f"); done

results=$out/results.txt
: > "$results"
for driver in "$@"; do
  case "$driver" in
    *f32*) prefix=sparky_f32_ ;;
    *) prefix=sparky_ ;;
  esac
  tag=$(basename "$driver")
  cg=$out/$tag.callgrind
  rm -f "$cg"
  valgrind --tool=callgrind --callgrind-out-file="$cg" --collect-atstart=no \
    --toggle-collect='fcw_*' "${dump_opts[@]}" --combine-dumps=yes --dump-line=no \
    --log-file="$out/$tag.valgrind.log" "$driver" > "$out/$tag.calls"
  # One line per function: name calls-made calls-counted min max; plus the
  # instructions collected outside any wrapper (must be 0).
  awk -v prefix="$prefix" -v calls="$out/$tag.calls" '
    BEGIN {
      while ((getline line < calls) > 0) {
        split(line, w, " ");
        if (w[1] == "calls") { made[w[2]] = w[3]; order[++n] = w[2]; }
      }
    }
    /^desc: Trigger:/ {
      trig = "";
      if (match($0, /--dump-after=[A-Za-z0-9_]+/)) trig = substr($0, RSTART + 13, RLENGTH - 13);
      else other = 1;
    }
    /^summary:/ {
      v = $2 + 0;
      if (trig != "") {
        cnt[trig]++;
        if (!(trig in mn) || v < mn[trig]) mn[trig] = v;
        if (!(trig in mx) || v > mx[trig]) mx[trig] = v;
      } else {
        outside += v;
      }
      trig = "";
    }
    END {
      for (i = 1; i <= n; ++i) {
        f = order[i]; name = f; sub(/^fcw_/, prefix, name);
        sub(/_sine$/, "_sin", name); # fcw_sine: see driver.c
        printf "%s %d %d %d %d\n", name, made[f], cnt[f] + 0, mn[f] + 0, mx[f] + 0;
      }
      printf "outside-wrappers %d 0 %d %d\n", outside + 0, outside + 0, outside + 0;
    }' "$cg" >> "$results"
done

pass=0
fail=0
worst_name=""
worst_min=0
worst_max=0
worst_spread=-1
while read -r name made counted min max; do
  if [ "$name" = outside-wrappers ]; then
    if [ "$made" -ne 0 ]; then
      echo "FAIL: $made instructions were collected outside the measured wrappers" >&2
      fail=$((fail + 1))
    fi
    continue
  fi
  if [ "$name" = sparky_control_loop ] || [ "$name" = sparky_f32_control_loop ]; then
    # the driver's own data-dependent loop: must vary, or the method is blind
    if [ "$min" -lt "$max" ] && [ "$counted" -eq "$made" ]; then
      echo "(control: a data-dependent loop in the driver measures min $min max $max, as it must)"
    else
      echo "FAIL: the control loop did not vary (min $min max $max): the measurement is blind" >&2
      fail=$((fail + 1))
    fi
    continue
  fi
  echo "$name: instructions per call: min $min max $max"
  ok=1
  if [ "$counted" -ne "$made" ] || [ "$made" -lt 1000 ]; then
    echo "FAIL $name: $made calls made, $counted counted (need >= 1000, all counted)" >&2
    ok=0
  fi
  if [ "$min" -ne "$max" ] || [ "$min" -le 0 ]; then
    echo "FAIL $name: the instruction count varies between calls (min $min, max $max)" >&2
    ok=0
  fi
  if [ $ok -eq 1 ]; then pass=$((pass + 1)); else fail=$((fail + 1)); fi
  spread=$((max - min))
  if [ $spread -gt $worst_spread ]; then
    worst_spread=$spread
    worst_name=$name
    worst_min=$min
    worst_max=$max
  fi
done < "$results"
calls=$(awk '$1 != "outside-wrappers" { print $2; exit }' "$results")
echo "($calls varied inputs per function and precision: valid, singular, NaN/inf, invalid parameters, bad enums, ill-posed, extreme)"
echo "overall, the widest spread of any function ($worst_name):"
echo "instructions per call: min $worst_min max $worst_max"
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
