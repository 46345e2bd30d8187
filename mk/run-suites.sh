#!/bin/bash
# run-suites.sh - the suite runner of `make check`.
#
#   mk/run-suites.sh MAKE MARK SUITE...
#
# Runs `MAKE --no-print-directory SUITE` for each SUITE and counts it as
# passed, failed or skipped.
#
# In the order given; with CHECK_JOBS=N (N > 1) up to N suites at once,
# except those named in CHECK_ALONE: such a suite waits until the suites
# running have ended and then runs by itself, the machine otherwise idle
# (suites that measure time or instructions, boot a VM, rebuild shared
# objects or use every core on their own).  The output of a suite that runs
# beside another is kept in a log and printed whole when it ends, under its
# "=== SUITE" header, so that the summaries stay readable; a suite that runs
# alone prints as it goes.  CHECK_JOBS=1 (or unset) runs every suite alone.
#
# Each suite ends with a "=== SUITE: passed|FAILED|skipped in S s" line (its
# wall time, so that a CI log shows where the time goes), and the summary
# lists every suite's time and the total.
#
# A suite that is skipped on request (SPARKY_SKIP_VCAN=1) creates the file
# named by SPARKY_CHECK_SKIP_FILE, which is MARK.SUITE while it runs; a
# suite that exits 0 having created it counts as skipped, not passed.  When
# this run counts a skipped suite and SPARKY_CHECK_SKIP_FILE was set on
# entry (this run is itself a suite of an outer run: check-sanitize), the
# outer run's file is created too, so the outer run counts it as skipped.
#
# The last line is "N passed, N failed" (", N skipped" when any were);
# the exit status is 0 when none failed.
make=$1
mark=$2
shift 2
jobs=${CHECK_JOBS:-1}
case $jobs in '' | *[!0-9]* | 0) echo "run-suites: CHECK_JOBS=$jobs: expected a whole number >= 1" >&2; exit 2 ;; esac
alone_list=" ${CHECK_ALONE:-} "

outer_mark="${SPARKY_CHECK_SKIP_FILE:-}"
unset SPARKY_CHECK_SKIP_FILE
logs=$(dirname "$mark")/check-logs
mkdir -p "$logs"
rm -f "$mark".*

# Wall-clock time since the epoch in tenths of a second (GNU date).
now_ds() { t=$(date +%s%N); echo $((t / 100000000)); }
# Tenths of a second as "S.D".
fmt_ds() { echo "$(($1 / 10)).$(($1 % 10))"; }

pass=0; fail=0; skip=0; failed=""; skipped=""
declare -A took verdict start pid_of
# finish SUITE STATUS: count a suite that has ended.
finish() {
  local t=$1 rc=$2
  if [ "$rc" -ne 0 ]; then fail=$((fail+1)); failed="$failed $t"; verdict[$t]=FAILED
  elif [ -e "$mark.$t" ]; then skip=$((skip+1)); skipped="$skipped $t"; verdict[$t]=skipped
  else pass=$((pass+1)); verdict[$t]=passed; fi
  rm -f "$mark.$t"
  took[$t]=$(fmt_ds $(($(now_ds) - ${start[$t]})))
  echo "=== $t: ${verdict[$t]} in ${took[$t]} s"
}
# run_alone SUITE: in the foreground, its output as it comes.
run_alone() {
  local t=$1
  echo "=== $t"
  start[$t]=$(now_ds)
  SPARKY_CHECK_SKIP_FILE="$mark.$t" $make --no-print-directory "$t"
  finish "$t" $?
}
# start_bg SUITE: in the background, its output into its log.
start_bg() {
  local t=$1
  echo "--- $t started (beside another suite: its output follows when it ends)"
  start[$t]=$(now_ds)
  SPARKY_CHECK_SKIP_FILE="$mark.$t" $make --no-print-directory "$t" > "$logs/$t.log" 2>&1 &
  pid_of[$!]=$t
}
# reap: wait for one background suite to end, then print it whole.
reap() {
  local p rc t
  wait -n -p p; rc=$?
  t=${pid_of[$p]}
  unset "pid_of[$p]"
  echo "=== $t"
  cat "$logs/$t.log"
  finish "$t" $rc
}

# Interrupted: end the suites still running in the background.
stop_all() { for p in "${!pid_of[@]}"; do kill "$p" 2>/dev/null; done; }
trap 'stop_all; exit 130' INT
trap 'stop_all; exit 143' TERM

start_all=$(now_ds)
for t in "$@"; do
  if [ "$jobs" -le 1 ] || [[ $alone_list == *" $t "* ]]; then
    while [ ${#pid_of[@]} -gt 0 ]; do reap; done
    run_alone "$t"
  else
    while [ ${#pid_of[@]} -ge "$jobs" ]; do reap; done
    start_bg "$t"
  fi
done
while [ ${#pid_of[@]} -gt 0 ]; do reap; done
echo "=== check times (wall clock$([ "$jobs" -gt 1 ] && echo ", up to $jobs suites at a time")):"
for t in "$@"; do printf '  %-24s %7s s  %s\n' "$t" "${took[$t]}" "${verdict[$t]}"; done
printf '  %-24s %7s s\n' total "$(fmt_ds $(($(now_ds) - start_all)))"
echo "=== check summary: suites${failed:+ failed:$failed}${skipped:+ skipped:$skipped}"
if [ $skip -gt 0 ]; then
  echo "$pass passed, $fail failed, $skip skipped"
  if [ -n "$outer_mark" ]; then : > "$outer_mark"; fi
else echo "$pass passed, $fail failed"; fi
test $fail -eq 0
