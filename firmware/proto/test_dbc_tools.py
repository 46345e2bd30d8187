#!/usr/bin/env python3
"""test_dbc_tools.py DBC [DOC] - what a user of data/sparky.dbc with cantools gets.

Checks, each printed as ok/FAIL, then "N passed, N failed":
  - an idle Command encodes from Mode, ContactMode, Direction and Seq alone
    (Theta and Phi belong to the torque and accel modes), a torque Command
    still needs Theta, and refuses one below its range;
  - ParamSet/ParamGet/ParamReply decode their ParamId by name;
  - the check docs/protocol.md gives for the invalid-number sentinel (raw
    -32768 decodes below the signal's minimum) holds for every signed
    16-bit signal of a message the node sends;
  - dbc_for_node.py's outputs load, and merge with each other and with the
    DBC, without a cantools warning, and decode node 5's frames; its bad
    command lines exit 2;
  - with DOC (docs/protocol.md): its bus budget's frames per second and bus
    loads are those of the DBC's GenMsgCycleTime (the default rates: without
    DriveTorque, which a node sends only with sensors_required = 1), and its
    closed-loop budget those of the DBC's cycle times with DriveTorque and
    the sensor frames a plant sends.
"""
import io
import logging
import os
import subprocess
import sys

import cantools

HERE = os.path.dirname(os.path.abspath(__file__))
results = [0, 0]


def check(ok, what):
    print(("ok: " if ok else "FAIL: ") + what)
    results[0 if ok else 1] += 1


def warnings_of(fn):
    """fn()'s result and the warnings cantools logged meanwhile."""
    buf = io.StringIO()
    h = logging.StreamHandler(buf)
    h.setLevel(logging.WARNING)
    log = logging.getLogger("cantools")
    log.addHandler(h)
    try:
        r = fn()
    finally:
        log.removeHandler(h)
    return r, buf.getvalue()


def node_dbc(dbc, *args):
    p = subprocess.run([sys.executable, os.path.join(HERE, "dbc_for_node.py"), *args[:-1], dbc, *args[-1]],
                       capture_output=True, text=True)
    return p.returncode, p.stdout


# Cyclic messages a node does not send at the default settings.
OFF_BY_DEFAULT = {"DriveTorque"}
# The frames of a closed loop with a plant on the bus, beside the defaults.
LOOP = ("DriveTorque", "SensorImu", "SensorWheel")


def loop_budget(db, text, fps):
    """The closed-loop figures: the default traffic, DriveTorque and the sensor frames."""
    nominal, worst = 111, 135
    loop = fps + round(sum(1000 / db.get_message_by_name(n).cycle_time for n in LOOP))
    check(f"**{loop} frames/s**: {loop * nominal / 1e4:.1f} % of the bus without stuffing, "
          f"{loop * worst / 1e4:.1f} % with the worst" in text,
          f"protocol.md's closed-loop budget: {loop} frames/s at the DBC's cycle times")
    fit = [int(lim * 1e6 // (loop * b)) for lim in (1.0, 0.8) for b in (nominal, worst)]
    check(f"| closed loop | {fit[0]} | {fit[1]} | {fit[2]} | {fit[3]} |" in text,
          f"protocol.md's closed-loop nodes per bus: {fit}")


def budget(db, doc):
    """The figures of the document's Bus budget, from the DBC."""
    with open(doc, encoding="utf-8") as f:
        text = f.read()
    node = [m for m in db.messages
            if "Motor" in m.senders and m.cycle_time and m.name not in OFF_BY_DEFAULT]
    fps = round(sum(1000 / m.cycle_time for m in node))
    nominal, worst = 111, 135  # bit times of an 8-byte base frame, without / with the worst stuffing
    check(f"**{fps} frames/s**: {fps * nominal / 1000:.1f} kbit/s ({fps * nominal / 1e4:.1f} %" in text
          and f"{fps * worst / 1000:.1f} kbit/s ({fps * worst / 1e4:.1f} %)" in text,
          f"protocol.md's bus budget: {fps} frames/s at the DBC's cycle times")
    per = fps + 1000
    check(f"{per} frames/s: {per * nominal / 1e4:.1f} % of the" in text and f"{per * worst / 1e4:.1f} % with" in text,
          f"protocol.md's bus budget: {per} frames/s with a 1 kHz Command stream")
    fit = [int(lim * 1e6 // (per * b)) for lim in (1.0, 0.8) for b in (nominal, worst)]
    check(f"| 5 | 4 |" in text and f"| 4 | 3 |" in text and fit == [5, 4, 4, 3],
          f"protocol.md's nodes per bus: {fit}")
    loop_budget(db, text, fps)


def main(argv):
    dbc = argv[1]
    db = cantools.database.load_file(dbc)
    cmd = db.get_message_by_name("Command")
    try:
        data = cmd.encode({"Mode": 0, "ContactMode": 0, "Direction": 0, "Seq": 1})
        check(data == bytes([0, 1, 0, 0, 0, 0, 0, 0]), "an idle Command encodes without Theta and Phi")
    except Exception as e:  # noqa: BLE001 - any encode failure is the finding
        check(False, f"an idle Command encodes without Theta and Phi: {e}")
    for sig, what in (({"Mode": 1, "ContactMode": 0, "Direction": 0, "Seq": 1, "TorqueSetpoint": 1, "Phi": 0},
                       "a torque Command without Theta"),
                      ({"Mode": 1, "ContactMode": 0, "Direction": 0, "Seq": 1, "TorqueSetpoint": 1, "Theta": 0,
                        "Phi": 0}, "a torque Command with Theta 0")):
        try:
            cmd.encode(sig)
            check(False, f"{what} is refused")
        except Exception:  # noqa: BLE001
            check(True, f"{what} is refused")
    for name in ("ParamSet", "ParamGet", "ParamReply"):
        m = db.get_message_by_name(name)
        d = m.decode(bytes([13, 5] + [0] * 6))
        check(str(d["ParamId"]) == "T_max", f"{name} decodes ParamId 13 as T_max (got {d['ParamId']})")
    n = 0
    for m in db.messages:
        if "Motor" not in m.senders:
            continue
        for s in m.signals:
            if s.is_signed and s.length == 16 and not s.is_float:
                n += 1
                raw = bytearray(8)
                raw[s.start // 8:s.start // 8 + 2] = (0x8000).to_bytes(2, "little")
                v = m.decode(bytes(raw), decode_choices=False)[s.name]
                if not v < s.minimum:
                    check(False, f"{m.name}.{s.name}: raw -32768 decodes to {v}, not below {s.minimum}")
                    n = -1000
    check(n > 0, f"raw -32768 decodes below the minimum in each of {n} signed 16-bit node signals")

    rc1, bus = node_dbc(dbc, ["5", "7"])
    rc2, n5 = node_dbc(dbc, "--no-broadcast", ["5"])
    rc3, n9 = node_dbc(dbc, "--no-broadcast", ["9"])
    check(rc1 == rc2 == rc3 == 0, "dbc_for_node.py runs")

    def merged():
        d = cantools.database.load_file(dbc)
        d.add_dbc_string(n5)
        d.add_dbc_string(n9)
        return d

    nb = sum(1 for m in db.messages if m.frame_id >> 5 == 0)  # broadcast: EstopBroadcast, Sync
    d, warn = warnings_of(merged)
    check(warn == "" and len(d.messages) == 3 * len(db.messages) - 2 * nb,
          f"sparky.dbc + node 5 + node 9 merge without warnings ({len(d.messages)} messages) {warn.strip()}")
    b, warn = warnings_of(lambda: cantools.database.load_string(bus))
    check(warn == "" and len(b.messages) == 2 * len(db.messages) - nb,
          f"a DBC for nodes 5 and 7 loads without warnings ({len(b.messages)} messages) {warn.strip()}")
    hb = d.get_message_by_frame_id((5 << 5) | 0x02)
    v = hb.decode(bytes([1, 7, 0, 0, 0, 0, 0, 0]))
    check(hb.name == "Heartbeat_n5" and v["HbSeq"] == 7 and str(v["State"]) == "idle",
          f"node 5's Heartbeat decodes as Heartbeat_n5 ({hb.name} {v})")
    check(b.get_message_by_frame_id(0).name == "EstopBroadcast", "EstopBroadcast is in the multi-node DBC once")
    check(b.get_message_by_frame_id(1).name == "Sync" and nb == 2,
          f"Sync (id 1) is in the multi-node DBC once, as a broadcast ({nb} broadcast messages)")
    for args in (["0"], ["64"], ["5", "5"], ["x"], []):
        rc, _ = node_dbc(dbc, args)
        check(rc == 2, f"dbc_for_node.py {' '.join(args)}: exit 2 (got {rc})")
    if len(argv) > 2:
        budget(db, argv[2])
    print(f"{results[0]} passed, {results[1]} failed")
    return 1 if results[1] else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
