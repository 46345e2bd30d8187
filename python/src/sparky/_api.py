"""The library's functions over numpy arrays (see the package docstring)."""

from __future__ import annotations

from functools import lru_cache
from typing import Any, Callable, Literal, Mapping, Union

import numpy as np
import numpy.typing as npt

from . import _core
from ._params import Params

ArrayLike = npt.ArrayLike
DType = Union[type[np.float64], type[np.float32], np.dtype[Any], str]
Direction = Literal["forward", "backward", "rest"]
Mode = Literal["push", "lift-push", "lift-pull"]
OnInvalid = Literal["raise", "nan"]

DIRECTIONS: dict[str, int] = {"forward": 1, "backward": -1, "rest": 0}
MODES: dict[str, int] = {"push": 0, "lift-push": 1, "lift-pull": 2}
#: The strategies' names in push_pull's fields, indexed by mode.
STRATEGIES: tuple[str, ...] = ("push", "lift_push", "lift_pull")

#: Bits of flag_bits that mean a result has no physical meaning.
FLAGS_INVALID: int = _core.FLAGS_INVALID
FLAG_INPUT: int = _core.FLAG_INPUT
FLAG_INFEASIBLE: int = _core.FLAG_INFEASIBLE
#: Every flag bit by its library name ("floor", "contact", ..., "infeasible").
FLAGS: dict[str, int] = {
    str(_core.flag_name(1 << i)): 1 << i for i in range(_core.FLAG_COUNT)
}

_DEFAULT: list[Params] = []


def flag_names(bits: int) -> list[str]:
    """The library's names of the bits set in a flag_bits value, lowest first.

    Examples
    --------
    >>> import sparky
    >>> sparky.flag_names(0b101)
    ['floor', 'contact_dir']
    """
    bits = int(bits)
    return [name for name, bit in FLAGS.items() if bits & bit]


def _params(params: Params | Mapping[str, float] | None) -> Params:
    if params is None:
        if not _DEFAULT:
            _DEFAULT.append(Params())
        return _DEFAULT[0]
    if isinstance(params, Params):
        return params
    if isinstance(params, Mapping):
        return Params(params)
    raise TypeError("params must be a sparky.Params, a mapping of every key, or None")


def _single(dtype: DType) -> bool:
    if dtype is np.float64:  # the default, without numpy's dtype machinery
        return False
    dt = np.dtype(dtype)
    if dt == np.float64:
        return False
    if dt == np.float32:
        return True
    raise ValueError(f"dtype must be float64 (libsparky) or float32 (libsparky_f32), not {dt}")


def _choice(table: Mapping[str, int], value: object, what: str) -> int:
    if isinstance(value, str) and value in table:
        return table[value]
    if isinstance(value, str) and value.replace("_", "-") in table:
        return table[value.replace("_", "-")]
    raise ValueError(f"{what} must be one of {', '.join(table)}, not {value!r}")


@lru_cache(maxsize=None)
def _row_dtype(kind: int, single: bool) -> np.dtype[np.void]:
    fields, itemsize = _core.fields(kind, single)
    return _dtype_of(fields, itemsize, single)


def _dtype_of(fields: list[tuple[str, str, int]], itemsize: int, single: bool,
              prefix: list[tuple[str, Any, int]] | None = None,
              shift: int = 0) -> np.dtype[np.void]:
    real = np.float32 if single else np.float64
    kinds = {"f": real, "u": np.uint32, "i": np.int32, "b": np.bool_}
    spec = list(prefix or []) + [(n, kinds[k], off + shift) for n, k, off in fields]
    return np.dtype({"names": [s[0] for s in spec], "formats": [s[1] for s in spec],
                     "offsets": [s[2] for s in spec], "itemsize": itemsize})


@lru_cache(maxsize=None)
def _record(dt: np.dtype[np.void]) -> np.dtype[np.void]:
    """dt with np.record as its scalar type (what a record array holds)."""
    return np.dtype((np.record, dt))


@lru_cache(maxsize=None)
def _inverse_dtype(single: bool) -> np.dtype[np.void]:
    fields, _ = _core.fields(_core.KIND_STATE, single)
    t_off, s_off, itemsize = _core.inverse_layout(single)
    real = np.float32 if single else np.float64
    return _dtype_of(fields, itemsize, single, prefix=[("torque", real, t_off)], shift=s_off)


def _arrays(single: bool, named: Mapping[str, ArrayLike]) -> list[np.ndarray[Any, Any]]:
    """The named inputs as aligned arrays of the real type (no copy when they are)."""
    dt = np.float32 if single else np.float64
    arrays = []
    for name, value in named.items():
        a = np.asarray(value)
        if a.dtype.kind not in "biuf":
            raise TypeError(f"{name} must be real numbers, not {a.dtype}")
        a = a.astype(dt, copy=False)
        arrays.append(a if a.flags.aligned else a.copy())
    return arrays


def _shape(named: Mapping[str, ArrayLike], arrays: list[np.ndarray[Any, Any]]) -> tuple[int, ...]:
    """The broadcast shape of the inputs (no array of it is made)."""
    try:
        return np.broadcast_shapes(*(a.shape for a in arrays))
    except ValueError:
        shapes = ", ".join(f"{n} {np.shape(a)}" for n, a in zip(named, arrays))
        raise ValueError(f"the inputs do not broadcast together: {shapes}") from None


def _inputs(single: bool, **named: ArrayLike) -> tuple[tuple[int, ...], list[np.ndarray[Any, Any]]]:
    """The named inputs broadcast together, as flat contiguous arrays."""
    arrays = _arrays(single, named)
    shape = _shape(named, arrays)
    flat = [np.ascontiguousarray(np.broadcast_to(a, shape)).reshape(-1) for a in arrays]
    return shape, flat


def _fmt(x: float) -> str:
    return f"{x:.17g}" if x == x else "nan"


def _describe(bits: int) -> str:
    names = "|".join(flag_names(bits & FLAGS_INVALID))
    if bits & FLAG_INPUT:
        return (f"{names}: an input beyond the model's domain, |torque| and |accel| <= "
                f"{_core.VALUE_MAX:g}, |theta| and |phi| <= {_core.TRIG_MAX_RAD:g} rad")
    return names


def _where(shape: tuple[int, ...], k: int) -> str:
    return "" if shape == () else f" (at index {tuple(int(i) for i in np.unravel_index(k, shape))})"


def _fail(out: np.ndarray[Any, Any], mask: int, shape: tuple[int, ...],
          named: dict[str, ArrayLike], what: str) -> None:
    """Raise ValueError for the first point with a flag of mask: a bad input
    (FLAG_INPUT), or (on_invalid='raise') a point with no physical solution."""
    bits = np.asarray(out["flag_bits"]).reshape(-1)
    bad = np.flatnonzero(bits & mask)
    k = int(bad[0])
    index = np.unravel_index(k, shape) if shape else ()
    vals = " ".join(f"{n}={_fmt(float(np.broadcast_to(np.asarray(a), shape)[index]))}"
                    for n, a in named.items())
    count = "" if bad.size == 1 else f"; {bad.size} of {bits.size} points"
    hint = "" if bits[k] & FLAG_INPUT else " (on_invalid='nan' returns NaN there instead)"
    raise ValueError(f"{vals}{_where(shape, k)}: {what} ({_describe(int(bits[k]))}){count}{hint}")


def _finish(out: np.ndarray[Any, Any], shape: tuple[int, ...]) -> np.recarray[Any, Any]:
    return out.reshape(shape).view(np.recarray)


def _mask(on_invalid: str) -> int:
    """The flags that raise: bad inputs always; with 'raise', every point
    with no physical solution."""
    if on_invalid == "raise":
        return FLAGS_INVALID
    if on_invalid == "nan":
        return FLAG_INPUT
    raise ValueError(f"on_invalid must be 'raise' or 'nan', not {on_invalid!r}")


def _setup(params: Params | Mapping[str, float] | None, dtype: DType) -> tuple[bool, _core.Model]:
    """The precision and the checked model of a call."""
    if params is None and dtype is np.float64:  # the default, in a few steps
        if _DEFAULT:
            return False, _DEFAULT[0].model(False)
    single = _single(dtype)
    return single, _params(params).model(single)


_RECORDS: dict[tuple[int, bool], np.dtype[np.void]] = {}


def _rows(kind: int, single: bool) -> np.dtype[np.void]:
    """The record dtype of a kind's rows."""
    rec = _RECORDS.get((kind, single))
    if rec is None:
        row = _inverse_dtype(single) if kind == _core.KIND_INVERSE else _row_dtype(kind, single)
        rec = _RECORDS[(kind, single)] = _record(row)
    return rec


def _run(kind: int, single: bool, model: _core.Model, names: tuple[str, ...],
         values: tuple[ArrayLike, ...], d: int, m: int, on_invalid: str,
         what: str) -> np.recarray[Any, Any]:
    mask = _mask(on_invalid)
    rec = _rows(kind, single)
    # Python numbers: one point, computed in C with no array made but its row
    got = _core.point(kind, model, values, d, m, rec)
    if got is not None:
        out, flags = got
        shape: tuple[int, ...] = ()
    else:
        named = dict(zip(names, values))
        arrays = _arrays(single, named)
        shape = _shape(named, arrays)
        # the result itself, made as a record array of its final shape: the
        # C loop broadcasts the inputs and fills it (every byte, padding
        # included)
        out = np.ndarray.__new__(np.recarray, shape, rec)
        flags = _core.run(kind, model, tuple(arrays), d, m, out)
    if flags & mask:
        _fail(out, mask, shape, dict(zip(names, values)), what)
    return out


def forward(theta: ArrayLike, phi: ArrayLike, torque: ArrayLike,
            direction: Direction = "forward", mode: Mode = "push",
            params: Params | Mapping[str, float] | None = None, *,
            dtype: DType = np.float64, on_invalid: OnInvalid = "raise") -> np.recarray[Any, Any]:
    """Forward dynamics: the state that a motor torque gives.

    Solves the balances (sparky_forward) at every point of the broadcast of
    theta, phi and torque, through the library's batch path (one
    linearisation per theta, phi, evaluated at many torques with
    sparky_linear_evaluate_n), with the GIL released.

    Parameters
    ----------
    theta : array_like
        Link angle at the contact, from the vertical, rad.
    phi : array_like
        Torso lean, from the vertical, rad.
    torque : array_like
        Motor torque of both wheels together, N*m; > 0 drives forward.
    direction : {"forward", "backward", "rest"}
        Direction of the object's velocity (the sign of Coulomb friction);
        "rest": the box does not move, a = 0.
    mode : {"push", "lift-push", "lift-pull"}
        Contact strategy: side push, corner lift-push, corner lift-pull.
    params : Params or mapping, optional
        The parameter set (default: the default Sparky).
    dtype : np.float64 or np.float32
        float32 computes with libsparky_f32, as the microcontroller does
        (inputs rounded to float, results in float32 fields).
    on_invalid : {"raise", "nan"}
        At a point with no physical solution (flags geometry, ill_posed or
        numeric): raise ValueError, or, with "nan", NaN in its result fields
        (as ``sparky-dyn sweep --format npy``), flag_bits saying why.

    Returns
    -------
    numpy.recarray
        Shape of the broadcast inputs, the fields of ``sparky-dyn eval``'s
        state columns but the text column flags: a (m/s^2), N_x, N_y, F_Wx,
        F_Wy, F_Lx, F_Ly, F_Ox, F_Oy (N), x_p, h_L (m), flag_bits (uint32),
        feasible (bool: no flag set), margin_floor, margin_contact,
        margin_contact_dir (N), margin_tip_front, margin_tip_back (N*m),
        margin_slip (N), margin_torque (N*m), margin_stick (N),
        margin_geometry, margin_wellposed.  A violated constraint is a
        result: its bit in flag_bits, its margin < 0, feasible False.

    Raises
    ------
    ValueError
        An input that is NaN, infinite or beyond the model's domain (|torque|
        <= 1e6 N*m, |theta|, |phi| <= 4096 rad), whatever on_invalid says; a
        point with no physical solution unless on_invalid="nan"; an unknown
        direction, mode or dtype; parameters the library rejects; inputs that
        do not broadcast.  The message names the input values, their index
        and the library's flag names.

    Examples
    --------
    >>> import numpy as np, sparky
    >>> s = sparky.forward(1.3, 0.1, 8.0)
    >>> round(float(s.a), 3), bool(s.feasible)
    (0.862, True)
    >>> sparky.forward(1.3, 0.1, np.linspace(0, 30, 7)).shape
    (7,)
    """
    single, model = _setup(params, dtype)
    d = _choice(DIRECTIONS, direction, "direction")
    m = _choice(MODES, mode, "mode")
    return _run(_core.KIND_STATE, single, model, ("theta", "phi", "torque"), (theta, phi, torque),
                d, m, on_invalid, "no physical solution")


def inverse(theta: ArrayLike, phi: ArrayLike, accel: ArrayLike,
            direction: Direction = "forward", mode: Mode = "push",
            params: Params | Mapping[str, float] | None = None, *,
            dtype: DType = np.float64, on_invalid: OnInvalid = "raise") -> np.recarray[Any, Any]:
    """Inverse dynamics: the torque that gives an acceleration, and its state.

    sparky_inverse at every point of the broadcast inputs, then the forward
    solution at that torque (as ``sparky-dyn eval --accel`` and ``sweep
    --accel``).  Constraints are not applied: see flag_bits and feasible, or
    :func:`torque_range`.

    Parameters
    ----------
    theta, phi : array_like
        Link angle and torso lean, rad.
    accel : array_like
        Target acceleration of robot and object, m/s^2.
    direction : {"forward", "backward"}
        Direction of the object's velocity ("rest" is refused: the box does
        not move, so no torque sets its acceleration).
    mode, params, dtype, on_invalid
        As :func:`forward`.  No physical solution includes "no torque gives
        this acceleration" (ill_posed: the torque hardly moves the box).

    Returns
    -------
    numpy.recarray
        Field torque (N*m), then :func:`forward`'s fields at that torque.

    Raises
    ------
    ValueError
        As :func:`forward`, and for direction "rest".
    """
    single, model = _setup(params, dtype)
    d = _choice(DIRECTIONS, direction, "direction")
    if d == 0:
        raise ValueError("inverse with direction 'rest': the box does not move, so no torque "
                         "sets its acceleration (give forward or backward)")
    m = _choice(MODES, mode, "mode")
    return _run(_core.KIND_INVERSE, single, model, ("theta", "phi", "accel"), (theta, phi, accel),
                d, m, on_invalid, "no torque gives this acceleration")


def torque_range(theta: ArrayLike, phi: ArrayLike, direction: Direction = "forward",
                 mode: Mode = "push", params: Params | Mapping[str, float] | None = None, *,
                 dtype: DType = np.float64,
                 on_invalid: OnInvalid = "raise") -> np.recarray[Any, Any]:
    """The interval of torques that satisfy every constraint (sparky_torque_range).

    Parameters
    ----------
    theta, phi : array_like
        Link angle and torso lean, rad.
    direction, mode, params, dtype, on_invalid
        As :func:`forward`.

    Returns
    -------
    numpy.recarray
        Fields torque_lo, torque_hi (N*m, ends included; both 0 when empty),
        lo_bits, hi_bits (the flag bits of the constraints bounding each end),
        flag_bits (torque-independent flags, infeasible when empty) and
        feasible (bool: the interval is not empty).
    """
    single, model = _setup(params, dtype)
    d = _choice(DIRECTIONS, direction, "direction")
    m = _choice(MODES, mode, "mode")
    return _run(_core.KIND_RANGE, single, model, ("theta", "phi"), (theta, phi), d, m,
                on_invalid, "no physical solution")


def envelope(theta: ArrayLike, phi: ArrayLike, direction: Direction = "forward",
             mode: Mode = "push", params: Params | Mapping[str, float] | None = None, *,
             dtype: DType = np.float64, on_invalid: OnInvalid = "raise") -> np.recarray[Any, Any]:
    """The best feasible acceleration and its torque (sparky_envelope).

    Parameters
    ----------
    theta, phi : array_like
        Link angle and torso lean, rad.
    direction, mode, params, dtype, on_invalid
        As :func:`forward`.

    Returns
    -------
    numpy.recarray
        The columns of ``sparky-dyn envelope`` but the text ones: a_best
        (m/s^2: the largest a moving forward, the most negative backward;
        0 when infeasible), torque (N*m), feasible (bool), torque_lo,
        torque_hi (the feasible range), limit_bits (the constraints binding
        at the optimum) and flag_bits.
    """
    single, model = _setup(params, dtype)
    d = _choice(DIRECTIONS, direction, "direction")
    m = _choice(MODES, mode, "mode")
    return _run(_core.KIND_ENVELOPE, single, model, ("theta", "phi"), (theta, phi), d, m,
                on_invalid, "no physical solution")


def push_pull(theta: ArrayLike, phi: ArrayLike,
              params: Params | Mapping[str, float] | None = None, *,
              dtype: DType = np.float64, on_invalid: OnInvalid = "raise") -> np.recarray[Any, Any]:
    """Compare the strategies at each theta, phi (sparky_push_pull).

    Push and lift-push move the box forward, lift-pull backward; each at its
    envelope's torque.  ``sparky-dyn push-pull`` maximises this over a
    theta x phi grid: take the maximum of gain_* over your grid for its
    numbers.

    Parameters
    ----------
    theta, phi : array_like
        Link angle and torso lean, rad.
    params, dtype, on_invalid
        As :func:`forward`.

    Returns
    -------
    numpy.recarray
        For each strategy S in push, lift_push, lift_pull: gain_S (m/s^2,
        the best acceleration in its direction of travel, 0 when
        infeasible; may be negative: then it only brakes the box),
        feasible_S (bool), torque_S (N*m) and limit_bits_S; then
        winner_index (the feasible strategy of largest gain, 0 push, 1
        lift-push, 2 lift-pull, provided that gain is positive, as the CLI
        rules; else -1), least_bad_index (the library's winner: largest
        gain even when negative; -1 when none is feasible) and flag_bits
        (the invalid flags of the three evaluations).
    """
    single, model = _setup(params, dtype)
    return _run(_core.KIND_PUSH_PULL, single, model, ("theta", "phi"), (theta, phi), 0, 0,
                on_invalid, "no physical solution")


STATE_FIELDS: tuple[str, ...] = ("a", "N_x", "N_y", "F_Wx", "F_Wy", "F_Lx", "F_Ly", "F_Ox", "F_Oy",
                                  "x_p", "h_L")


def residuals(theta: ArrayLike, phi: ArrayLike, torque: ArrayLike, state: Any,
              direction: Direction = "forward",
              params: Params | Mapping[str, float] | None = None, *,
              dtype: DType = np.float64) -> np.recarray[Any, Any]:
    """Residuals of the nine balances for any state (sparky_residuals).

    A checker: it does not solve, so it takes any state, e.g. one of
    :func:`forward`'s results, or your own.

    Parameters
    ----------
    theta, phi, torque : array_like
        The input the state is for (rad, rad, N*m).
    state : record array or mapping
        Fields (keys) a (m/s^2), N_x, N_y, F_Wx, F_Wy, F_Lx, F_Ly, F_Ox,
        F_Oy (N), x_p and h_L (m: the centre of pressure and the contact
        height above G, for Eq. 9), each broadcasting with the inputs.
    direction : {"forward", "backward", "rest"}
        Selects the friction law (moving: Coulomb; rest: a = 0).
    params, dtype
        As :func:`forward`.

    Returns
    -------
    numpy.recarray
        eq1 .. eq9 (Eqs. 1-9 of the source, N or N*m), friction (N) and
        force_scale (N: the largest force involved, for relative tests).

    Raises
    ------
    ValueError
        A non-finite input or state value, or an angle beyond |x| <= 4096
        rad (the library's checker would return NaN there); a state without
        one of the fields.
    """
    single, model = _setup(params, dtype)
    d = _choice(DIRECTIONS, direction, "direction")
    try:
        comps = {f: state[f] for f in STATE_FIELDS}
    except (KeyError, ValueError, IndexError, TypeError):
        raise ValueError(f"state must have the fields {', '.join(STATE_FIELDS)}") from None
    names: dict[str, ArrayLike] = {"theta": theta, "phi": phi, "torque": torque, **comps}
    shape, flat = _inputs(single, **names)
    for name, a in zip(names, flat):
        angle = name in ("theta", "phi")
        bad = np.flatnonzero(~(np.abs(a) <= _core.TRIG_MAX_RAD) if angle else ~np.isfinite(a))
        if bad.size:
            k = int(bad[0])
            rule = f"finite, |{name}| <= {_core.TRIG_MAX_RAD:g} rad" if angle else "finite"
            raise ValueError(f"{name}={_fmt(float(a[k]))}{_where(shape, k)}: beyond the "
                             f"checker's domain ({rule})")
    st = np.ascontiguousarray(np.stack(flat[3:], axis=1))
    out = np.zeros(flat[0].size, dtype=_row_dtype(_core.KIND_RESIDUALS, single))
    _core.residuals(model, flat[0], flat[1], flat[2], st, d, out)
    return _finish(out, shape)
