#!/bin/bash
# run-selftest.sh QEMU_COMMAND SELFTEST.elf LOG
#
# Runs the self-test image under qemu (semihosting), keeps the full output
# (every reference vector) in LOG and prints everything else.  Passes only
# with BOTH qemu's exit status 0 (the image's own status) AND the image's
# "selftest: PASS" line: a broken start-up can exit 0 with no output.
# The last line is "N passed, N failed" (the image's checks plus these two).
set -u
qemu=$1 elf=$2 log=$3
mkdir -p "$(dirname "$log")"
start=$(date +%s.%N)
timeout 120 $qemu -kernel "$elf" >"$log.tmp" 2>&1
rc=$?
end=$(date +%s.%N)
mv "$log.tmp" "$log"
grep -v '^vec ' "$log" | grep -v '^[0-9]* passed, [0-9]* failed$'
nvec=$(grep -c '^vec ' "$log")
echo "run: $nvec reference values printed (all in $log), qemu exit status $rc, $(awk -v a="$start" -v b="$end" 'BEGIN{printf "%.2f", b-a}') s"
read -r img_pass img_fail < <(sed -n 's/^\([0-9]*\) passed, \([0-9]*\) failed$/\1 \2/p' "$log" | tail -1)
img_pass=${img_pass:-0} img_fail=${img_fail:-0}
pass=$img_pass fail=$img_fail
if [ "$rc" -eq 0 ]; then echo "check ok: qemu exit status 0"; pass=$((pass+1));
else echo "check FAILED: qemu exit status $rc (124: timed out)"; fail=$((fail+1)); fi
if grep -qx 'selftest: PASS' "$log"; then echo "check ok: PASS line present"; pass=$((pass+1));
else echo "check FAILED: no 'selftest: PASS' line"; fail=$((fail+1)); fi
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ] && [ "$img_pass" -gt 0 ]
