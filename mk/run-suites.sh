#!/bin/bash
# run-suites.sh - the suite runner of `make check`.
#
#   mk/run-suites.sh MAKE MARK SUITE...
#
# Runs `MAKE --no-print-directory SUITE` for each SUITE, one after another,
# each under a "=== SUITE" header, and counts it as passed, failed or
# skipped.  A suite that is skipped on request (SPARKY_SKIP_VCAN=1) creates
# the file named by SPARKY_CHECK_SKIP_FILE, which is MARK while the suites
# run; a suite that exits 0 having created it counts as skipped, not passed.
# When this run counts a skipped suite and SPARKY_CHECK_SKIP_FILE was set
# on entry (this run is itself a suite of an outer run: check-sanitize), the
# outer run's file is created too, so the outer run counts it as skipped.
#
# Each suite ends with a "=== SUITE: passed|FAILED|skipped in S s" line (its
# wall time, so that a CI log shows where the time goes), and the summary
# lists every suite's time.  The last line is "N passed, N failed"
# (", N skipped" when any were); the exit status is 0 when none failed.
make=$1
mark=$2
shift 2

outer_mark="${SPARKY_CHECK_SKIP_FILE:-}"
export SPARKY_CHECK_SKIP_FILE="$mark"
mkdir -p "$(dirname "$mark")"
# Wall-clock time since the epoch in tenths of a second (GNU date).
now_ds() { t=$(date +%s%N); echo $((t / 100000000)); }
# Tenths of a second as "S.D".
fmt_ds() { echo "$(($1 / 10)).$(($1 % 10))"; }
pass=0; fail=0; skip=0; failed=""; skipped=""; times=""
start_all=$(now_ds)
for t in "$@"; do
  echo "=== $t"; rm -f "$mark"
  start=$(now_ds)
  if ! $make --no-print-directory $t; then fail=$((fail+1)); failed="$failed $t"; verdict=FAILED
  elif [ -e "$mark" ]; then skip=$((skip+1)); skipped="$skipped $t"; verdict=skipped
  else pass=$((pass+1)); verdict=passed; fi
  took=$(fmt_ds $(($(now_ds) - start)))
  echo "=== $t: $verdict in $took s"
  times="$times$(printf '  %-24s %7s s' "$t" "$took")
"
done
rm -f "$mark"
echo "=== check times (wall clock, one suite after another):"
printf '%s' "$times"
echo "  $(printf '%-24s %7s s' total "$(fmt_ds $(($(now_ds) - start_all)))")"
echo "=== check summary: suites${failed:+ failed:$failed}${skipped:+ skipped:$skipped}"
if [ $skip -gt 0 ]; then
  echo "$pass passed, $fail failed, $skip skipped"
  if [ -n "$outer_mark" ]; then : > "$outer_mark"; fi
else echo "$pass passed, $fail failed"; fi
test $fail -eq 0
