#!/usr/bin/env python3
"""header_costs.py SPARKY_H ICOUNT_LOG DEPTH_FILE HOT_NAME...

Checks the table of sparky.h's COST ON THE MICROCONTROLLER section against
what was measured on the Cortex-M4F: for each HOT function (the names given,
sparky_...), its row must exist once and give the instructions of the
icount-summary line of ICOUNT_LOG (the self-test's count run) and the stack
of the "stack-depth sparky_f32_NAME BYTES via ..." line of DEPTH_FILE
(stackdepth.py).  A row for a function that is not HOT fails too, so the
table lists exactly the HOT functions.

Prints "ok: ..." or "FAILED: ..." per function (with the row to write when
a figure is wrong) and exits 1 if any failed, 2 on a usage or read error.
"""
import re
import sys

SECTION = "COST ON THE MICROCONTROLLER"
ROW = re.compile(r"^ \*\s+(sparky_\w+)\s+(\d+)\s+(\d+) B\s*$")


def table_rows(header_text):
    """{name: [(instructions, stack), ...]} of the rows in the section (up to
    the end of its comment), or None if the section is missing."""
    lines = header_text.splitlines()
    start = next((i for i, l in enumerate(lines) if l.strip(" *") == SECTION), None)
    if start is None:
        return None
    rows = {}
    for line in lines[start + 1:]:
        if "*/" in line:
            break
        m = ROW.match(line)
        if m:
            rows.setdefault(m.group(1), []).append((int(m.group(2)), int(m.group(3))))
    return rows


def measured_counts(icount_text):
    """{name: instructions} from the icount-summary lines whose count is the
    same for every input (a varying one is the fixed-cost check's failure)."""
    out = {}
    for line in icount_text.splitlines():
        f = line.split()
        if len(f) >= 7 and f[0] == "icount-summary" and f[3] == "same":
            out[f[1]] = int(f[2])
    return out


def measured_stacks(depth_text):
    out = {}
    for line in depth_text.splitlines():
        f = line.split()
        if len(f) >= 3 and f[0] == "stack-depth" and f[2].isdigit():
            out[f[1].replace("sparky_f32_", "sparky_", 1)] = int(f[2])
    return out


def row_text(name, n, stack):
    return " *     %-28s %12d %7d B" % (name, n, stack)


def check(rows, counts, stacks, hot):
    """(list of (ok, message))."""
    results = []
    for name in hot:
        got = rows.get(name, [])
        n, st = counts.get(name), stacks.get(name)
        if n is None or st is None:
            what = "instruction count" if n is None else "stack depth"
            results.append((False, f"{name}: no measured {what} to compare the header with"))
            continue
        if len(got) != 1:
            results.append((False, f"{name}: {len(got)} rows in sparky.h's {SECTION} table, "
                                   f"want one: '{row_text(name, n, st)}'"))
            continue
        if got[0] != (n, st):
            results.append((False, f"{name}: sparky.h says {got[0][0]} instructions, {got[0][1]} B stack; "
                                   f"measured {n}, {st} B: write '{row_text(name, n, st)}'"))
            continue
        results.append((True, f"{name}: sparky.h's {n} instructions and {st} B stack are the measured ones"))
    for name in sorted(set(rows) - set(hot)):
        results.append((False, f"{name}: a row in sparky.h's {SECTION} table but not a HOT function"))
    return results


def main(argv):
    if len(argv) < 5:
        sys.stderr.write(__doc__)
        return 2
    try:
        with open(argv[1], encoding="utf-8") as f:
            rows = table_rows(f.read())
        with open(argv[2], encoding="utf-8") as f:
            counts = measured_counts(f.read())
        with open(argv[3], encoding="utf-8") as f:
            stacks = measured_stacks(f.read())
    except OSError as e:
        sys.stderr.write(f"header_costs.py: {e}\n")
        return 2
    if rows is None:
        print(f"FAILED: {argv[1]} has no '{SECTION}' section")
        return 1
    failed = 0
    for ok, msg in check(rows, counts, stacks, argv[4:]):
        print(("ok: " if ok else "FAILED: ") + msg)
        failed += not ok
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
