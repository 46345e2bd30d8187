#!/usr/bin/env python3
"""hot_functions.py HEADER... - print the library functions marked HOT in
the headers (sparky.h, full.h), one name a line (sparky_...), in header
order, the headers in the order given.

A function is HOT when the documentation comment right before its
declaration says "HOT" (as a word; "Not HOT" does not count) or "Fixed
cost" (sparky_corner_tip_lift).  The MCU
fixed-cost check derives its list from here so a function newly marked HOT
in the header is checked (or the check fails because it is not measured)."""
import re
import sys


def hot_functions(text):
    """Names declared right after a doc comment saying HOT or "Fixed cost";
    one comment covers the declarations that follow it up to a blank line
    (sparky_sin, sparky_cos and sparky_sincos share one)."""
    names = []
    hot = False
    in_comment = False
    doc = []
    for line in text.splitlines():
        stripped = line.strip()
        if in_comment:
            doc.append(line)
            if "*/" in line:
                in_comment = False
                body = " ".join(doc)
                hot = bool(re.search(r"(?<!Not )\bHOT\b", body) or "Fixed cost" in body)
            continue
        if stripped.startswith("/*"):
            doc = [line]
            in_comment = "*/" not in line
            if not in_comment:
                body = line
                hot = bool(re.search(r"(?<!Not )\bHOT\b", body) or "Fixed cost" in body)
            continue
        if not stripped or stripped.startswith("#") or stripped.startswith("typedef") \
                or stripped.startswith("}"):
            hot = False
            continue
        if hot:
            fn = re.match(r"[A-Za-z_][A-Za-z0-9_ \*]*?\b(sparky_[a-z0-9_]+)\s*\(", stripped)
            if fn and fn.group(1) not in names:
                names.append(fn.group(1))
    return names


def main():
    if len(sys.argv) < 2:
        sys.stderr.write("usage: hot_functions.py HEADER...\n")
        return 2
    names = []
    for path in sys.argv[1:]:
        try:
            with open(path, encoding="utf-8") as f:
                found = hot_functions(f.read())
        except OSError as e:
            sys.stderr.write(f"hot_functions.py: {e}\n")
            return 1
        # Each header is the manual of its functions: one without a HOT
        # function is a header read by mistake, or marks gone missing.
        if not found:
            sys.stderr.write(f"hot_functions.py: no HOT function found in {path}\n")
            return 1
        names += [n for n in found if n not in names]
    print("\n".join(names))
    return 0


if __name__ == "__main__":
    sys.exit(main())
