#!/usr/bin/env python3
"""stackdepth.py ROOT[,ROOT...] INDIRECT[,INDIRECT...] NO_INDIRECT_FROM[,...] CI_FILE...

Worst-case stack depth of call chains from GCC's -fcallgraph-info=su files
(.ci, one per object): the largest sum of frame sizes along any call path
from each ROOT.  Indirect calls (function pointers: the firmware core's
hardware layer) are assumed to reach any of the INDIRECT functions (the
port's fw_hw implementations), so the figure is an upper bound; except in
functions of .ci files whose path contains one of NO_INDIRECT_FROM (bxcan: its sync hook is
NULL on the MCU, set only by the host tests).  Library
calls without a .ci node (libgcc helpers, memcpy) count 0 bytes and are
listed.  Recursion is reported as unbounded.

Prints one line per root: "stack-depth ROOT BYTES via A > B > C".
Exit status 1 if a root is unknown or recursive.
"""
import re
import sys

NODE = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"')
EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
BYTES = re.compile(r'\\n(\d+) bytes')


def short(title):
    return title.rsplit(":", 1)[-1]


def main(argv):
    if len(argv) < 5:
        sys.stderr.write(__doc__)
        return 2
    roots = [r for r in argv[1].split(",") if r]
    indirect = [r for r in argv[2].split(",") if r]
    no_indirect = [r for r in argv[3].split(",") if r]
    frame = {}          # title -> bytes (defined functions only)
    edges = {}          # title -> set of titles
    by_name = {}        # bare name -> title of the definition
    node_file = {}      # title -> the .ci file defining it
    for path in argv[4:]:
        with open(path, encoding="utf-8") as f:
            for line in f:
                m = NODE.match(line)
                if m:
                    b = BYTES.search(m.group(2))
                    if b:
                        frame[m.group(1)] = int(b.group(1))
                        node_file[m.group(1)] = path
                        by_name.setdefault(short(m.group(1)), m.group(1))
                    continue
                m = EDGE.match(line)
                if m:
                    edges.setdefault(m.group(1), set()).add(m.group(2))

    def resolve(t):
        if t in frame:
            return t
        return by_name.get(t, t)

    missing = set()
    memo = {}
    onstack = set()

    def depth(t):
        t = resolve(t)
        if t in memo:
            return memo[t]
        if t in onstack:
            raise RecursionError(short(t))
        onstack.add(t)
        best, path = 0, []
        targets = set(edges.get(t, ()))
        if "__indirect_call" in targets:
            targets.discard("__indirect_call")
            if not any(n in node_file.get(t, "") for n in no_indirect):
                targets.update(indirect)
        for c in targets:
            rc = resolve(c)
            if rc not in frame:
                missing.add(short(rc))
                continue
            d, p = depth(rc)
            if d > best:
                best, path = d, p
        onstack.discard(t)
        memo[t] = (frame.get(t, 0) + best, [short(t)] + path)
        return memo[t]

    rc = 0
    for r in roots:
        t = resolve(r)
        if t not in frame:
            print(f"stack-depth {r} UNKNOWN (no -fcallgraph-info node)")
            rc = 1
            continue
        try:
            d, p = depth(t)
        except RecursionError as e:
            print(f"stack-depth {r} UNBOUNDED (recursion through {e})")
            rc = 1
            continue
        print(f"stack-depth {r} {d} via {' > '.join(p)}")
    if missing:
        print("stack-depth: counted as 0 bytes (no frame information): " + " ".join(sorted(missing)))
    return rc


if __name__ == "__main__":
    sys.exit(main(sys.argv))
