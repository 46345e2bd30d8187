#!/bin/bash
# branchcheck.sh ELF FUNCTION...
#
# The branch check of the library's hot path from the disassembly of ELF
# (arm-none-eabi-objdump): every FUNCTION given (the HOT functions, as
# sparky_f32_* symbols) and every function they call (followed through bl):
# no conditional branch (b<cond>), no cbz/cbnz, no table branch, no backward
# branch (loop), no indirect branch other than a return, no blx; IT blocks
# are allowed (predicated instructions execute or not at a fixed count);
# an unconditional b to the first instruction of another function is a tail
# call (followed and checked like bl, not counted as a branch);
# unconditional forward branches (jumps over literal pools, the same for
# every input) are listed separately.  A FUNCTION missing from ELF counts as
# a failure.  Prints one line per function and ends with
#   branch-check: N function(s) checked, N branch(es), N unconditional forward jump(s): PASS|FAIL
# Exit status 0 on PASS, 1 on FAIL or when objdump fails.
set -u
[ $# -ge 2 ] || { echo "usage: branchcheck.sh ELF FUNCTION..." >&2; exit 2; }
telf=$1
shift
roots="$*"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
arm-none-eabi-objdump -d --no-show-raw-insn "$telf" > "$tmp/dis" || { echo "branch-check: objdump of $telf failed: FAIL"; exit 1; }
awk -v roots="$roots" '
  function hex(h,   i, c, v) { sub(/^0x/, "", h); v = 0; h = tolower(h); for (i = 1; i <= length(h); i++) { c = index("0123456789abcdef", substr(h, i, 1)); if (c == 0) break; v = v * 16 + c - 1 }; return v }
  # Collect each function body by address, then follow bl from the roots.
  /^[0-9a-f]+ <[^>]+>:$/ { cur = $2; gsub(/[<>:]/, "", cur); addr[cur] = $1; next }
  /^ +[0-9a-f]+:\t/ && cur != "" { n[cur]++; line[cur, n[cur]] = $0 }
  END {
    split(roots, r, " ")
    for (i in r) { todo[r[i]] = 1; isroot[r[i]] = 1 }
    changed = 1
    while (changed) {
      changed = 0
      for (f in todo) {
        if (f in seen) continue
        seen[f] = 1; changed = 1
        for (k = 1; k <= n[f]; k++) {
          # bl, and an unconditional b to the start of another function: a
          # tail call (the callee returns for us), followed like a call.
          if (match(line[f, k], /\tbl\t[0-9a-f]+ <[^>+]+>/) || match(line[f, k], /\tb(\.[nw])?\t[0-9a-f]+ <[^>+]+>$/)) {
            t = substr(line[f, k], RSTART, RLENGTH); sub(/.*</, "", t); sub(/>.*/, "", t)
            if (!(t in seen)) todo[t] = 1
            if (index(calls[f] " ", " " t " ") == 0) calls[f] = calls[f] " " t
          }
        }
      }
    }
    bad = 0; jumps = 0
    for (f in seen) {
      if (!(f in n)) { printf "  %-34s NOT FOUND in the image\n", f; bad++; continue }
      nb = 0; nj = 0; ntail = 0; detail = ""
      for (k = 1; k <= n[f]; k++) {
        l = line[f, k]
        split(l, p, "\t"); a = p[1]; gsub(/[ :]/, "", a); op = p[2]; arg = p[3]
        if (op ~ /^(cbz|cbnz|tbb|tbh)/) { nb++; detail = detail "@      " l; continue }
        if (op ~ /^b(eq|ne|cs|hs|cc|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le)(\.[nw])?$/) { nb++; detail = detail "@      " l; continue }
        if (op ~ /^bx$/ && arg !~ /^lr/) { nb++; detail = detail "@      " l; continue }
        if (op ~ /^blx$/) { nb++; detail = detail "@      " l; continue }
        if (op ~ /^b(\.[nw])?$/ && arg ~ /^[0-9a-f]+ <[^>+]+>$/) {
          # a tail call: to the first instruction of another function (checked itself)
          t = arg; sub(/.*</, "", t); sub(/>.*/, "", t)
          if (t != f) { ntail++; continue }
        }
        if (op ~ /^b(\.[nw])?$/) {
          tgt = arg; sub(/ .*/, "", tgt)
          if (hex(tgt) <= hex(a)) { nb++; detail = detail "@      (loop) " l }
          else { nj++; jdetail[f] = jdetail[f] "@      " l }
          continue
        }
      }
      kind = (f in isroot) ? "HOT" : "helper"
      printf "  %-34s %-6s %4d instructions, %d branch(es), %d unconditional forward jump(s)%s%s", f, kind, n[f], nb, nj, (ntail > 0 ? " (" ntail " tail call(s))" : ""), (calls[f] != "" ? ", calls:" calls[f] : "")
      if (nb > 0) { printf "@    BRANCHES:%s", detail; bad += nb }
      if (nj > 0) printf "@    forward jumps (not data-dependent):%s", jdetail[f]
      printf "\n"
      jumps += nj
    }
    printf "branch-check: %d function(s) checked, %d branch(es), %d unconditional forward jump(s): %s\n", length(seen), bad, jumps, bad == 0 ? "PASS" : "FAIL"
  }' "$tmp/dis" | sort -s -k1,1 | awk '/^branch-check/ { last = $0; next } { print } END { print last }' | tr '@' '\n' > "$tmp/branches"
cat "$tmp/branches"
grep -q '^branch-check: .*: PASS$' "$tmp/branches"
