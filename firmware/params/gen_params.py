#!/usr/bin/env python3
"""gen_params.py PARAMS_FILE OUT_HEADER - compiled-in firmware defaults.

Reads data/sparky.params (the one source of truth for the default model:
`key = value`, SI units, '#' comments) and writes a C header defining
SPARKY_PARAMS_DEFAULT_INIT, an initializer for struct sparky_params, plus one
macro per value.  Every key of sparky_params must appear exactly once; an
unknown key, a duplicate, a missing key or a value that is not a finite number
is an error (exit 1, nothing written).  The header is written to a temporary
file and renamed, so a failed run never leaves a partial file.
Python standard library only.
"""
import math
import os
import sys
import tempfile

# Keys in sparky_params field order (lib/include/sparky/sparky.h).
FIELDS = [
    ("m1", "m1_kg"), ("m2", "m2_kg"), ("M", "M_kg"), ("r1", "r1_m"), ("r2", "r2_m"),
    ("l2", "l2_m"), ("mu3", "mu3"), ("g", "g_mps2"), ("e_x", "e_x_m"), ("e_y", "e_y_m"),
    ("l_L", "l_L_m"), ("mu_w", "mu_w"), ("mu_L", "mu_L"), ("T_max", "T_max_Nm"),
    ("eq6_inertia", "eq6_inertia"),
]


def parse(path):
    values = {}
    known = {k for k, _ in FIELDS}
    with open(path, encoding="utf-8") as f:
        for n, raw in enumerate(f, 1):
            line = raw.split("#", 1)[0].strip()
            if not line:
                continue
            if "=" not in line:
                raise ValueError(f"{path}:{n}: expected 'key = value'")
            key, val = (s.strip() for s in line.split("=", 1))
            if key not in known:
                raise ValueError(f"{path}:{n}: unknown key '{key}'")
            if key in values:
                raise ValueError(f"{path}:{n}: duplicate key '{key}'")
            try:
                x = float(val)
            except ValueError:
                raise ValueError(f"{path}:{n}: '{val}' is not a number") from None
            if not math.isfinite(x):
                raise ValueError(f"{path}:{n}: '{val}' is not finite")
            values[key] = (val, x)
    missing = [k for k, _ in FIELDS if k not in values]
    if missing:
        raise ValueError(f"{path}: missing key(s): {', '.join(missing)}")
    return values


def render(src, values):
    out = [
        "/* sparky_params_default.h - GENERATED from " + src + " by",
        " * firmware/params/gen_params.py; do not edit (run `make regen`).",
        " *",
        " * The default Sparky: SPARKY_PARAMS_DEFAULT_INIT initialises a",
        " * sparky_params (C99 designated initializers; C++20).  Include",
        " * <sparky/sparky.h> first (sparky_real is float or double by",
        " * SPARKY_SINGLE).  `make install` puts it beside sparky.h, as",
        " * <sparky/sparky_params_default.h>.  The firmware compiles it in and",
        " * validates it at boot with sparky_params_validate(); an invalid set puts",
        " * the controller in FAULT (params_invalid). */",
        "#ifndef SPARKY_PARAMS_DEFAULT_H",
        "#define SPARKY_PARAMS_DEFAULT_H",
        "",
    ]
    for key, field in FIELDS:
        out.append(f"#define SPARKY_DEFAULT_{field.upper()} ({values[key][1]!r}) /* {key} = {values[key][0]} */")
    out.append("")
    out.append("/** Initializer for a struct sparky_params holding the defaults. */")
    out.append("#define SPARKY_PARAMS_DEFAULT_INIT \\")
    out.append("  { \\")
    for key, field in FIELDS:
        out.append(f"    .{field} = (sparky_real)SPARKY_DEFAULT_{field.upper()}, \\")
    out.append("  }")
    out.append("")
    out.append("#endif")
    return "\n".join(out) + "\n"


def main(argv):
    if len(argv) != 3:
        print("usage: gen_params.py PARAMS_FILE OUT_HEADER", file=sys.stderr)
        return 2
    try:
        values = parse(argv[1])
    except (OSError, ValueError) as e:
        print(f"gen_params: {e}", file=sys.stderr)
        return 1
    text = render(argv[1], values)
    outdir = os.path.dirname(os.path.abspath(argv[2]))
    fd, tmp = tempfile.mkstemp(dir=outdir, prefix=".gen_params.")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, argv[2])
    except OSError as e:
        os.unlink(tmp)
        print(f"gen_params: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
