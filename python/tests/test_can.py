"""sparky.can against the firmware's core as a simulated node, on
python-can's virtual bus with the node's clock advanced by the test: the
state machine, the watchdog, parameters, Estop, rejected frames, telemetry."""

from __future__ import annotations

import itertools
import math
import struct
import time
from collections.abc import Iterator

import can
import numpy as np
import pytest

import sparky
import sparky.can as sc

_channels = itertools.count()


@pytest.fixture
def rig() -> Iterator[tuple[sc.Node, sc.SimulatedNode, can.BusABC]]:
    """A host Node and a simulated node 5 on a private virtual channel."""
    ch = f"sparky-test-{next(_channels)}"
    host = can.Bus(interface="virtual", channel=ch)
    nb = can.Bus(interface="virtual", channel=ch)
    sim = sc.SimulatedNode(nb, node_id=5, tick_hz=1000, build_id=0xABCDEF)
    host_node = sc.Node(host, 5, timeout=1.0)
    with sim:
        yield host_node, sim, host
    host.shutdown()
    nb.shutdown()


def settle(sim: sc.SimulatedNode, ticks: int = 1) -> None:
    """Let the background thread take what was sent, then run ticks."""
    time.sleep(0.03)
    sim.tick(ticks)


def drain(bus: can.BusABC) -> None:
    while bus.recv(timeout=0) is not None:
        pass


def q(x: float, scale: float) -> float:
    """A value as the node decodes a Command signal: its raw integer times the
    scale, in float (the generated decoder's arithmetic)."""
    return float(round(x / scale) * np.float32(scale))


def test_version_is_the_firmware_and_the_dbc(rig: tuple[sc.Node, sc.SimulatedNode, can.BusABC]) -> None:
    node, _, _ = rig
    v = node.version()
    assert v.protocol == (sparky._core.FW_PROTOCOL_MAJOR, sparky._core.FW_PROTOCOL_MINOR)
    assert sc.database().version == f"sparky-can {v.protocol[0]}.{v.protocol[1]}"
    assert v.build_id == 0xABCDEF


def test_a_request_is_not_answered_by_what_was_queued_before_it() -> None:
    ch = f"sparky-stale-{next(_channels)}"
    host, nb, other = (can.Bus(interface="virtual", channel=ch) for _ in range(3))
    stale = sc.database().get_message_by_name("Version").encode(
        {"ProtocolMajor": 0, "ProtocolMinor": 0, "FirmwareMajor": 0, "FirmwareMinor": 0,
         "FirmwarePatch": 0, "BuildId": 0x123456})
    try:
        other.send(can.Message(arbitration_id=sc.frame_id(5, "Version"), data=stale,
                               is_extended_id=False))
        with sc.SimulatedNode(nb, node_id=5, build_id=0xABCDEF):
            assert sc.Node(host, 5, timeout=1.0).version().build_id == 0xABCDEF
    finally:
        for b in (host, nb, other):
            b.shutdown()


def test_state_machine_and_torque(rig: tuple[sc.Node, sc.SimulatedNode, can.BusABC]) -> None:
    node, sim, host = rig
    assert sim.state == "idle" and sim.torque == 0.0
    assert node.param_set("watchdog_s", 2.0) == 2.0  # commands 0.1 s apart below
    node.command_torque(6.0, theta=1.2, phi=0.1)
    settle(sim)
    assert sim.state == "active" and sim.torque == pytest.approx(6.0, abs=1e-12)
    # a torque beyond the feasible range is clamped to the library's range end
    node.command_torque(40.0, theta=1.2, phi=0.1)
    settle(sim)
    r = sparky.torque_range(q(1.2, 1e-4), q(0.1, 1e-4))
    assert sim.torque == pytest.approx(float(r.torque_hi), rel=1e-12)
    drain(host)
    sim.advance(0.1)
    hb = node.heartbeat(timeout=0)
    assert hb["state"] == "active" and hb["LimiterBits"] == int(r.hi_bits)
    node.command_idle()
    settle(sim)
    assert sim.state == "idle" and sim.torque == 0.0


def test_accel_is_the_inverse_dynamics(rig: tuple[sc.Node, sc.SimulatedNode, can.BusABC]) -> None:
    node, sim, _ = rig
    node.command_accel(0.3, theta=1.3, phi=0.05)
    settle(sim)
    inv = sparky.inverse(q(1.3, 1e-4), q(0.05, 1e-4), q(0.3, 1e-3))
    assert sim.torque == pytest.approx(float(inv.torque), rel=1e-9)


def test_telemetry_is_the_library(rig: tuple[sc.Node, sc.SimulatedNode, can.BusABC]) -> None:
    node, sim, host = rig
    node.command_torque(6.0, theta=1.2, phi=0.1)
    settle(sim)
    drain(host)
    sim.advance(0.05)
    groups = list(node.telemetry(timeout=0))
    assert len(groups) == 5  # 100 Hz on the node's clock
    t = groups[-1]
    s = sparky.forward(q(1.2, 1e-4), q(0.1, 1e-4), 6.0)
    assert t["TorqueApplied"] == pytest.approx(6.0)
    assert t["AccelPredicted"] == pytest.approx(float(s.a), abs=1e-3)
    assert t["FOy"] == pytest.approx(float(s.F_Oy), abs=0.1)
    assert t["MarginTipFront"] == pytest.approx(float(s.margin_tip_front), abs=0.01)
    assert not t.invalid and not t.saturated and t.forward_flags == 0 and t.flag_names == []
    assert [g.seq for g in groups] == sorted(g.seq for g in groups)


def test_telemetry_saturation_is_said(rig: tuple[sc.Node, sc.SimulatedNode, can.BusABC]) -> None:
    node, sim, host = rig
    assert node.param_set("M", 1000.0) == 1000.0
    node.command_torque(30.0, theta=1.2, phi=0.1)
    settle(sim)
    drain(host)
    sim.advance(0.02)
    t = next(node.telemetry(timeout=0))
    assert t["FOy"] == 3000.0 and "FOy" in t.saturated  # the true F_Oy is about 9.8 kN


def test_invalid_sentinel_is_nan_with_its_flag() -> None:
    msg = sc.database().get_message_by_name("TelemetryForces")
    data = msg.encode({"FLx": 0, "FLy": 0, "FOx": 0, "FOy": 0}, scaling=False)
    raw = bytearray(data)
    raw[0:2] = struct.pack("<h", sc.INVALID_RAW)
    values, invalid, _ = sc.decode_telemetry("TelemetryForces", bytes(raw))
    assert math.isnan(values["FLx"]) and invalid == {"FLx"} and values["FLy"] == 0.0
    # and through the iterator: a group with the sentinel, sent by hand
    bus_a = can.Bus(interface="virtual", channel="sparky-sentinel")
    bus_b = can.Bus(interface="virtual", channel="sparky-sentinel")
    try:
        frames = {}
        for name in sc._TELEMETRY:
            m = sc.database().get_message_by_name(name)
            frames[name] = bytearray(m.encode({s.name: 0 for s in m.signals}, scaling=False))
        frames["TelemetryForces"] = raw
        frames["TelemetryStatus"][0:2] = struct.pack("<H", sparky.FLAGS["geometry"])
        for name, d in frames.items():
            bus_b.send(can.Message(arbitration_id=sc.frame_id(2, name), data=bytes(d),
                                   is_extended_id=False))
        t = next(sc.Node(bus_a, 2).telemetry(timeout=0.5))
        assert math.isnan(t["FLx"]) and t.invalid == {"FLx"} and t.flag_names == ["geometry"]
    finally:
        bus_a.shutdown()
        bus_b.shutdown()


def test_watchdog(rig: tuple[sc.Node, sc.SimulatedNode, can.BusABC]) -> None:
    node, sim, host = rig
    assert node.param_get("watchdog_s") == pytest.approx(0.1)
    node.command_torque(6.0, theta=1.2, phi=0.1)
    settle(sim)
    sim.advance(0.09)
    assert sim.state == "active"
    drain(host)
    sim.advance(0.02)
    assert sim.state == "fault" and sim.torque == 0.0
    fault = node._wait("Fault", timeout=0)
    assert fault["Code"] == 1 and fault["Active"] == 1  # watchdog
    before = sim.rejects["state"]
    node.command_torque(6.0, theta=1.2, phi=0.1)
    settle(sim)
    assert sim.rejects["state"] == before + 1 and sim.state == "fault"
    node.clear_faults()
    settle(sim)
    assert sim.state == "idle"


def test_params(rig: tuple[sc.Node, sc.SimulatedNode, can.BusABC]) -> None:
    node, sim, _ = rig
    assert node.param_dump() == sparky.Params()
    assert node.param_set("M", 40.0) == 40.0 and node.param_get("M") == 40.0
    with pytest.raises(sc.ParamRefused, match="invalid: mass must be positive") as e:
        node.param_set("M", -1.0)
    assert e.value.status == "invalid" and e.value.value == 40.0
    with pytest.raises(sc.ParamRefused, match="read_only"):
        node.param_set("tick_hz", 1000.0)
    assert node.param_get("node_id") == 5.0
    with pytest.raises(ValueError, match="unknown parameter 'mass'"):
        node.param_set("mass", 1.0)
    with pytest.raises(ValueError, match="not a finite number"):
        node.param_set("M", math.nan)
    with pytest.raises(ValueError, match="beyond the node's limits"):
        node.param_set("watchdog_s", 100.0)
    node.command_torque(6.0, theta=1.2, phi=0.1)
    settle(sim)
    with pytest.raises(sc.ParamRefused, match="wrong_state"):
        node.param_set("mu3", 0.3)
    node.command_idle()
    settle(sim)
    # load writes the changed keys only, in an order that keeps the set valid
    target = sparky.Params(e_y=0.1, l_L=0.04, mu3=0.3)
    assert node.param_load(target) == ["M", "mu3", "l_L", "e_y"]
    assert node.param_dump() == target
    assert node.param_load(target) == []
    with pytest.raises(ValueError, match="beyond the node's limits"):
        node.param_load(sparky.Params(T_max=500.0))


def boot(flash: bytes | None = None, store: bool = True) -> tuple[sc.Node, sc.SimulatedNode,
                                                                    can.BusABC, can.BusABC]:
    """A host Node and a simulated node 5 with a parameter store; the host's
    bus is opened first, so it sees the node's boot report."""
    ch = f"sparky-store-{next(_channels)}"
    host = can.Bus(interface="virtual", channel=ch)
    nb = can.Bus(interface="virtual", channel=ch)
    sim = sc.SimulatedNode(nb, node_id=5, store=store, flash=flash)
    return sc.Node(host, 5, timeout=1.0), sim, host, nb


def boot_report(node: sc.Node) -> dict[str, int]:
    return {k: int(v) for k, v in node._wait("ParamStoreReply", lambda x: x["Op"] == 2).items()}


def test_param_save_and_erase_survive_a_reboot() -> None:
    node, sim, host, nb = boot()
    with sim:
        r = boot_report(node)
        assert (r["Status"], r["ValidCopies"], r["CopySeq"]) == (5, 0, 0)  # defaults
        assert node.param_set("M", 40.0) == 40.0 and node.param_set("watchdog_s", 0.5) == 0.5
        assert node.param_save() == sc.Stored(copy_seq=1, valid_copies=1)
        assert node.param_set("M", 25.0) == 25.0
        assert node.param_save() == sc.Stored(copy_seq=2, valid_copies=2)
        flash = sim.flash
    host.shutdown()
    nb.shutdown()
    assert flash is not None and len(flash) == sparky._core.FW_SIM_FLASH_BYTES
    # the "reboot": a new node on the old flash loads the newest copy
    node, sim, host, nb = boot(flash)
    with sim:
        r = boot_report(node)
        assert (r["Status"], r["ValidCopies"], r["CopySeq"]) == (0, 2, 2)
        assert node.param_get("M") == 25.0 and node.param_get("watchdog_s") == 0.5
        erased = node.param_erase()
        assert erased.valid_copies == 0
        assert node.param_get("M") == 25.0  # the parameters in force do not change
        flash = sim.flash
    host.shutdown()
    nb.shutdown()
    node, sim, host, nb = boot(flash)
    with sim:
        assert boot_report(node)["Status"] == 5
        assert node.param_dump() == sparky.Params()
    host.shutdown()
    nb.shutdown()


def test_param_store_refusals() -> None:
    # no store: refused, as sparky-fw without --param-file
    node, sim, host, nb = boot(store=False)
    with sim:
        for op in (node.param_save, node.param_erase):
            with pytest.raises(sc.StoreRefused, match="no_store: the node has no parameter store") as e:
                op()
            assert e.value.status == "no_store" and e.value.valid_copies == 0
        assert sim.flash is None
        assert sim.rejects["range"] == 2  # the firmware counts them as rejects too
    host.shutdown()
    nb.shutdown()
    node, sim, host, nb = boot()
    with sim:
        assert node.param_save().copy_seq == 1
        # ACTIVE: refused, nothing saved
        node.command_torque(6.0, theta=1.2, phi=0.1)
        settle(sim)
        assert sim.state == "active"
        for op in (node.param_save, node.param_erase):
            with pytest.raises(sc.StoreRefused, match="wrong_state: refused while the node is "
                                                      "ACTIVE") as e:
                op()
            assert e.value.status == "wrong_state" and e.value.valid_copies == 1
        node.command_idle()
        settle(sim)
        # a failing flash: the older copy is kept
        sim.fail_flash()
        with pytest.raises(sc.StoreRefused, match="flash_error: .* the older copy, if any, is "
                                                  "kept") as e:
            node.param_save()
        assert e.value.status == "flash_error"
        sim.fail_flash(False)
        assert node.param_save() == sc.Stored(copy_seq=2, valid_copies=2)
        # an answer that does not come
        sim.stop()
        with pytest.raises(sc.NodeTimeout, match="param save: no ParamStoreReply from node 5 "
                                                 "within 0.1 s"):
            node.param_save(timeout=0.1)
    host.shutdown()
    nb.shutdown()


def test_sim_store_arguments() -> None:
    nb = can.Bus(interface="virtual", channel=f"sparky-store-{next(_channels)}")
    with pytest.raises(ValueError, match="give store=True"):
        sc.SimulatedNode(nb, flash=b"\xff" * sparky._core.FW_SIM_FLASH_BYTES)
    with pytest.raises(ValueError, match="flash must be"):
        sc.SimulatedNode(nb, store=True, flash=b"\xff" * 10)
    with pytest.raises(TypeError):
        sc.SimulatedNode(nb, store=True, flash=12)  # type: ignore[arg-type]
    # a corrupted copy fails its CRC: the defaults, said at boot
    node, sim, host, nb2 = boot()
    with sim:
        node.param_set("M", 30.0)
        node.param_save()
        image = bytearray(sim.flash or b"")
    host.shutdown()
    nb2.shutdown()
    image[20] ^= 0x01
    node, sim, host, nb2 = boot(bytes(image))
    with sim:
        r = boot_report(node)
        assert r["Status"] == 6 and r["ValidCopies"] == 0  # bad_copies
        assert node.param_get("M") == 15.0
    host.shutdown()
    nb2.shutdown()
    nb.shutdown()


def test_estop(rig: tuple[sc.Node, sc.SimulatedNode, can.BusABC]) -> None:
    node, sim, _ = rig
    node.command_torque(6.0, theta=1.2, phi=0.1)
    settle(sim)
    assert sim.torque == pytest.approx(6.0)
    node.estop()
    settle(sim)
    assert sim.state == "estop" and sim.torque == 0.0
    node.command_idle()
    settle(sim)
    assert sim.rejects["state"] == 1
    node.clear_faults()  # without ClearEstop: refused
    settle(sim)
    assert sim.state == "estop" and sim.rejects["state"] == 2
    node.clear_faults(clear_estop=True)
    settle(sim)
    assert sim.state == "idle"
    node.estop_all()
    settle(sim)
    assert sim.state == "estop"


def test_rejects(rig: tuple[sc.Node, sc.SimulatedNode, can.BusABC]) -> None:
    node, sim, host = rig
    node.param_set("watchdog_s", 2.0)
    cmd = sc.frame_id(5, "Command")
    host.send(can.Message(arbitration_id=cmd, data=b"\x01\x01\x00\x00", is_extended_id=False))
    host.send(can.Message(arbitration_id=cmd, data=bytes(8), is_extended_id=True))
    host.send(can.Message(arbitration_id=5 << 5 | 0x1F, data=bytes(8), is_extended_id=False))
    settle(sim)
    seq = node.command_torque(6.0, theta=1.2, phi=0.1)
    assert isinstance(seq, int)
    settle(sim)
    node._seq = seq - 1  # the same Seq again: it does not advance
    node.command_torque(5.0, theta=1.2, phi=0.1)
    settle(sim)
    assert sim.torque == pytest.approx(6.0)
    with pytest.raises(ValueError, match=r"Command.Theta = 3.5 is outside its range"):
        node.command_torque(6.0, theta=3.5)
    with pytest.raises(ValueError, match="TorqueSetpoint = 400"):
        node.command_torque(400.0, theta=1.2)
    with pytest.raises(ValueError, match="direction must be one of"):
        node.command_torque(1.0, direction="up")
    want = {"dlc": 1, "unknown_id": 1, "format": 1, "seq": 1}
    got = sim.rejects
    assert {k: got[k] for k in want} == want
    drain(host)
    sim.advance(0.1)
    totals = node.rejects(timeout=0)
    assert {k: totals[k] for k in want} == want
    # a Command the library finds no physical solution for (friction
    # jamming): rejected (range), the torque in force unchanged
    th = q(0.05, 1e-4)
    bits = int(sparky.forward(th, 0.0, 1.0, "backward", on_invalid="nan").flag_bits)
    assert sparky.flag_names(bits & sparky.FLAGS_INVALID) == ["ill_posed"]
    node.command_torque(1.0, theta=0.05, phi=0.0, direction="backward")
    settle(sim)
    assert sim.rejects["range"] == 1 and sim.torque == pytest.approx(6.0)


def test_node_arguments() -> None:
    bus = can.Bus(interface="virtual", channel="sparky-args")
    try:
        for bad in (0, 64, True, 1.0):
            with pytest.raises(ValueError, match="node_id"):
                sc.Node(bus, bad)  # type: ignore[arg-type]
        with pytest.raises(sc.NodeTimeout, match="no Version from node 9"):
            sc.Node(bus, 9, timeout=0.05).version()
        with pytest.raises(sc.NodeTimeout, match="no ParamReply for M from node 9"):
            sc.Node(bus, 9, timeout=0.05).param_get("M")
    finally:
        bus.shutdown()
    with pytest.raises(ValueError, match="node_id"):
        sparky._core.SimCore(node_id=0)
    assert set(sc.PARAMS) >= set(sparky.KEYS) | {"watchdog_s", "telemetry_hz", "tick_hz"}
    assert np.isclose(sc.PARAMS["watchdog_s"].max, 60)


def test_bus_off(rig: tuple[sc.Node, sc.SimulatedNode, can.BusABC]) -> None:
    node, sim, host = rig
    node.command_torque(6.0, theta=1.2, phi=0.1)
    settle(sim)
    assert sim.state == "active"
    drain(host)
    sim.core.set_bus_off(True)
    sim.tick()
    assert sim.state == "fault" and sim.torque == 0.0
    fault = node._wait("Fault", timeout=0)
    assert fault["Code"] == 3 and fault["Detail"] == 1  # bus_off, the first time
    node.clear_faults()
    settle(sim)
    assert sim.state == "fault"  # the condition remains
    sim.core.set_bus_off(False)
    node.clear_faults()
    settle(sim)
    assert sim.state == "idle"


def test_sim_core_refuses_what_is_no_frame() -> None:
    core = sparky._core.SimCore(node_id=3)
    with pytest.raises(ValueError, match="at most 8 bytes"):
        core.push(3 << 5 | 3, bytes(9))
    with pytest.raises(ValueError, match="tick_hz"):
        sparky._core.SimCore(node_id=3, tick_hz=0)
    for _ in range(1024):
        core.push(3 << 5 | 8, bytes(8))
    with pytest.raises(OverflowError, match="queue is full"):
        core.push(3 << 5 | 8, bytes(8))
    core.tick(1000)  # boot, and 16 + 64 frames a tick: handled, then drained as overrun
    assert core.state == 1 and core.rejects[REJECT_OVERRUN] == 64 and core.queued == 1024 - 80


REJECT_OVERRUN = sc.REJECT_CLASSES.index("overrun")
