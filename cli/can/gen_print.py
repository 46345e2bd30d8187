#!/usr/bin/env python3
"""gen_print.py DBC OUTDIR - the frame printer of `sparky-dyn can monitor`.

Writes OUTDIR/can_print_gen.c and can_print_gen.h: one function per message
of the DBC that unpacks a frame with the cantools-generated code
(firmware/proto/sparky_can.[ch]) and prints every signal as `Name=value`,
with its unit (except counting units: frames, events, ticks, count), the value-table name for enumerations, only the signals of
the selected multiplexer value, and a trailing `!` for a value outside the
signal's DBC range (counted in the return value, so callers need not parse
the text).  Run by `make regen` (cantools' Python API, the version
pinned in firmware/proto/requirements.txt); checked by `make check-proto`.
"""
import os
import sys
import tempfile

import cantools
from cantools.database.can.c_source import camel_to_snake_case

DB = "sparky_can"
COUNT_UNITS = {"frames", "events", "ticks", "count"}


def cstr(s):
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def signal_code(msg, sig):
    m = camel_to_snake_case(msg.name)
    s = camel_to_snake_case(sig.name)
    fn = f"{DB}_{m}_{s}"
    out = []
    chk = f"range_mark(&bad, {fn}_is_in_range(m.{s}))"
    # Counting units (frames, events, ...) are left out of the compact
    # Name=value form: "RejDlc=3", but "TorqueSetpoint=5.25Nm".
    unit = "" if (sig.unit or "") in COUNT_UNITS else (sig.unit or "")
    if sig.choices:
        out.append(f"  switch ((long long)m.{s}) {{")
        for value, name in sorted(sig.choices.items()):
            out.append(f"  case {int(value)}: ADD(\" {sig.name}=%s%s\", {cstr(str(name))}, {chk}); break;")
        out.append(f"  default: ADD(\" {sig.name}=%lld%s\", (long long)m.{s}, {chk}); break;")
        out.append("  }")
    elif sig.is_float:
        out.append(f"  ADD(\" {sig.name}=%.9g{unit}%s\", (double)m.{s}, {chk});")
    elif sig.scale == 1 and sig.offset == 0:
        if sig.is_signed:
            out.append(f"  ADD(\" {sig.name}=%lld{unit}%s\", (long long)m.{s}, {chk});")
        else:
            out.append(f"  ADD(\" {sig.name}=%llu{unit}%s\", (unsigned long long)m.{s}, {chk});")
    else:
        out.append(f"  ADD(\" {sig.name}=%.6g{unit}%s\", (double){fn}_decode(m.{s}), {chk});")
    return out


def message_code(msg):
    m = camel_to_snake_case(msg.name)
    lines = [f"static int fmt_{m}(const uint8_t *d, char *buf, size_t n) {{",
             f"  struct {DB}_{m}_t m;",
             "  size_t k = 0;",
             "  int bad = 0;",
             f"  if ({DB}_{m}_unpack(&m, d, 8) != 0) {{",
             "    return -2;",
             "  }"]
    mux = [s for s in msg.signals if s.is_multiplexer]
    # Neighbouring signals of the same multiplexer values share one `if`
    # (two equal conditions in a row would be a repeated test), and the
    # signals keep the DBC's order.
    groups = []
    for sig in msg.signals:
        ids = tuple(sig.multiplexer_ids or ())
        if groups and ids and groups[-1][0] == ids:
            groups[-1][1].append(sig)
        else:
            groups.append((ids, [sig]))
    for ids, sigs in groups:
        if ids:
            muxsig = camel_to_snake_case(mux[0].name)
            cond = " || ".join(f"m.{muxsig} == {i}" for i in ids)
            lines.append(f"  if ({cond}) {{")
            for sig in sigs:
                lines += ["  " + l for l in signal_code(msg, sig)]
            lines.append("  }")
        else:
            lines += signal_code(msg, sigs[0])
    lines += ["  return bad;", "}", ""]
    return lines


def render(db, dbc):
    msgs = sorted(db.messages, key=lambda x: x.frame_id)
    c = [f"/* can_print_gen.c - GENERATED from {dbc} by cli/can/gen_print.py; do not edit",
         " * (run `make regen`).  See can_print_gen.h. */",
         "#include \"can_print_gen.h\"",
         "",
         "#include <stdio.h>",
         "",
         "#include \"../../firmware/proto/sparky_can.h\"",
         "",
         "/* Append to buf[0..n), keeping it terminated; k counts what fits. */",
         "#define ADD(...)                                                          \\",
         "  do {                                                                    \\",
         "    if (k < n) {                                                          \\",
         "      int r_ = snprintf(buf + k, n - k, __VA_ARGS__);                     \\",
         "      k = r_ < 0 ? n : (k + (size_t)r_ >= n ? n - 1 : k + (size_t)r_);   \\",
         "    }                                                                     \\",
         "  } while (0)",
         "",
         "/* The mark after a value: \"!\" outside its DBC range, counted in *bad. */",
         "static const char *range_mark(int *bad, int in_range) {",
         "  if (!in_range) {",
         "    ++*bad;",
         "    return \"!\";",
         "  }",
         "  return \"\";",
         "}",
         ""]
    for msg in msgs:
        c += message_code(msg)
    c += ["const char *can_print_name(uint32_t frame_id) {", "  switch (frame_id) {"]
    for msg in msgs:
        c.append(f"  case 0x{msg.frame_id:03x}u: return {cstr(msg.name)};")
    c += ["  default: return NULL;", "  }", "}", ""]
    c += ["int can_print_signals(uint32_t frame_id, const uint8_t *data, uint8_t dlc, char *buf, size_t n) {",
          "  if (n > 0) {", "    buf[0] = '\\0';", "  }",
          "  switch (frame_id) {"]
    for msg in msgs:
        m = camel_to_snake_case(msg.name)
        c.append(f"  case 0x{msg.frame_id:03x}u: return dlc == {msg.length} ? fmt_{m}(data, buf, n) : -2;")
    c += ["  default: return -1;", "  }", "}", ""]
    h = [f"/* can_print_gen.h - GENERATED from {dbc} by cli/can/gen_print.py; do not edit.",
         " *",
         " * Printing of decoded frames for `sparky-dyn can monitor`, through the",
         " * cantools-generated unpack/decode functions. frame_id is the id as the",
         " * DBC defines it (node 1; EstopBroadcast 0): map other nodes with",
         " * (id & 0x1F) | 0x20 first. */",
         "#ifndef SPARKY_CLI_CAN_PRINT_GEN_H",
         "#define SPARKY_CLI_CAN_PRINT_GEN_H",
         "",
         "#include <stddef.h>",
         "#include <stdint.h>",
         "",
         "/** Message name for a DBC frame id, NULL if the DBC has none. */",
         "const char *can_print_name(uint32_t frame_id);",
         "",
         "/** Write \" Name=value ...\" for every signal into buf (always terminated,",
         " *  truncated to n), a value outside its DBC range marked \"!\".  Returns",
         " *  the number of such values (0: decoded cleanly), -1 for an id the DBC",
         " *  does not define, -2 for a length other than the message's. */",
         "int can_print_signals(uint32_t frame_id, const uint8_t *data, uint8_t dlc, char *buf, size_t n);",
         "",
         "/* The range the DBC gives each signal of the frames the host sends, in",
         " * its physical unit: CAN_LIMIT_<MESSAGE>_<SIGNAL>_MIN and _MAX, for the",
         " * host tools to check what they are asked to send. */"]
    for msg in msgs:
        if "Host" not in (msg.senders or []):
            continue
        m = camel_to_snake_case(msg.name).upper()
        for sig in msg.signals:
            if sig.minimum is None or sig.maximum is None:
                continue
            s = camel_to_snake_case(sig.name).upper()
            h.append(f"#define CAN_LIMIT_{m}_{s}_MIN ({float(sig.minimum)!r})")
            h.append(f"#define CAN_LIMIT_{m}_{s}_MAX ({float(sig.maximum)!r})")
    h += ["",
         "#endif",
         ""]
    return "\n".join(c), "\n".join(h)


def write_atomic(path, text):
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(path)), prefix=".gen_print.")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except OSError:
        os.unlink(tmp)
        raise


def main(argv):
    if len(argv) != 3:
        print("usage: gen_print.py DBC OUTDIR", file=sys.stderr)
        return 2
    try:
        db = cantools.database.load_file(argv[1])
        c, h = render(db, argv[1])
        os.makedirs(argv[2], exist_ok=True)
        write_atomic(os.path.join(argv[2], "can_print_gen.c"), c)
        write_atomic(os.path.join(argv[2], "can_print_gen.h"), h)
    except Exception as e:  # noqa: BLE001 - report any failure as one line
        print(f"gen_print: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
