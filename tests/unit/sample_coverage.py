#!/usr/bin/env python3
"""sample_coverage.py - does the sanitized pass's smaller sample reach what the full one does?

    tests/unit/sample_coverage.py BUILD_DIR DIVISOR

Builds the unit tests twice with --coverage (make BUILD=BUILD_DIR/cov-1 with
UNIT_SAMPLE_DIVISOR=1, and BUILD_DIR/cov-DIVISOR with DIVISOR, the value
unit.mk gives the sanitized build) and runs each suite of each precision by
itself (CK_RUN_SUITE), so that a suite's sweeps are judged on their own and
not hidden by the other suites' fixed cases.  For each (precision, suite):
every line of lib/src executed and every branch outcome taken with the full
sample must be so with the smaller one (gcov's counts).  Prints the counts
and anything the smaller sample misses; a suite that fails counts as failed.
Ends with "N passed, N failed", one check per (precision, suite).
"""
import glob
import json
import os
import subprocess
import sys

SUITES = ["params", "trig", "dynamics", "robust", "constraints", "envelope", "model", "full", "ctrl"]
PRECISIONS = [("d", "double", "unit-tests"), ("f", "float", "unit-tests-f32")]


def build(root, tree, divisor):
    subprocess.run(["rm", "-rf", tree], check=True)
    bins = [f"{tree}/tests/{b}" for _, _, b in PRECISIONS]
    subprocess.run(["make", "--no-print-directory", "-s", "-j2", f"BUILD={tree}",
                    "OPT=-O0 -g --coverage", "LDFLAGS=--coverage",
                    f"UNIT_SAMPLE_DIVISOR={divisor}"] + bins, cwd=root, check=True,
                   stdout=subprocess.DEVNULL)


def coverage(root, tree, prec):
    """{(file, line): (count, [branch outcome taken, ...])} over lib/src."""
    cov = {}
    for gcda in sorted(glob.glob(f"{tree}/obj/lib/{prec}/*.gcda")):
        out = subprocess.run(["gcov", "--json-format", "--stdout", "--branch-probabilities", gcda],
                             cwd=root, check=True, capture_output=True, text=True).stdout
        for text in out.splitlines():
            if not text.startswith("{"):
                continue
            for f in json.loads(text)["files"]:
                if not f["file"].startswith("lib/src/"):
                    continue
                for ln in f["lines"]:
                    key = (f["file"], ln["line_number"])
                    count, taken = cov.get(key, (0, []))
                    br = [b["count"] > 0 for b in ln.get("branches", [])]
                    taken = taken + [False] * (len(br) - len(taken))
                    taken = [t or (i < len(br) and br[i]) for i, t in enumerate(taken)]
                    cov[key] = (count + ln["count"], taken)
    return cov


def run_suite(root, tree, prec, binary, suite):
    """Run one suite alone; its exit status and the lines and branch outcomes it reached."""
    for gcda in glob.glob(f"{tree}/obj/lib/{prec}/*.gcda"):
        os.remove(gcda)
    rc = subprocess.run([f"{tree}/tests/{binary}"], cwd=root, stdout=subprocess.DEVNULL,
                        env=dict(os.environ, CK_RUN_SUITE=suite)).returncode
    cov = coverage(root, tree, prec)
    lines = {k for k, (c, _) in cov.items() if c > 0}
    branches = {(k, i) for k, (_, t) in cov.items() for i, b in enumerate(t) if b}
    return rc, lines, branches


def main():
    if len(sys.argv) != 3:
        print("usage: tests/unit/sample_coverage.py BUILD_DIR DIVISOR", file=sys.stderr)
        return 2
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    base = os.path.abspath(sys.argv[1])
    divisor = int(sys.argv[2])
    full, small = f"{base}/cov-1", f"{base}/cov-{divisor}"
    build(root, full, 1)
    build(root, small, divisor)
    passed = failed = 0
    for prec, name, binary in PRECISIONS:
        for suite in SUITES:
            rf, lf, bf = run_suite(root, full, prec, binary, suite)
            rs, ls, bs = run_suite(root, small, prec, binary, suite)
            missed = sorted(lf - ls) + sorted(bf - bs)
            ok = rf == 0 and rs == 0 and not missed
            print(f"{'ok' if ok else 'FAIL'}: {name} {suite}: full sample {len(lf)} lines, "
                  f"{len(bf)} branch outcomes of lib/src; 1/{divisor} {len(ls)}, {len(bs)}"
                  + ("" if rf == 0 else f"; full run exited {rf}")
                  + ("" if rs == 0 else f"; 1/{divisor} run exited {rs}"))
            for m in missed:
                print(f"  reached by the full sample only: {m}")
            passed += ok
            failed += not ok
    print(f"{passed} passed, {failed} failed")
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
