#!/usr/bin/env python3
"""gen_doc_tables.py DBC DOC - keep the message tables of docs/protocol.md
in step with the DBC.

Everything in DOC after the marker line is replaced by one table per message
(signals, bits, types, scales, units, ranges, value tables, comments), made
from DBC with cantools.  With --check, DOC is not written: exit 1 if its
tables differ from a fresh generation.  The file is written to a temporary
file and renamed.
"""
import os
import sys
import tempfile

import cantools

MARKER = "<!-- Everything below is generated from data/sparky.dbc by firmware/proto/gen_doc_tables.py (make regen). -->"


def num(x):
    return str(int(x)) if float(x).is_integer() else f"{x:g}"


def tables(db):
    out = []
    for m in sorted(db.messages, key=lambda x: x.frame_id):
        d = "host → node" if m.senders == ["Host"] else "node → host"
        out.append(f"### {m.name} — command id {m.frame_id & 0x1F:#04x} (node 1: id {m.frame_id:#05x}), {d}\n")
        out.append((m.comment or "") + "\n")
        out.append("| signal | bits | type | scale | unit | range | notes |")
        out.append("|---|---|---|---|---|---|---|")
        for s in m.signals:
            t = "float32" if s.is_float else ("int" if s.is_signed else "uint") + str(s.length)
            notes = []
            if s.is_multiplexer:
                notes.append("multiplexer")
            if s.multiplexer_ids:
                notes.append(f"only when {s.multiplexer_signal} = {', '.join(map(str, s.multiplexer_ids))}")
            if s.choices:
                notes.append(", ".join(f"{int(k)} {v}" for k, v in s.choices.items()))
            if s.comment:
                notes.append(s.comment)
            out.append(f"| {s.name} | {s.start}..{s.start + s.length - 1} | {t} | {s.scale:g} | {s.unit or '-'} | "
                       f"{num(s.minimum)} .. {num(s.maximum)} | {'; '.join(notes)} |")
        out.append("")
    return "\n".join(out) + "\n"


def main(argv):
    check = "--check" in argv
    args = [a for a in argv[1:] if a != "--check"]
    if len(args) != 2:
        print("usage: gen_doc_tables.py [--check] DBC DOC", file=sys.stderr)
        return 2
    db = cantools.database.load_file(args[0])
    with open(args[1], encoding="utf-8") as f:
        text = f.read()
    if MARKER not in text:
        print(f"gen_doc_tables: {args[1]} has no marker line", file=sys.stderr)
        return 1
    new = text.split(MARKER, 1)[0] + MARKER + "\n\n" + tables(db)
    if check:
        if new != text:
            print(f"gen_doc_tables: the message tables of {args[1]} differ from {args[0]} (run make regen)",
                  file=sys.stderr)
            return 1
        return 0
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(args[1])), prefix=".gen_doc.")
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        f.write(new)
    os.replace(tmp, args[1])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
