"""Broadcasting: shapes, and every element as its scalar call."""

from __future__ import annotations

import threading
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
