"""Broadcasting: shapes, and every element as its scalar call."""

from __future__ import annotations

import threading
from typing import Any
import time

import numpy as np
import pytest

import sparky


def test_scalar_is_0d() -> None:
    s = sparky.forward(1.3, 0.1, 8.0)
    assert s.shape == () and isinstance(s, np.recarray)
    assert round(float(s.a), 3) == 0.862


@pytest.mark.parametrize("shapes,expect", [
    (((3, 1), (1, 4), ()), (3, 4)),
    (((5,), (), (5,)), (5,)),
    (((2, 1, 1), (1, 3, 1), (1, 1, 4)), (2, 3, 4)),
    (((0,), (), ()), (0,)),
    (((4, 1), (2,), (1,)), (4, 2)),
])
def test_shapes(shapes: tuple[tuple[int, ...], ...], expect: tuple[int, ...]) -> None:
    rng = np.random.default_rng(1)
    th = rng.uniform(0.3, 1.5, shapes[0])
    ph = rng.uniform(-0.4, 0.4, shapes[1])
    tq = rng.uniform(-20, 20, shapes[2])
    s = sparky.forward(th, ph, tq)
    assert s.shape == expect
    b = np.broadcast_arrays(th, ph, tq)
    for idx in np.ndindex(*expect):
        one = sparky.forward(float(b[0][idx]), float(b[1][idx]), float(b[2][idx]))
        assert s[idx].tobytes() == one.tobytes()
    assert sparky.envelope(th, ph).shape == np.broadcast_shapes(shapes[0], shapes[1])
    assert sparky.inverse(th, ph, 0.2 * np.ones(shapes[2])).shape == expect


def test_lists_and_non_contiguous_inputs() -> None:
    th = np.linspace(0.3, 1.5, 20)[::3]
    a = sparky.forward(th, [0.1] * 7, 8)
    b = sparky.forward(np.ascontiguousarray(th), 0.1, 8.0)
    assert a.tobytes() == b.tobytes()
    # a grid in Fortran order, and theta varying fastest (no shared linearisations)
    T, Q = np.meshgrid(np.linspace(0.3, 1.5, 30), np.linspace(-20, 20, 40))
    f = sparky.forward(np.asfortranarray(T), 0.1, np.asfortranarray(Q))
    c = sparky.forward(T.copy(), 0.1, Q.copy())
    assert f.tobytes() == c.tobytes()


def test_threads_agree() -> None:
    """The GIL is released during the loop; concurrent calls are independent."""
    tq = np.linspace(-30, 30, 200_000)
    ref = sparky.forward(1.2, 0.1, tq)
    results: list[np.recarray] = []

    def work() -> None:
        results.append(sparky.forward(1.2, 0.1, tq))

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == 4 and all(r.tobytes() == ref.tobytes() for r in results)


def test_float32_fields() -> None:
    s = sparky.forward([1.3, 1.2], 0.1, 8.0, dtype=np.float32)
    for name in s.dtype.names or ():
        kind = s.dtype[name]
        assert kind in (np.float32, np.uint32, np.bool_), name
    assert sparky.envelope(1.3, 0.1, dtype="float32").a_best.dtype == np.float32


def test_gil_is_released_during_the_loop() -> None:
    """Another Python thread keeps running while a large call computes."""
    th = np.linspace(0.2, 1.4, 1_000_000)  # every point its own linearisation: a long loop
    stamps: list[float] = []
    stop = threading.Event()

    def ticker() -> None:
        while not stop.is_set():
            stamps.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=ticker)
    t.start()
    time.sleep(0.02)
    t0 = time.perf_counter()
    sparky.forward(th, 0.1, 8.0)
    t1 = time.perf_counter()
    stop.set()
    t.join()
    during = [x for x in stamps if t0 <= x <= t1]
    gaps = np.diff([t0, *during, t1])
    assert t1 - t0 > 0.05
    # held through the loop, the ticker would stop for all of it
    assert float(gaps.max()) < 0.5 * (t1 - t0), (float(gaps.max()), t1 - t0, len(during))


Three = tuple[Any, Any, Any]


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_python_numbers_are_their_arrays(dtype: type) -> None:
    """Python floats and ints take a path of their own (no arrays): the same bytes."""
    cases: list[Three] = [(1.3, 0.1, 8.0), (1, 0, 8), (np.float64(1.3), 0.1, -3),
                          (1.3, 0.1, 999_999), (1.3, True, 8.0), (1.3, 0.1, np.float32(8.5))]
    for t, p, x in cases:
        one = sparky.forward(t, p, x, dtype=dtype)
        arrays = sparky.forward(np.asarray(t), np.asarray(p), np.asarray(x), dtype=dtype)
        assert one.shape == () and isinstance(one, np.recarray)
        assert one.tobytes() == arrays.tobytes(), (t, p, x)
        at, ap = np.asarray(t), np.asarray(p)
        for fn in (sparky.envelope, sparky.torque_range, sparky.push_pull):
            assert fn(t, p, dtype=dtype).tobytes() == fn(at, ap, dtype=dtype).tobytes()
        assert (sparky.inverse(t, p, 0.3, dtype=dtype).tobytes()
                == sparky.inverse(at, ap, np.asarray(0.3), dtype=dtype).tobytes())
    bad_cases: list[Three] = [(1.3, 0.1, 2**24 + 1), (1.3, 0.1, 2**70), (float("nan"), 0.1, 8.0)]
    for t, p, x in bad_cases:
        with pytest.raises((ValueError, TypeError)) as one_error:
            sparky.forward(t, p, x, dtype=dtype)
        with pytest.raises((ValueError, TypeError)) as array_error:
            sparky.forward(np.asarray(t), np.asarray(p), np.asarray(x), dtype=dtype)
        assert one_error.type is array_error.type
        assert str(one_error.value) == str(array_error.value)


def test_strides_of_every_kind() -> None:
    """Reversed, strided and 0-d inputs, and a grid along either axis, as contiguous copies."""
    th = np.linspace(0.3, 1.5, 24)
    tq = np.linspace(-20, 20, 30)
    cases: list[Three] = [
        (th[::-1], 0.1, tq[:24]), (th[::2], np.asarray(0.1), tq[::2][:12]),
        (th[:, None], 0.1, tq[None, :]), (th[None, :], 0.1, tq[:, None]),
        (th[:, None, None], np.array([0.0, 0.2])[None, :, None], tq[None, None, ::3])]
    for t, p, q in cases:
        got = sparky.forward(t, p, q)
        bt, bp, bq = (np.ascontiguousarray(x) for x in np.broadcast_arrays(t, p, q))
        assert got.tobytes() == sparky.forward(bt, bp, bq).tobytes()
        assert got.flags.c_contiguous
        inv = sparky.inverse(t, p, 0.01 * np.asarray(q))
        assert inv.tobytes() == sparky.inverse(bt, bp, 0.01 * bq).tobytes()
