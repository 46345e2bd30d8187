#!/usr/bin/env python3
"""gen_params.py PARAMS_FILE OUT_HEADER - compiled-in firmware defaults.
   gen_params.py --dbc [--check] DBC - the DBC's parameter-id value tables.

Reads data/sparky.params (the one source of truth for the default model:
`key = value`, SI units, '#' comments) and writes a C header defining
SPARKY_PARAMS_DEFAULT_INIT, an initializer for struct sparky_params, plus one
macro per value.  Every key of sparky_params must appear exactly once; an
unknown key, a duplicate, a missing key or a value that is not a finite number
is an error (exit 1, nothing written).  The header is written to a temporary
file and renamed, so a failed run never leaves a partial file.

With --dbc, the ParamId signals of the DBC (every message with one: ParamSet,
ParamGet, ParamReply) get a value table naming every parameter id (VAL_) and
a comment listing each id with its name and unit (CM_ SG_), made from FIELDS
(ids 0.., in order) and CONTROLLER (ids 32..) below: the same list the
firmware's table (firmware/core/fw_params.c) holds, which check-proto
compares (firmware/proto/check_param_ids.py).  Other lines of the DBC are
left as they are; the file is rewritten through a temporary file.  With
--check nothing is written: exit 1 when the DBC differs.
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

# Units of the model fields, by the unit suffix of the field name (the
# project's rule: units in names); a field without one of these suffixes is
# dimensionless.
SUFFIX_UNITS = {"kg": "kg", "m": "m", "mps2": "m/s^2", "Nm": "N*m", "s": "s", "rad": "rad",
                "kgm2": "kg*m^2", "mps": "m/s", "N": "N", "Hz": "Hz"}

# The controller settings (fw_config), ids from 32: (id, name, unit).
CONTROLLER = [
    (32, "watchdog_s", "s"), (33, "timeout_action", "-"), (34, "stop_ramp_Nmps", "N*m/s"),
    (35, "telemetry_hz", "Hz"), (36, "heartbeat_hz", "Hz"), (37, "reply_on_command", "-"),
    (38, "tick_hz", "Hz"), (39, "node_id", "-"), (40, "boot_node_id", "-"),
] + [(41 + k, "div_" + m, "-") for k, m in enumerate(
    ["telemetry_torque", "telemetry_forces", "telemetry_margins_a", "telemetry_margins_b", "telemetry_range",
     "telemetry_status", "bus_health", "rejects", "reject_totals_a", "reject_totals_b", "timing", "tick_stats",
     "counters"])] + [(54, "sensors_required", "-"), (55, "K_x", "N*m/m"), (56, "K_v", "N*m*s/m"),
                  (57, "K_phi", "N*m/rad"), (58, "K_phi_dot", "N*m*s/rad"), (59, "ctrl_accel_max", "m/s^2"),
                  (60, "ctrl_scenario", "-"), (61, "push_arm", "rad"), (62, "push_distance", "m")]
CONTROLLER_FIRST_ID = 32


def field_unit(field):
    suffix = field.rsplit("_", 1)[-1] if "_" in field else ""
    return SUFFIX_UNITS.get(suffix, "-")


def param_ids():
    """Every parameter as (id, name, unit), in id order."""
    if len(FIELDS) > CONTROLLER_FIRST_ID:
        raise ValueError(f"{len(FIELDS)} model parameters: ids would reach {CONTROLLER_FIRST_ID}")
    model = [(i, key, field_unit(field)) for i, (key, field) in enumerate(FIELDS)]
    return model + CONTROLLER


def dbc_param_lines(text):
    """text with its ParamId VAL_ and CM_ SG_ lines made from param_ids()."""
    ids = param_ids()
    val = " ".join(f'{i} "{name}"' for i, name, _ in ids)
    listing = ", ".join(f"{i} {name} [{unit}]" for i, name, unit in ids)
    lines = text.split("\n")
    msgs = {}
    cur = None
    for line in lines:
        if line.startswith("BO_ "):
            cur = (line.split()[1], line.split()[2].rstrip(":"))
        elif cur is not None and line.strip().startswith("SG_ ParamId "):
            msgs[cur[0]] = cur[1]
    if not msgs:
        raise ValueError("the DBC has no ParamId signal")
    out = []
    for line in lines:
        head = line.split(" ")
        if line.startswith("VAL_ ") and len(head) > 2 and head[2] == "ParamId":
            continue
        if line.startswith("CM_ SG_ ") and len(head) > 3 and head[3] == "ParamId" and head[2] in msgs:
            what = "Parameter id of the request" if msgs[head[2]].endswith("Reply") else "Parameter id"
            line = f'CM_ SG_ {head[2]} ParamId "{what} (limits: docs/protocol.md): {listing}.";'
        out.append(line)
    last_val = max((k for k, l in enumerate(out) if l.startswith("VAL_ ")), default=len(out) - 1)
    out[last_val + 1:last_val + 1] = [f"VAL_ {m} ParamId {val} ;" for m in msgs]
    return "\n".join(out)


def dbc_main(args):
    check = "--check" in args
    rest = [a for a in args if a != "--check"]
    if len(rest) != 1:
        print("usage: gen_params.py --dbc [--check] DBC", file=sys.stderr)
        return 2
    try:
        with open(rest[0], encoding="utf-8", newline="") as f:
            text = f.read()
        new = dbc_param_lines(text)
    except (OSError, ValueError) as e:
        print(f"gen_params: {e}", file=sys.stderr)
        return 1
    if check:
        if new != text:
            print(f"gen_params: the ParamId value tables of {rest[0]} differ from the parameter list "
                  "(run make regen)", file=sys.stderr)
            return 1
        return 0
    return write_atomic(rest[0], new)


def write_atomic(path, text):
    outdir = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=outdir, prefix=".gen_params.")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
            f.write(text)
        os.replace(tmp, path)
    except OSError as e:
        os.unlink(tmp)
        print(f"gen_params: {e}", file=sys.stderr)
        return 1
    return 0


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
    if len(argv) > 1 and argv[1] == "--dbc":
        return dbc_main(argv[2:])
    if len(argv) != 3:
        print("usage: gen_params.py PARAMS_FILE OUT_HEADER", file=sys.stderr)
        return 2
    try:
        values = parse(argv[1])
    except (OSError, ValueError) as e:
        print(f"gen_params: {e}", file=sys.stderr)
        return 1
    return write_atomic(argv[2], render(argv[1], values))


if __name__ == "__main__":
    sys.exit(main(sys.argv))
