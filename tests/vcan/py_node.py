"""py_node.py - sparky.can.Node against sparky-fw on a SocketCAN bus.

Run by suite-py.sh where sparky-fw (node NODE) is up on IFACE:

    python3 py_node.py IFACE NODE

Over python-can's socketcan interface: Version (the protocol the package
was built with), a parameter read, written, read back and restored, a
torque Command answered with telemetry that carries it, and the node back
in IDLE.  Prints one line, `ok: ...` or `error: ...`; exit status 0 or 1.
"""

from __future__ import annotations

import sys
import time


def run(iface: str, node_id: int) -> str:
    import can

    import sparky
    import sparky.can as sc

    bus = can.Bus(interface="socketcan", channel=iface)
    try:
        # The VM is emulated: on a loaded host its processes, the node's
        # included, stall for seconds (its late-tick count in the log says
        # how much), so answers get a generous deadline and the line says
        # how long the first one took.
        node = sc.Node(bus, node_id, timeout=5.0)
        t0 = time.monotonic()
        v = node.version()
        version_s = time.monotonic() - t0
        want = (sparky._core.FW_PROTOCOL_MAJOR, sparky._core.FW_PROTOCOL_MINOR)
        if v.protocol != want:
            raise AssertionError(f"protocol {v.protocol}, the package's {want}")
        mass = node.param_get("M")
        if node.param_set("M", mass + 5.0) != mass + 5.0 or node.param_get("M") != mass + 5.0:
            raise AssertionError("param set M: not held")
        node.param_set("M", mass)
        # a watchdog longer than a telemetry period of a slow emulator
        # (restored at the end)
        watchdog_s = node.param_get("watchdog_s")
        node.param_set("watchdog_s", 2.0)
        # a torque Command, answered in telemetry with that torque
        node.command_torque(6.0, theta=1.2, phi=0.1)
        group = None
        for g in node.telemetry(timeout=2.0, count=20):
            if abs(g["TorqueApplied"] - 6.0) < 0.01:
                group = g
                break
            node.command_torque(6.0, theta=1.2, phi=0.1)
        node.command_idle()
        if group is None:
            raise AssertionError("no telemetry group with TorqueApplied 6")
        # heartbeats already queued on our socket may predate the idle
        # Command: the node's state is the first that is not active, within 3 s
        limit = time.monotonic() + 3.0
        state = node.heartbeat(timeout=2.0)["state"]
        while state == "active" and time.monotonic() < limit:
            state = node.heartbeat(timeout=2.0)["state"]
        if state not in ("idle", "fault"):
            raise AssertionError(f"state {state} after Mode idle")
        if state == "fault":  # the watchdog, in a slow emulator: cleared, as a host would
            node.clear_faults()
        node.param_set("watchdog_s", watchdog_s)
        return (f"ok: protocol {v.protocol[0]}.{v.protocol[1]}, M {mass:g} -> {mass + 5:g} -> "
                f"{mass:g} (Version in {version_s:.3f} s), watchdog_s {watchdog_s:g} -> 2 -> {watchdog_s:g}, TorqueApplied {group['TorqueApplied']:g} AccelPredicted "
                f"{group['AccelPredicted']:g} (TlmSeq {group.seq}), then {state}")
    finally:
        bus.shutdown()


def main() -> int:
    if len(sys.argv) != 3:
        print("error: usage: py_node.py IFACE NODE")
        return 1
    try:
        print(run(sys.argv[1], int(sys.argv[2])))
        return 0
    except Exception as e:  # every failure is this test's result line
        print(f"error: {type(e).__name__}: {e}")
        return 1


if __name__ == "__main__":
    sys.exit(main())
