#!/usr/bin/env python3
"""check_dbc_doc.py DBC - every signal of the DBC says what its numbers mean.

Fails (exit 1, one line per problem) unless:
  - every signal has a unit, or a comment (CM_ SG_) when it has none
    (enumerations, bit fields, ids, tokens, sequence numbers);
  - every enumeration (VAL_) has a comment that names each of its values
    ("0 idle, 1 torque, ...");
  - every counter (a name ending in Count, Seq, Errors, Failures, Overrun,
    Ticks, Superseded or starting with Rej) has a unit or, for the
    modulo-256 sequence counters, a comment;
  - a float signal whose unit depends on another signal (ParamSet.Value,
    ParamReply.Value) says so in its comment;
  - every message the node sends periodically has its period at the
    default rates (GenMsgCycleTime), and the node's event messages
    (EVENT_MESSAGES) none;
  - the telemetry group's messages (Telemetry*) start half a period after
    the heartbeat group's (GenMsgStartDelayTime = GenMsgCycleTime / 2, as
    fw_core.c boot() schedules them), the other messages with no delay;
  - every signal comment (CM_ SG_) is about a signal of its message
    (cantools drops one that is not, silently);
  - the database comment's "ids 0xA..0xB" of node 1 are the lowest and the
    highest id of node 1's messages.
"""
import re
import sys

import cantools

# Sent by the node on an event, not on a period: a fault raised or
# cleared, an answer to ParamGet/ParamSet, an answer to VersionGet (and at boot),
# an answer to ParamSave/ParamErase (and at boot).
EVENT_MESSAGES = {"Fault", "ParamReply", "Version", "ParamStoreReply"}

COUNTER = re.compile(r"(^Rej|Count$|Errors$|Failures$|Overrun$|Ticks$|Superseded$)")


def start_delay_ms(m):
    """The message's GenMsgStartDelayTime in ms (0 when not set)."""
    attrs = m.dbc.attributes if m.dbc is not None else {}
    a = attrs.get("GenMsgStartDelayTime")
    return int(a.value) if a is not None else 0


def raw_checks(path, db):
    """Checks on the text, for what cantools does not keep."""
    with open(path, encoding="utf-8") as f:
        text = f.read()
    bad = []
    sigs = {(m.frame_id, s.name) for m in db.messages for s in m.signals}
    for fid, name in re.findall(r"^CM_ SG_ (\d+) (\w+) ", text, re.M):
        if (int(fid), name) not in sigs:
            bad.append(f"CM_ SG_ {fid} {name}: message {fid} has no signal {name}")
    ids = sorted(m.frame_id for m in db.messages if m.frame_id >> 5 == 1)
    claim = re.search(r"defined for node 1 \(ids (0x[0-9A-Fa-f]+)\.\.(0x[0-9A-Fa-f]+)", db.dbc.comment
                      if db.dbc is not None and getattr(db.dbc, "comment", None) else text)
    if claim is None:
        bad.append("the database comment does not say node 1's ids (\"defined for node 1 (ids 0x..0x\")")
    elif (int(claim.group(1), 16), int(claim.group(2), 16)) != (ids[0], ids[-1]):
        bad.append(f"the database comment says node 1's ids are {claim.group(1)}..{claim.group(2)}, "
                   f"the messages use {ids[0]:#04x}..{ids[-1]:#04x}")
    return bad


def main(argv):
    if len(argv) != 2:
        print("usage: check_dbc_doc.py DBC", file=sys.stderr)
        return 2
    db = cantools.database.load_file(argv[1])
    bad = []
    total = 0
    for m in db.messages:
        for s in m.signals:
            total += 1
            where = f"{m.name}.{s.name}"
            if not s.unit and not s.comment:
                bad.append(f"{where}: no unit and no comment")
            if s.choices:
                c = s.comment or ""
                for v in s.choices:
                    if not re.search(rf"\b{int(v)}\b", c):
                        bad.append(f"{where}: the comment does not say what value {int(v)} means")
            if COUNTER.search(s.name) and not s.unit:
                bad.append(f"{where}: a counter without a unit")
            if s.is_float and not s.unit and "ParamId" not in (s.comment or ""):
                bad.append(f"{where}: float without a unit, and the comment does not say where its unit comes from")
    for m in db.messages:
        if "Motor" not in m.senders:
            continue
        if m.name in EVENT_MESSAGES and m.cycle_time:
            bad.append(f"{m.name}: an event message with a GenMsgCycleTime ({m.cycle_time} ms)")
        if m.name not in EVENT_MESSAGES and not m.cycle_time:
            bad.append(f"{m.name}: a periodic message of the node without a GenMsgCycleTime")
        delay = start_delay_ms(m)
        want = (m.cycle_time or 0) // 2 if m.name.startswith("Telemetry") else 0
        if delay != want:
            bad.append(f"{m.name}: GenMsgStartDelayTime {delay} ms, the firmware starts it after {want} ms")
    bad += raw_checks(argv[1], db)
    for b in bad:
        print("FAIL: " + b)
    print(f"{total} signals checked, {len(bad)} problems")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
