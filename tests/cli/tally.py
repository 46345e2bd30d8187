"""Counting checks for the CLI's Python test scripts (e2e.py, doc_examples.py).

check() counts a pass or prints the failure; skip() prints a case that could
not run here, counted apart (never as a pass); summary() prints the skips,
then `N passed, N failed` on its own line, and returns the exit status.
"""
import os
import subprocess
import sys

passed = 0
failed = 0
skipped = 0


def check(cond, what):
    global passed, failed
    if cond:
        passed += 1
    else:
        failed += 1
        print("FAIL: " + what)
    return cond


def skip(what):
    global skipped
    skipped += 1
    print("SKIPPED: " + what)


def summary():
    if skipped:
        print("%d skipped (not counted as passed)" % skipped)
    print("%d passed, %d failed" % (passed, failed))
    return 0 if failed == 0 else 1


def numpy_python():
    """An interpreter with numpy: this one, else Debian's (make deps installs
    python3-numpy), else None."""
    for exe in (sys.executable, "/usr/bin/python3"):
        if os.path.exists(exe) and subprocess.run([exe, "-c", "import numpy"], capture_output=True).returncode == 0:
            return exe
    return None
