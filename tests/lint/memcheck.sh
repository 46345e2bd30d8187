#!/usr/bin/env bash
# memcheck.sh - valgrind memcheck over the CLI's end-to-end runs and the fuzz
# regression drivers (make check-memcheck, tests/lint/lint.mk).
#
#   memcheck.sh BIN_DIR FUZZ_DIR OUT_DIR MODE
#     MODE valgrind: every command runs under valgrind memcheck; a run fails
#                    when valgrind reports an error or a leak (exit 99), or
#                    when the program's exit status is not the expected one;
#     MODE asan:     the build is SANITIZE=1 (ASan and valgrind exclude each
#                    other): the same commands run directly, and ASan/UBSan
#                    (built in) do the memory checking.
#
# Every command is printed with its result; a command whose binary does not
# exist is listed as NOT RUN and counted as failed (make builds every binary
# named here first, so a missing one means a check was silently lost).
# Prints "N passed, N failed" last.
set -u
bin=$1 fuzz=$2 out=$3 mode=$4
mkdir -p "$out"
pass=0 fail=0 notrun=0
VG=(valgrind --quiet --error-exitcode=99 --leak-check=full --show-leak-kinds=definite,indirect,possible
    --errors-for-leak-kinds=definite,indirect,possible --track-origins=yes)

# run NAME EXPECTED_STATUS CMD...
run() {
  local name=$1 want=$2
  shift 2
  if [ ! -x "$1" ]; then
    echo "NOT RUN  $name: $1 does not exist"
    notrun=$((notrun + 1))
    return
  fi
  local log="$out/$name.log"
  local rc
  if [ "$mode" = valgrind ]; then
    "${VG[@]}" --log-file="$out/$name.vg" "$@" >"$log" 2>&1
    rc=$?
  else
    "$@" >"$log" 2>&1
    rc=$?
  fi
  local vgerr=""
  if [ "$mode" = valgrind ] && [ -s "$out/$name.vg" ]; then
    vgerr=" (valgrind: $(grep -c '==[0-9]*== ' "$out/$name.vg") report lines in $out/$name.vg)"
  fi
  local shown=${SHOW:-$*}
  if [ "$rc" -eq "$want" ] && [ -z "$vgerr" ]; then
    echo "ok       $name: exit $rc: $shown"
    pass=$((pass + 1))
  else
    echo "FAIL     $name: exit $rc, expected $want$vgerr: $shown"
    [ -s "$out/$name.vg" ] && head -n 30 "$out/$name.vg"
    tail -n 5 "$log"
    fail=$((fail + 1))
  fi
}

D="$bin/sparky-dyn"
tmp="$out/files"
mkdir -p "$tmp"
printf 't,torque,theta,phi\n0,10,1.2,0.1\n0.5,14,1.3,0.1\n1,8,1.2,0\n' >"$tmp/profile.csv"
printf 't,torque,theta\n0,1,2\n' >"$tmp/bad-profile.csv"
printf 'm1 = 1.5\nm1 = 2\n' >"$tmp/bad.params"

# End-to-end runs of the CLI (a representative set; small grids).
run eval 0 "$D" eval --format csv
run eval-json 0 "$D" eval --format json --theta 1.2 --phi 0.05 --torque 12 --mode lift-push
run eval-rest 0 "$D" eval --direction rest --torque 0
run simulate 0 "$D" simulate --duration 0.5 --dt-out 0.05 --v0 0.2 --format csv
run simulate-profile 0 "$D" simulate --profile "$tmp/profile.csv" --duration 1 --dt-out 0.1 --format csv
run simulate-track 0 "$D" simulate --track-velocity 0.3 --duration 0.5 --dt-out 0.05 --format csv
run simulate-file 0 "$D" simulate --duration 0.2 --dt-out 0.05 --format csv -o "$tmp/sim.csv" --gnuplot "$tmp/sim.gp"
run sweep 0 "$D" sweep --vary theta=0.2:1.4:7 --vary torque=0:40:5 --format csv
run sweep-stats 0 "$D" sweep --vary theta=0.2:1.4:7 --stats --format csv
run push-pull 0 "$D" push-pull --vary M=5:40:4 --theta-grid 0.2:1.4:7 --phi-grid -0.3:0.3:5 --format csv
run envelope 0 "$D" envelope --theta-grid 0.2:1.4:7 --phi-grid -0.3:0.3:5 --format csv
run version 0 "$D" --version
run help 0 "$D" eval --help
# Bad input: exit status 2 and no leak on the error paths.
run bad-subcommand 2 "$D" frobnicate
run bad-number 2 "$D" eval --theta abc
run bad-nan 2 "$D" eval --torque nan
run bad-set-key 2 "$D" eval --set nope=1
run bad-set-value 2 "$D" eval --set m1=-1
run bad-params-file 2 "$D" eval --params "$tmp/bad.params"
run missing-params-file 2 "$D" eval --params "$tmp/does-not-exist.params"
run bad-profile 2 "$D" simulate --profile "$tmp/bad-profile.csv"
run bad-vary 2 "$D" sweep --vary theta=1:0
run bad-missing-value 2 "$D" simulate --duration
run bad-direction 2 "$D" eval --direction sideways

# The fuzz regression drivers over their corpora (library, firmware core,
# CLI parsers): the fuzzers' inputs replayed under memcheck.
for drv in "$fuzz"/regress_*; do
  [ -x "$drv" ] || continue
  name=${drv##*/regress_}
  files=$(find "tests/fuzz/corpus/$name" "tests/fuzz/regress/$name" -type f 2>/dev/null | sort)
  [ -n "$files" ] || continue
  # shellcheck disable=SC2086
  SHOW="$drv <$(echo "$files" | wc -l) inputs of tests/fuzz/{corpus,regress}/$name>" run "fuzz-$name" 0 "$drv" $files
done
if ! ls "$fuzz"/regress_* >/dev/null 2>&1; then
  echo "NOT RUN  fuzz regression drivers: none built in $fuzz"
  notrun=$((notrun + 1))
fi

echo "memcheck ($mode): $pass passed, $fail failed, $notrun not run (binary missing; counted as failed)"
fail=$((fail + notrun))
if [ $((pass + fail)) -eq 0 ]; then
  echo "memcheck: nothing could run"
  fail=1
fi
echo "$pass passed, $fail failed"
test "$fail" -eq 0
