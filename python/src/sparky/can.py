"""sparky.can: the motor controller on CAN, from Python (python-can, cantools).

:class:`Node` talks to one node with the protocol of data/sparky.dbc (shipped
with the package) and the rules of ``sparky-dyn can``: commands with an
advancing sequence number, parameters by ParamGet/ParamSet with a token and
the value in force read back, a model written only in an order that keeps it
valid, the saved copy in the node's flash (ParamSave / ParamErase), Estop,
ClearFaults, Version, and decoded telemetry in which a number
the node flags invalid (the raw minimum -32768, below every DBC range) is NaN
and named in :attr:`Telemetry.invalid`, never passed off as a value.

:class:`SimulatedNode` is the firmware's own core (firmware/core, as sparky-fw
links it) on a python-can bus, on a clock that advances only when it is
told: for tests and for trying a host program without hardware.

Examples
--------
>>> import can, sparky.can as sc
>>> host = can.Bus(interface="virtual", channel="doc")
>>> with sc.SimulatedNode(can.Bus(interface="virtual", channel="doc"), node_id=1):
...     node = sc.Node(host, 1)
...     node.param_get("M")
15.0
"""

from __future__ import annotations

import contextlib
import math
import struct
import threading
import time
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from importlib import resources
from typing import Any, NamedTuple

import can
from can.interfaces.socketcan import SocketcanBus
import cantools
import numpy as np

from . import _core
from ._params import KEYS, Params

#: Controller states (Heartbeat.State), by value.
STATES: tuple[str, ...] = ("boot", "idle", "active", "fault", "estop")
#: Rejected-frame classes, in the firmware's order (fw_reject).
REJECT_CLASSES: tuple[str, ...] = ("dlc", "unknown_id", "format", "not_finite", "range", "state",
                                   "seq", "overrun")
#: ParamStoreReply.Status names, by value.
STORE_STATUS: tuple[str, ...] = ("ok", "no_store", "wrong_state", "flash_error", "invalid",
                                 "defaults", "bad_copies")
#: What a refused save or erase means (as ``sparky-dyn can param save|erase`` says it).
_STORE_WHY: dict[str, str] = {
    "no_store": "the node has no parameter store (sparky-fw without --param-file, a "
                "SimulatedNode without store=True)",
    "wrong_state": "refused while the node is ACTIVE (stop it first: command_idle())",
    "flash_error": "a flash erase, program or read failed; the older copy, if any, is kept",
    "invalid": "the parameters in force fail the boot checks: nothing saved",
}
_STORE_OPS = {"save": 0, "erase": 1}
#: A save stops the node for a sector erase (up to about 2 s on the
#: STM32F405): the default wait for its answer leaves room, as the CLI's.
STORE_TIMEOUT_S = 5.0
#: ParamReply.Status names, by value.
PARAM_STATUS: tuple[str, ...] = ("ok", "unknown_id", "not_finite", "out_of_range", "invalid",
                                 "wrong_state", "read_only")
#: Raw value of a 16-bit telemetry number the node flags invalid.
INVALID_RAW = -32768
_DIRECTION_CODES = {"rest": 0, "forward": 1, "backward": 2}
_MODE_CODES = {"push": 0, "lift-push": 1, "lift-pull": 2}
_TELEMETRY = ("TelemetryTorque", "TelemetryForces", "TelemetryMarginsA", "TelemetryMarginsB",
              "TelemetryRange", "TelemetryStatus")


class ParamDesc(NamedTuple):
    """One entry of the firmware's parameter table (docs/protocol.md)."""

    id: int
    name: str
    unit: str
    min: float
    max: float
    read_only: bool
    integer: bool


#: The firmware's parameters by name (its own table, compiled in).
PARAMS: dict[str, ParamDesc] = {
    t[1]: ParamDesc(t[0], t[1], t[2], t[3], t[4], bool(t[5]), bool(t[6]))
    for t in _core.fw_param_table()
}


class NodeError(RuntimeError):
    """The node did not do what was asked."""


class NodeTimeout(NodeError, TimeoutError):
    """No answer from the node in time."""


class ParamRefused(NodeError):
    """A ParamReply with a status other than ok.

    Attributes
    ----------
    status : str
        One of :data:`PARAM_STATUS`.
    error : str or None
        The library's reason (sparky_error_name) when status is "invalid".
    value : float
        The value in force on the node.
    """

    def __init__(self, message: str, status: str, error: str | None, value: float) -> None:
        super().__init__(message)
        self.status, self.error, self.value = status, error, value


class StoreRefused(NodeError):
    """A ParamStoreReply with a status other than ok: the save or erase was not done.

    Attributes
    ----------
    status : str
        One of :data:`STORE_STATUS` ("no_store", "wrong_state",
        "flash_error", "invalid").
    valid_copies : int
        Saved copies on the node that pass their CRC (0..2).
    """

    def __init__(self, message: str, status: str, valid_copies: int) -> None:
        super().__init__(message)
        self.status, self.valid_copies = status, valid_copies


class Stored(NamedTuple):
    """What a save or an erase did (ParamStoreReply)."""

    #: Sequence number of the copy written (save); after an erase, as the node reports it.
    copy_seq: int
    #: Saved copies that pass their CRC after the operation (0..2; 0 after an erase).
    valid_copies: int


class Version(NamedTuple):
    protocol: tuple[int, int]
    firmware: tuple[int, int, int]
    build_id: int


@dataclass
class Telemetry:
    """One telemetry group (the six Telemetry* frames of one TlmSeq).

    Attributes
    ----------
    seq : int
        TlmSeq of the group.
    values : dict
        Every signal of the group in SI units by its DBC name
        (TorqueApplied, AccelPredicted, FLx, MarginFloor, TorqueLo, ...);
        NaN where the node sent the invalid sentinel.
    invalid : set of str
        The signals that carried the sentinel: the evaluation had no
        physical meaning there (see forward_flags).
    saturated : set of str
        The signals at an end of their DBC range: the node saturates a
        number beyond it (a force of 3000 N means "at least 3000 N").
    forward_flags, eval_flags : int
        TelemetryStatus: the library's flags of the forward solution at the
        applied torque, and of the setpoint's evaluation.
    """

    seq: int
    values: dict[str, float] = field(default_factory=dict)
    invalid: set[str] = field(default_factory=set)
    forward_flags: int = 0
    eval_flags: int = 0
    saturated: set[str] = field(default_factory=set)

    def __getitem__(self, name: str) -> float:
        return self.values[name]

    @property
    def flag_names(self) -> list[str]:
        """The library's names of forward_flags."""
        from ._api import flag_names
        return flag_names(self.forward_flags)


def dbc_path() -> str:
    """data/sparky.dbc, as shipped with the package."""
    return str(resources.files("sparky.data").joinpath("sparky.dbc"))


_DB: list[Any] = []


def database() -> Any:
    """The protocol (cantools database of data/sparky.dbc)."""
    if not _DB:
        _DB.append(cantools.database.load_file(dbc_path()))
    return _DB[0]


def frame_id(node_id: int, message: str) -> int:
    """The 11-bit id of a message for a node: node << 5 | command id."""
    msg = database().get_message_by_name(message)
    return int(node_id) << 5 | (int(msg.frame_id) & 0x1F)


def _float32(value: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", value))[0])


def _short(value: float) -> float:
    """A float32 as the shortest decimal that reads back to it (0.35, not 0.3499...)."""
    return float(np.format_float_positional(np.float32(value), unique=True, trim="-"))


def decode_telemetry(message: str, data: bytes) -> tuple[dict[str, float], set[str], set[str]]:
    """Decode one Telemetry* frame: values (NaN for the sentinel), the names
    of the invalid ones and of those at an end of their range (saturated)."""
    msg = database().get_message_by_name(message)
    raw = msg.decode(data, scaling=False, decode_choices=False)
    scaled = msg.decode(data, decode_choices=False)
    values: dict[str, float] = {}
    invalid: set[str] = set()
    saturated: set[str] = set()
    for sig in msg.signals:
        if sig.is_signed and sig.length == 16 and raw[sig.name] == INVALID_RAW:
            values[sig.name] = math.nan
            invalid.add(sig.name)
            continue
        values[sig.name] = float(scaled[sig.name])
        if sig.is_signed and values[sig.name] in (sig.minimum, sig.maximum):
            saturated.add(sig.name)
    return values, invalid, saturated


# Frames dropped at most before a request: a few times a SocketCAN socket's
# default receive queue.
_DROP_QUEUED_MAX = 4096


class Node:
    """A client of one motor controller node.

    Parameters
    ----------
    bus : can.BusABC
        A python-can bus (SocketCAN, virtual, ...).
    node_id : int
        1..63.
    timeout : float
        Seconds to wait for an answer (ParamReply, Version, Heartbeat).

    Notes
    -----
    While the Node waits for an answer it listens to that frame alone: it
    sets the bus's filters to it (in the kernel on SocketCAN) and restores
    them after, and it drops what was queued before its request.  The
    other frames of that time are not delivered; iterate :meth:`telemetry`
    for the stream.  Filtering matters on a real bus: a node sends about a
    thousand frames a second, more than a slow Python host reads, and a
    SocketCAN socket whose queue is full drops what comes next, the answer
    included.
    """

    def __init__(self, bus: can.BusABC, node_id: int, *, timeout: float = 0.5) -> None:
        if isinstance(node_id, bool) or not isinstance(node_id, int) or not 1 <= node_id <= 63:
            raise ValueError(f"node_id must be 1..63, not {node_id!r}")
        self.bus, self.node_id, self.timeout = bus, node_id, float(timeout)
        self._seq = 0
        self._token = 0

    # -- frames -----------------------------------------------------------------
    def _send(self, message: str, signals: Mapping[str, Any], node_id: int | None = None) -> None:
        msg = database().get_message_by_name(message)
        for sig in msg.signals:
            v = signals.get(sig.name)
            if isinstance(v, (int, float)) and sig.minimum is not None and sig.maximum is not None:
                if not sig.minimum <= v <= sig.maximum:
                    raise ValueError(f"{message}.{sig.name} = {v!r} is outside its range "
                                     f"[{sig.minimum:g}, {sig.maximum:g}] {sig.unit or ''}".rstrip())
        data = msg.encode(dict(signals), strict=True)
        nid = self.node_id if node_id is None else node_id
        fid = 0 if message == "EstopBroadcast" else nid << 5 | (msg.frame_id & 0x1F)
        self.bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=False))

    def _drop_queued(self) -> None:
        """Read away what the bus holds now, up to a bound (a bus whose
        traffic outpaces this loop would otherwise hold it forever)."""
        for _ in range(_DROP_QUEUED_MAX):
            if self.bus.recv(timeout=0.0) is None:
                return

    @contextlib.contextmanager
    def _listening(self, *messages: str) -> Iterator[None]:
        """On SocketCAN, the kernel's filters set to this node's `messages`
        for the block (elsewhere the waiting loop's own test is the filter:
        python-can's software filter would end a zero timeout at the first
        frame it drops)."""
        if not isinstance(self.bus, SocketcanBus):
            yield
            return
        saved = self.bus.filters
        self.bus.set_filters([{"can_id": frame_id(self.node_id, m), "can_mask": 0x7FF,
                               "extended": False} for m in messages])
        try:
            yield
        finally:
            self.bus.set_filters(saved)

    def _exchange(self, message: str, signals: Mapping[str, Any], answer: str, match: Any = None,
                  timeout: float | None = None) -> dict[str, Any]:
        """Send `message` and return its `answer` (that `match` accepts)."""
        with self._listening(answer):
            self._drop_queued()
            self._send(message, signals)
            return self._next(answer, match, timeout)

    def _wait(self, message: str, match: Any = None, timeout: float | None = None) -> dict[str, Any]:
        """The next frame `message` of this node (that `match` accepts)."""
        with self._listening(message):
            return self._next(message, match, timeout)

    def _next(self, message: str, match: Any, timeout: float | None) -> dict[str, Any]:
        """The next frame `message` of this node (that `match` accepts), decoded."""
        fid = frame_id(self.node_id, message)
        msg = database().get_message_by_name(message)
        limit = time.monotonic() + (self.timeout if timeout is None else timeout)
        while True:
            m = self.bus.recv(timeout=max(0.0, limit - time.monotonic()))
            if m is None:
                raise NodeTimeout(f"no {message} from node {self.node_id} within "
                                  f"{self.timeout if timeout is None else timeout:g} s")
            if m.is_extended_id or m.arbitration_id != fid or m.dlc != 8:
                continue
            d: dict[str, Any] = msg.decode(bytes(m.data), decode_choices=False)
            if match is None or match(d):
                return d

    def _next_token(self) -> int:
        self._token = (self._token + 1) % 256
        return self._token

    # -- commands -----------------------------------------------------------------
    def _command(self, mode: int, setpoint: float, theta: float, phi: float, direction: str,
                 contact: str, wait_reply: bool) -> int | dict[str, Any]:
        if direction not in _DIRECTION_CODES:
            raise ValueError(f"direction must be one of {', '.join(_DIRECTION_CODES)}, not "
                             f"{direction!r}")
        if contact.replace("_", "-") not in _MODE_CODES:
            raise ValueError(f"mode must be one of {', '.join(_MODE_CODES)}, not {contact!r}")
        for name, v in (("setpoint", setpoint), ("theta", theta), ("phi", phi)):
            if not math.isfinite(v):
                raise ValueError(f"{name} = {v!r} is not a finite number")
        seq = (self._seq + 1) % 256
        signals: dict[str, Any] = {"Mode": mode, "ContactMode": _MODE_CODES[contact.replace("_", "-")],
                                   "Direction": _DIRECTION_CODES[direction], "Seq": seq}
        if mode != 0:  # the multiplexed setpoint and posture: none in idle
            signals["AccelSetpoint" if mode == 2 else "TorqueSetpoint"] = setpoint
            signals["Theta"] = theta
            signals["Phi"] = phi
        if not wait_reply:
            self._send("Command", signals)
            self._seq = seq
            return seq
        with self._listening("TelemetryTorque"):
            self._drop_queued()
            self._send("Command", signals)
            self._seq = seq
            return self._next("TelemetryTorque", lambda d: d["CmdSeqEcho"] == seq, None)

    def command_torque(self, torque: float, theta: float = math.pi / 2, phi: float = 0.0,
                       direction: str = "forward", mode: str = "push",
                       wait_reply: bool = False) -> int | dict[str, Any]:
        """Send a torque setpoint (N*m, both wheels; the node clamps it into
        the feasible range).  Returns the Command's Seq, or with wait_reply the
        TelemetryTorque that echoes it (the node's reply_on_command = 1).

        Raises
        ------
        ValueError
            A value outside its DBC range (torque +-300 N*m, theta
            0.002..3.1396 rad, phi +-1.5708 rad), not finite, or an unknown
            direction or mode; nothing is sent.
        """
        return self._command(1, float(torque), float(theta), float(phi), direction, mode,
                             wait_reply)

    def command_accel(self, accel: float, theta: float = math.pi / 2, phi: float = 0.0,
                      direction: str = "forward", mode: str = "push",
                      wait_reply: bool = False) -> int | dict[str, Any]:
        """Send an acceleration setpoint (m/s^2, +-30); as :meth:`command_torque`."""
        return self._command(2, float(accel), float(theta), float(phi), direction, mode,
                             wait_reply)

    def command_idle(self) -> int:
        """Send Mode idle: torque 0, the node leaves ACTIVE."""
        seq = self._command(0, 0.0, math.pi / 2, 0.0, "rest", "push", False)
        assert isinstance(seq, int)
        return seq

    def estop(self, source: int = 0) -> None:
        """Estop this node: torque 0 in the node's next tick, state ESTOP."""
        self._send("Estop", {"Source": source})

    def estop_all(self, source: int = 0) -> None:
        """EstopBroadcast (id 0): every node on the bus stops."""
        self._send("EstopBroadcast", {"Source": source}, node_id=0)

    def clear_faults(self, clear_estop: bool = False) -> None:
        """ClearFaults (FAULT -> IDLE once no fault remains; ESTOP only with clear_estop)."""
        self._send("ClearFaults", {"ClearEstop": int(bool(clear_estop))})

    # -- state --------------------------------------------------------------------
    def heartbeat(self, timeout: float | None = None) -> dict[str, Any]:
        """The next Heartbeat, decoded, with "state" its name."""
        d = self._wait("Heartbeat", timeout=timeout)
        d["state"] = STATES[int(d["State"])] if int(d["State"]) < len(STATES) else "?"
        return d

    def rejects(self, timeout: float | None = None) -> dict[str, int]:
        """The node's rejected frames by class (RejectTotalsA/B of the next heartbeat group)."""
        with self._listening("RejectTotalsA", "RejectTotalsB"):  # one group's pair
            a = self._next("RejectTotalsA", None, timeout)
            b = self._next("RejectTotalsB", None, timeout)
        both = {**a, **b}
        names = {"dlc": "RejDlc", "unknown_id": "RejUnknownId", "format": "RejFormat",
                 "not_finite": "RejNotFinite", "range": "RejRange", "state": "RejState",
                 "seq": "RejSeq", "overrun": "RejOverrun"}
        return {k: int(both[v]) for k, v in names.items()}

    def version(self) -> Version:
        """VersionGet, and the node's Version."""
        d = self._exchange("VersionGet", {"Token": self._next_token()}, "Version")
        return Version((int(d["ProtocolMajor"]), int(d["ProtocolMinor"])),
                       (int(d["FirmwareMajor"]), int(d["FirmwareMinor"]),
                        int(d["FirmwarePatch"])), int(d["BuildId"]))

    # -- parameters -----------------------------------------------------------------
    @staticmethod
    def _desc(name: str) -> ParamDesc:
        d = PARAMS.get(name)
        if d is None:
            raise ValueError(f"unknown parameter '{name}' (parameters: {' '.join(PARAMS)})")
        return d

    def _param(self, d: ParamDesc, write: bool, value: float = 0.0) -> float:
        token = self._next_token()
        signals: dict[str, Any] = {"ParamId": d.id, "Token": token}
        if write:
            signals["Value"] = value
        try:
            r = self._exchange("ParamSet" if write else "ParamGet", signals, "ParamReply",
                               lambda x: x["Token"] == token and x["ParamId"] == d.id)
        except NodeTimeout:
            raise NodeTimeout(f"param {'set' if write else 'get'}: no ParamReply for {d.name} "
                              f"from node {self.node_id} within {self.timeout:g} s") from None
        status = int(r["Status"])
        held = _short(float(r["Value"]))
        if status != 0:
            sname = PARAM_STATUS[status] if status < len(PARAM_STATUS) else str(status)
            err = _core.error_name(int(r["Error"])) if sname == "invalid" else None
            why = f"{sname}: {err}" if err else sname
            raise ParamRefused(f"param {'set' if write else 'get'} {d.name}: refused by node "
                               f"{self.node_id}: {why} (value in force: {held:g})", sname, err,
                               held)
        return held

    def param_get(self, name: str) -> float:
        """The value in force of a parameter (PARAMS names: the model keys,
        watchdog_s, telemetry_hz, ...), as the shortest decimal of its float32."""
        return self._param(self._desc(name), False)

    def param_set(self, name: str, value: float) -> float:
        """Write a parameter; returns the value in force after the write.

        Raises
        ------
        ValueError
            An unknown name, a value that is not a finite number or beyond
            the node's limits (nothing sent).
        ParamRefused
            The node's refusal (invalid model: with the library's reason;
            wrong state: ACTIVE; read-only).
        """
        d = self._desc(name)
        v = float(value)
        if not math.isfinite(v):
            raise ValueError(f"param set {name}: {value!r} is not a finite number")
        if not d.min <= v <= d.max or (d.integer and v != math.floor(v)):
            raise ValueError(f"param set {name}: {v:g} is beyond the node's limits "
                             f"[{d.min:g}, {d.max:g}]{', a whole number' if d.integer else ''}")
        return self._param(d, True, v)

    def _model(self) -> dict[str, float]:
        return {k: self._param(self._desc(k), False) for k in KEYS}

    def param_dump(self) -> Params:
        """The node's model as a sparky.Params (each value the shortest
        decimal of the float32 the node holds)."""
        return Params(self._model())

    def param_load(self, params: Params | Mapping[str, float]) -> list[str]:
        """Write the keys of a model that differ from the node's, each
        written in an order that keeps the node's set valid (as ``sparky-dyn
        can param load``), each read back.  Returns the keys written.

        Raises
        ------
        ValueError
            The set as float32 values is beyond the node's limits or would be
            refused by the library (its message); nothing is written.
        NodeError
            A write refused or not held; the keys before it stay written.
        """
        p = params if isinstance(params, Params) else Params(params)
        want = {k: _float32(p[k]) for k in KEYS}
        for k, v in want.items():
            d = self._desc(k)
            if not d.min <= v <= d.max:
                raise ValueError(f"param load: {k} = {v:g} is beyond the node's limits "
                                 f"[{d.min:g}, {d.max:g}]")
        Params(want)  # the library's check of the set the node would hold
        cur = {k: _float32(v) for k, v in self._model().items()}
        written: list[str] = []
        while True:
            todo = [k for k in KEYS if struct.pack("<f", cur[k]) != struct.pack("<f", want[k])]
            if not todo:
                return written
            for k in todo:
                trial = dict(cur, **{k: want[k]})
                if Params.valid(trial):
                    break
            else:
                raise NodeError(f"param load: no order of writes keeps node {self.node_id}'s "
                                "set valid")
            held = self._param(self._desc(k), True, want[k])
            if _float32(held) != want[k]:
                raise NodeError(f"param load: node {self.node_id} answered ok for {k} but holds "
                                f"{held:g}, not {_short(want[k]):g}")
            cur[k] = want[k]
            written.append(k)

    def _store(self, op: str, timeout: float | None) -> Stored:
        token = self._next_token()
        code = _STORE_OPS[op]
        wait = STORE_TIMEOUT_S if timeout is None else float(timeout)
        try:
            r = self._exchange("ParamSave" if op == "save" else "ParamErase", {"Token": token},
                               "ParamStoreReply",
                               lambda x: x["Token"] == token and x["Op"] == code, timeout=wait)
        except NodeTimeout:
            raise NodeTimeout(f"param {op}: no ParamStoreReply from node {self.node_id} within "
                              f"{wait:g} s") from None
        status = int(r["Status"])
        copies = int(r["ValidCopies"])
        if status != 0:
            name = STORE_STATUS[status] if status < len(STORE_STATUS) else str(status)
            why = _STORE_WHY.get(name, "not an answer to a save or an erase")
            raise StoreRefused(f"param {op}: refused by node {self.node_id}: {name}: {why} "
                               f"(valid copies: {copies})", name, copies)
        return Stored(int(r["CopySeq"]), copies)

    def param_save(self, timeout: float | None = None) -> Stored:
        """Save the parameters in force to the node's flash (ParamSave), as
        the newer of its two copies: the next boot loads them.  As
        ``sparky-dyn can param save``.

        Parameters
        ----------
        timeout : float, optional
            Seconds to wait for the answer (default :data:`STORE_TIMEOUT_S`:
            the node stops for the flash erase).

        Returns
        -------
        Stored
            The sequence number of the copy written and the valid copies.

        Raises
        ------
        StoreRefused
            The node has no store ("no_store"), is ACTIVE ("wrong_state"),
            its flash failed ("flash_error"), or the set fails the boot checks
            ("invalid"); nothing was saved.
        NodeTimeout
            No answer in time.
        """
        return self._store("save", timeout)

    def param_erase(self, timeout: float | None = None) -> Stored:
        """Erase both saved copies (ParamErase): the next boot uses the
        compiled-in defaults; the parameters in force do not change.  As
        ``sparky-dyn can param erase``; raises as :meth:`param_save`."""
        return self._store("erase", timeout)

    # -- telemetry ----------------------------------------------------------------
    def telemetry(self, timeout: float | None = None,
                  count: int | None = None) -> Iterator[Telemetry]:
        """Telemetry groups as they arrive (the six frames of one TlmSeq,
        TelemetryStatus last), until `count` groups or no frame for
        `timeout` seconds (default: the Node's timeout)."""
        ids = {frame_id(self.node_id, m): m for m in _TELEMETRY}
        wait = self.timeout if timeout is None else timeout
        group: Telemetry | None = None
        done = 0
        while count is None or done < count:
            m = self.bus.recv(timeout=wait)
            if m is None:
                return
            name = ids.get(m.arbitration_id)
            if name is None or m.is_extended_id or m.dlc != 8:
                continue
            values, invalid, saturated = decode_telemetry(name, bytes(m.data))
            if name == "TelemetryTorque":
                group = Telemetry(seq=int(values["TlmSeq"]))
            if group is None:
                continue  # joined mid-group
            group.values.update(values)
            group.invalid |= invalid
            group.saturated |= saturated
            if name == "TelemetryStatus":
                if int(values["TlmSeq"]) == group.seq:
                    group.forward_flags = int(values["ForwardFlags"])
                    group.eval_flags = int(values["EvalFlags"])
                    yield group
                    done += 1
                group = None


class SimulatedNode:
    """The firmware's core as a node on a python-can bus, on a fake clock.

    Parameters
    ----------
    bus : can.BusABC
        The node's own end of the bus (e.g. a second
        ``can.Bus(interface="virtual", channel=...)`` on the host's channel).
    node_id : int
        1..63.
    tick_hz : int
        The control rate; each tick advances the node's clock by 1/tick_hz.
    build_id : int
        Reported in Version.
    store : bool
        Give the node a parameter store (two flash sectors in memory), as
        sparky-fw has with --param-file: then ParamSave / ParamErase work
        (else they are refused, no_store), and boot loads the newest valid
        saved copy and reports it (ParamStoreReply, Op boot).
    flash : bytes, optional
        The store's flash to boot from (:attr:`flash` of another node: its
        saved copies survive the "reboot"); default erased.  Needs store.

    Notes
    -----
    The clock advances only by ticks: one tick runs whenever frames arrive
    (in a background thread, started by ``with`` or :meth:`start`), and
    :meth:`advance` runs as many ticks as a span of the node's time needs,
    at once (the watchdog, the heartbeat and telemetry periods are on this
    clock, not on the wall clock).  The first tick (BOOT, Version) runs at
    construction.
    """

    def __init__(self, bus: can.BusABC, node_id: int = 1, tick_hz: int = 1000, *,
                 build_id: int = 0, store: bool = False, flash: bytes | None = None) -> None:
        self.core = _core.SimCore(node_id, tick_hz, build_id, store, flash)
        self.bus, self.node_id, self.tick_hz = bus, node_id, tick_hz
        self.dt_us = 1_000_000 // tick_hz
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.tick()

    @property
    def state(self) -> str:
        """The core's state by name."""
        return STATES[self.core.state]

    @property
    def torque(self) -> float:
        """The torque the core gave the motor in its last tick (N*m)."""
        return float(self.core.torque_Nm)

    @property
    def flash(self) -> bytes | None:
        """The store's flash (both sectors), to boot another node from; None without a store."""
        with self._lock:
            return self.core.flash

    def fail_flash(self, fail: bool = True) -> None:
        """Make every erase, program and read of the store's flash fail (or work again)."""
        with self._lock:
            self.core.set_flash_fail(fail)

    @property
    def rejects(self) -> dict[str, int]:
        """The core's rejected frames by class (its own counters)."""
        return dict(zip(REJECT_CLASSES, self.core.rejects))

    def _push(self, m: can.Message) -> None:
        flags = (_core.FW_FRAME_EXT if m.is_extended_id else 0) | (
            _core.FW_FRAME_RTR if m.is_remote_frame else 0)
        self.core.push(m.arbitration_id, bytes(m.data), flags, m.dlc)

    def _tick_locked(self) -> None:
        while (m := self.bus.recv(timeout=0)) is not None:
            self._push(m)
        for fid, data, _flags in self.core.tick(self.dt_us):
            self.bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=False))

    def tick(self, n: int = 1) -> None:
        """Take the frames waiting on the bus, run n ticks, send what the core sent."""
        with self._lock:
            for _ in range(n):
                self._tick_locked()

    def advance(self, seconds: float) -> None:
        """Run the ticks of `seconds` of the node's time."""
        self.tick(max(0, round(seconds * self.tick_hz)))

    def _run(self) -> None:
        # A frame is taken and ticked under one hold of the lock, so that one
        # the thread received is handled before a tick() of the caller's.
        while not self._stop.is_set():
            with self._lock:
                m = self.bus.recv(timeout=0.005)
                if m is not None:
                    self._push(m)
                    self._tick_locked()
            time.sleep(0)

    def start(self) -> SimulatedNode:
        """Answer frames in a background thread (one tick per arrival)."""
        if self._thread is None:
            self._stop.clear()
            self._thread = threading.Thread(target=self._run, daemon=True)
            self._thread.start()
        return self

    def stop(self) -> None:
        """Stop the background thread."""
        if self._thread is not None:
            self._stop.set()
            self._thread.join()
            self._thread = None

    def __enter__(self) -> SimulatedNode:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()
