#!/usr/bin/env python3
"""flops.py - floating-point operations one library call executes.

Joins callgrind's per-instruction execution counts (--dump-instr=yes) with
objdump's disassembly of the same (non-PIE) binary and classifies every
executed SSE/AVX instruction:
  arith   add/sub/mul (scalar: 1 flop; packed: one per lane; FMA: 2 per lane)
  div     div/sqrt (counted as flops too, listed apart: they are slow)
  cmp     compares, min, max (not flops)
  logic   and/andn/or/xor on FP registers: the library's branch-free selects
  cvt     conversions
Usage: flops.py BINARY CALLGRIND_OUT CALLS
Prints "key value" lines (per call = executed count / CALLS).  Standard
library only.
"""
import re
import subprocess
import sys
from collections import Counter


def disassemble(binary):
    out = subprocess.run(["objdump", "-d", "--no-show-raw-insn", binary], check=True,
                         capture_output=True, text=True).stdout
    insns = {}
    for line in out.splitlines():
        m = re.match(r"^\s*([0-9a-f]+):\s+(\S+)\s*(.*)$", line)
        if m:
            insns[int(m.group(1), 16)] = (m.group(2), m.group(3))
    return insns


def executed(cg_file):
    counts = Counter()
    skip_next = False
    with open(cg_file) as f:
        for line in f:
            if line.startswith("calls="):
                skip_next = True  # the next line is the call's inclusive cost
                continue
            if skip_next:
                skip_next = False
                continue
            m = re.match(r"^(0x[0-9a-f]+|[+-]\d+|\*)\s+(\d+)\s*$", line)
            if m:
                if not m.group(1).startswith("0x"):
                    sys.exit("flops.py: run callgrind with --compress-pos=no")
                counts[int(m.group(1), 16)] += int(m.group(2))
    return counts


def lanes(mnem, ops):
    if mnem.endswith("sd") or mnem.endswith("ss"):
        return 1
    width = 4 if "%zmm" in ops else 2 if "%ymm" in ops else 1
    if mnem.endswith("pd"):
        return 2 * width
    if mnem.endswith("ps"):
        return 4 * width
    return 1


def classify(mnem, ops):
    m = mnem[1:] if mnem.startswith("v") and not mnem.startswith("vfm") and \
        not mnem.startswith("vfnm") else mnem
    if re.match(r"^vf(n?m)(add|sub)", mnem):
        return "fma"
    if re.match(r"^(add|sub|mul)(s|p)(s|d)$", m):
        return "arith"
    if re.match(r"^(div|sqrt)(s|p)(s|d)$", m):
        return "div"
    if re.match(r"^(u?comis|cmp\w*(s|p)|min|max)(s|d)?", m) and \
            (m.endswith(("sd", "ss", "pd", "ps"))):
        return "cmp"
    if re.match(r"^(and|andn|or|xor)(p)(s|d)$", m):
        return "logic"
    if m.startswith("cvt"):
        return "cvt"
    return None


def main():
    if len(sys.argv) != 4:
        sys.exit("usage: flops.py BINARY CALLGRIND_OUT CALLS")
    binary, cg, calls = sys.argv[1], sys.argv[2], int(sys.argv[3])
    insns = disassemble(binary)
    counts = executed(cg)
    total = Counter()
    flops = 0
    unknown = 0
    for addr, n in counts.items():
        if addr not in insns:
            unknown += n
            continue
        mnem, ops = insns[addr]
        total["instructions"] += n
        kind = classify(mnem, ops)
        if kind is None:
            continue
        total[kind] += n
        if kind in ("arith", "div"):
            flops += n * lanes(mnem, ops)
        elif kind == "fma":
            flops += 2 * n * lanes(mnem, ops)
    if unknown:
        sys.exit(f"flops.py: {unknown} executed instructions not found in {binary} (PIE?)")
    for k in ("instructions", "arith", "fma", "div", "cmp", "logic", "cvt"):
        print(f"{k} {total[k] / calls:g}")
    print(f"flops {flops / calls:g}")


if __name__ == "__main__":
    main()
