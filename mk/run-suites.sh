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
# The last line is "N passed, N failed" (", N skipped" when any were);
# the exit status is 0 when none failed.
make=$1
mark=$2
shift 2

outer_mark="${SPARKY_CHECK_SKIP_FILE:-}"
export SPARKY_CHECK_SKIP_FILE="$mark"
mkdir -p "$(dirname "$mark")"
pass=0; fail=0; skip=0; failed=""; skipped=""
for t in "$@"; do
  echo "=== $t"; rm -f "$mark"
  if ! $make --no-print-directory $t; then fail=$((fail+1)); failed="$failed $t"
  elif [ -e "$mark" ]; then skip=$((skip+1)); skipped="$skipped $t"
  else pass=$((pass+1)); fi
done
rm -f "$mark"
echo "=== check summary: suites${failed:+ failed:$failed}${skipped:+ skipped:$skipped}"
if [ $skip -gt 0 ]; then
  echo "$pass passed, $fail failed, $skip skipped"
  if [ -n "$outer_mark" ]; then : > "$outer_mark"; fi
else echo "$pass passed, $fail failed"; fi
test $fail -eq 0
