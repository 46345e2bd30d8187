#!/usr/bin/env python3
"""python_bench.py - the sparky Python package against the alternatives.

In one process, interleaved (the order rotating each round), medians of
--repeat rounds:
  1. sparky.forward over a theta x torque grid (default 1000 x 1000 = 1e6
     points, phi fixed, push, forward);
  2. the same outputs (a, the eight forces, x_p, h_L, every margin, the
     flags) written in numpy as a user would: the closed form of
     docs/model.md section 4, vectorised, with the constraints of section 5
     (its answers are checked against sparky.forward before timing);
  3. `sparky-dyn sweep --all-columns --format npy` on the same grid, as a
     subprocess, numpy.load of its file included (what a user of the CLI
     does to get the same array);
  4. the overhead per call on a scalar: sparky.forward(1.3, 0.1, 8.0)
     beside a plain Python function of three arguments;
  5. the memory floor: the bytes of sparky.forward's result written once
     into a fresh array and into one allocated once, which bounds the ratio
     to numpy of anything that returns such an array.
Each is timed in wall time and in CPU time (the calling thread's user +
system time, the child's for the CLI); the targets are judged in CPU time,
which leaves out the waits for a core on a shared machine.

Usage: python_bench.py --cli build/bin/sparky-dyn [--n 1000] [--repeat 5] [--markdown]
Prints the figures (with --markdown, the table for bench/RESULTS.md).
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
import timeit
from typing import Any, Callable

import numpy as np

import sparky


def numpy_forward(p: dict[str, float], theta: Any, phi: Any, T: Any) -> dict[str, Any]:
    """Forward dynamics, push mode, moving forward: docs/model.md's closed form."""
    s, k = 1.0, p["eq6_inertia"]
    st = np.sin(theta)
    sin_ok = st >= 1e-3
    st = np.maximum(st, 1e-3)
    K = 2 * p["m1"] + p["m2"]
    Mt = p["M"] + K
    S, C = p["l2"] * st, p["l2"] * np.cos(theta)
    n0 = -p["r2"] * np.sin(phi) * p["m2"] * p["g"]
    n1 = 1 + C / p["r1"]
    Q = C * K - k * p["r2"] * np.cos(phi) * p["m2"]
    smu = s * p["mu3"]
    D = S * Mt + smu * Q
    a = ((S / p["r1"] + smu * n1) * T + smu * (n0 - S * p["M"] * p["g"])) / D
    F_Wx = T / p["r1"] + 0 * a
    N_x = 2 * p["m1"] * a - F_Wx
    F_Lx = F_Wx - K * a
    F_Ly = (n0 + n1 * T - Q * a) / S
    N_y = p["m2"] * p["g"] + F_Ly
    F_Wy = N_y + 2 * p["m1"] * p["g"]
    F_Oy = p["M"] * p["g"] - F_Ly
    F_Ox = -smu * F_Oy
    h = p["l_L"]
    m_L = h * F_Lx + 0.5 * p["e_x"] * F_Ly - 0.5 * p["e_y"] * F_Ox
    x_p = np.where(np.abs(F_Oy) > 1e-30, m_L / np.where(F_Oy == 0, 1, F_Oy), 0.0)
    margins = {
        "margin_floor": F_Oy,
        "margin_contact": F_Lx,
        "margin_contact_dir": p["mu_L"] * F_Lx - np.abs(F_Ly),
        "margin_tip_front": 0.5 * p["e_x"] * F_Oy - m_L,
        "margin_tip_back": 0.5 * p["e_x"] * F_Oy + m_L,
        "margin_slip": p["mu_w"] * F_Wy - np.abs(F_Wx),
        "margin_torque": p["T_max"] - np.abs(T) + 0 * a,
        "margin_stick": 0 * a,
        "margin_geometry": np.sin(theta) - 1e-3 + 0 * a,
        "margin_wellposed": D / (S * Mt) - 1e-3 + 0 * a,
    }
    flags = np.zeros(a.shape, dtype=np.uint32)
    for bit, name in enumerate(("margin_floor", "margin_contact", "margin_contact_dir",
                                "margin_tip_front", "margin_tip_back", "margin_slip",
                                "margin_torque")):
        flags |= (margins[name] < 0).astype(np.uint32) << bit
    flags |= (~sin_ok).astype(np.uint32) << 8
    flags |= (margins["margin_wellposed"] < 0).astype(np.uint32) << 9
    out = {"a": a, "N_x": N_x, "N_y": N_y, "F_Wx": F_Wx, "F_Wy": F_Wy, "F_Lx": F_Lx,
           "F_Ly": F_Ly, "F_Ox": F_Ox, "F_Oy": F_Oy, "x_p": x_p, "h_L": h + 0 * a}
    out.update(margins)
    out["flag_bits"] = flags
    out["feasible"] = flags == 0
    return out


def check_numpy(p: dict[str, float], theta: Any, phi: Any, T: Any) -> str:
    """The numpy version's answers against sparky.forward: the largest
    difference relative to the force scale, and the flags that differ."""
    ref = sparky.forward(theta, phi, T, on_invalid="nan")
    phi = np.asarray(phi)
    got = numpy_forward(p, theta, phi, T)
    scale = float(np.max(np.abs(ref.F_Wy))) + 1.0
    worst = max(float(np.max(np.abs(got[f] - ref[f]))) for f in
                ("a", "N_x", "N_y", "F_Wx", "F_Wy", "F_Lx", "F_Ly", "F_Ox", "F_Oy"))
    if not worst <= 1e-9 * scale:
        sys.exit(f"python_bench: the numpy version differs from sparky.forward by {worst}")
    diff = int(np.count_nonzero(got["flag_bits"] != ref.flag_bits))
    if diff > ref.size // 1000:  # only margins within rounding of 0 may differ
        sys.exit(f"python_bench: the numpy version's flags differ at {diff} points")
    return f"max |difference| {worst / scale:.1e} of the force scale, flags differ at {diff}"


FLOOR_FRESH = "floor: a fresh float64 array of the result's bytes, filled (np.empty + fill)"
FLOOR_REUSED = "floor: the same bytes filled in an array allocated once"


def timed(fn: Callable[[], object]) -> tuple[float, float]:
    """(wall, CPU) seconds of one call.  CPU is this thread's user + system
    time (the kernel's zeroing of fresh pages included) plus, for a
    subprocess, the children's; on a shared machine it leaves out the
    periods spent waiting for a core, which wall time counts."""
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    w0, t0 = time.perf_counter(), time.thread_time()
    fn()
    t1, w1 = time.thread_time(), time.perf_counter()
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    child = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
    return w1 - w0, t1 - t0 + child


def rounds(contenders: dict[str, Callable[[], object]],
           repeat: int) -> dict[str, list[tuple[float, float]]]:
    """Each contender once per round, the order rotating each round."""
    times: dict[str, list[tuple[float, float]]] = {k: [] for k in contenders}
    names = list(contenders)
    for r in range(repeat):
        for name in names[r % len(names):] + names[:r % len(names)]:
            times[name].append(timed(contenders[name]))
    return times


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", required=True)
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    n = args.n
    p = sparky.Params().as_dict()
    with tempfile.TemporaryDirectory() as tmp:
        npy = os.path.join(tmp, "grid.npy")
        cmd = [args.cli, "sweep", "--vary", f"theta=0.2:1.4:{n}", "--vary", f"torque=-30:30:{n}",
               "--phi", "0.1", "--all-columns", "--format", "npy", "-o", npy, "-q"]

        def cli() -> Any:
            subprocess.run(cmd, check=True)
            return np.load(npy)

        ref = cli()
        # the CLI's grid values (its axes round as the CLI does)
        theta = np.ascontiguousarray(ref["theta"].reshape(n, n)[:, :1])
        torque = np.ascontiguousarray(ref["torque"].reshape(n, n)[:1, :])
        agreement = check_numpy(p, theta, 0.1, torque)
        ours = sparky.forward(theta, 0.1, torque, on_invalid="nan")
        for f in ours.dtype.names or ():
            if not np.array_equal(ours[f].reshape(-1), ref[f].astype(ours[f].dtype),
                                  equal_nan=True):
                sys.exit(f"python_bench: sparky.forward and sparky-dyn sweep differ in {f}")
        del ref, ours
        # scattered points: every point its own theta, phi and torque (no grid to exploit)
        rng = np.random.default_rng(1)
        st_ = rng.uniform(0.2, 1.4, n * n)
        sp_ = rng.uniform(-0.5, 0.5, n * n)
        sq_ = rng.uniform(-30.0, 30.0, n * n)
        check_numpy(p, st_, sp_, sq_)
        # the memory floor: the bytes of sparky.forward's result written once,
        # into a fresh array (as every call's result is) and into one reused
        result_bytes = n * n * sparky.forward(1.3, 0.1, 8.0).dtype.itemsize
        reused = np.empty(result_bytes // 8)
        th_full, tq_full = np.meshgrid(theta[:, 0], torque[0], indexing="ij")
        contenders = {
            "sparky.forward": lambda: sparky.forward(theta, 0.1, torque, on_invalid="nan"),
            "numpy closed form, broadcasting (theta (n,1), torque (1,n))":
                lambda: numpy_forward(p, theta, 0.1, torque),
            "numpy closed form on meshgrid arrays (n,n)":
                lambda: numpy_forward(p, th_full, 0.1, tq_full),
            "sparky-dyn sweep --format npy + numpy.load": cli,
            "scattered: sparky.forward": lambda: sparky.forward(st_, sp_, sq_, on_invalid="nan"),
            "scattered: numpy closed form": lambda: numpy_forward(p, st_, sp_, sq_),
            FLOOR_FRESH: lambda: np.empty(result_bytes // 8).fill(1.0),
            FLOOR_REUSED: lambda: reused.fill(1.0),
        }
        times = rounds(contenders, args.repeat)

    def plain(a: float, b: float, c: float) -> float:
        return a + b + c

    number = 20000
    calls = rounds({"sparky": lambda: timeit.timeit(lambda: sparky.forward(1.3, 0.1, 8.0),
                                                    number=number),
                    "plain": lambda: timeit.timeit(lambda: plain(1.3, 0.1, 8.0),
                                                   number=number)}, args.repeat)
    report(args, n, times, calls, number, agreement)


def median(xs: list[float]) -> float:
    return statistics.median(xs)


def report(args: argparse.Namespace, n: int, times: dict[str, list[tuple[float, float]]],
           calls: dict[str, list[tuple[float, float]]], number: int, agreement: str) -> None:
    points = n * n
    nbytes = points * sparky.forward(1.3, 0.1, 8.0).dtype.itemsize
    wall = {k: median([w for w, _ in v]) for k, v in times.items()}
    cpu = {k: median([c for _, c in v]) for k, v in times.items()}

    def base(k: str) -> str:
        return "scattered: sparky.forward" if k.startswith("scattered") else "sparky.forward"

    def per_round(k: str, ref: str, i: int) -> list[float]:
        return [a[i] / b[i] for a, b in zip(times[k], times[ref])]

    fastest_np = min((k for k in times if k.startswith("numpy")), key=lambda k: cpu[k])
    cli = "sparky-dyn sweep --format npy + numpy.load"
    r_np = per_round(fastest_np, "sparky.forward", 1)
    r_cli = per_round("sparky.forward", cli, 1)
    r_np_wall = per_round(fastest_np, "sparky.forward", 0)
    r_cli_wall = per_round("sparky.forward", cli, 0)
    # the best ratio to numpy that any sparky.forward returning a fresh
    # record array could reach, were computing its rows free: numpy's time
    # over the floor of writing their bytes once into fresh memory
    r_floor = per_round(fastest_np, FLOOR_FRESH, 1)
    r_above = per_round("sparky.forward", FLOOR_FRESH, 1)
    t_scalar = median([c for _, c in calls["sparky"]]) / number
    t_plain = median([c for _, c in calls["plain"]]) / number
    if args.markdown:
        print(f"`bench/python_bench.py --n {n} --repeat {args.repeat}` ({points:,} points, "
              f"theta x torque, phi 0.1, push, forward; {args.repeat} rounds, the contenders "
              f"interleaved in each (order rotating), medians; CPU time is the calling "
              f"thread's user + system time (the kernel's zeroing of the result's fresh pages "
              f"included), plus the child's for the CLI; {platform.machine()}, "
              f"{os.cpu_count()} CPUs, Python {platform.python_version()}, numpy "
              f"{np.__version__}):\n")
        print("| contender | CPU (s) | wall (s) | CPU ns per point | CPU / sparky.forward "
              "(same points) |")
        print("|---|---:|---:|---:|---:|")
        for k in times:
            print(f"| {k} | {cpu[k]:.3f} | {wall[k]:.3f} | {cpu[k] / points * 1e9:.1f} | "
                  f"{cpu[k] / cpu[base(k)]:.2f} |")
        print(f"\nThe numpy version against sparky.forward: {agreement}.\n")
        ratio_np, ratio_cli = median(r_np), median(r_cli)
        print(f"Targets, in CPU time (medians of the per-round ratios, their range in "
              f"brackets; wall time beside): sparky.forward at least 10 times faster than the "
              f"fastest numpy version on the grid ({fastest_np}): "
              f"{'met' if ratio_np >= 10 else '**not met**'}, {ratio_np:.2f} times "
              f"({min(r_np):.2f}..{max(r_np):.2f}; wall {median(r_np_wall):.2f}); within 1.5 "
              f"times of sweep --format npy: {'met' if ratio_cli <= 1.5 else '**not met**'}, "
              f"sparky.forward takes {ratio_cli:.2f} of its time ({min(r_cli):.2f}.."
              f"{max(r_cli):.2f}; wall {median(r_cli_wall):.2f}).\n")
        print(f"The floor: writing the result's {cpu[FLOOR_FRESH] / points * 1e9:.1f} ns per "
              f"point into fresh memory (its {nbytes // 10**6} MB at "
              f"{nbytes / cpu[FLOOR_FRESH] / 1e9:.1f} GB/s, the kernel's zeroing of the new "
              f"pages included; {nbytes / cpu[FLOOR_REUSED] / 1e9:.1f} GB/s into memory "
              f"already mapped) bounds the ratio to numpy at {median(r_floor):.2f} "
              f"({min(r_floor):.2f}..{max(r_floor):.2f}) even if the rows cost nothing to "
              f"compute; sparky.forward takes {median(r_above):.2f} times the floor.\n")
        print("| per call, scalar inputs (CPU time, median of the rounds) | time (us) | "
              "/ plain call |")
        print("|---|---:|---:|")
        print(f"| sparky.forward(1.3, 0.1, 8.0) | {t_scalar * 1e6:.2f} | "
              f"{t_scalar / t_plain:.0f} |")
        print(f"| plain Python function of three arguments | {t_plain * 1e6:.3f} | 1 |")
    else:
        for k in times:
            print(f"{k}: CPU {cpu[k]:.3f} s, wall {wall[k]:.3f} s ({cpu[k] / points * 1e9:.1f} "
                  f"CPU ns/point, {cpu[k] / cpu[base(k)]:.2f} x sparky.forward)")
        print(f"numpy vs sparky.forward: {agreement}")
        print(f"floor (fresh memory) bounds the ratio to numpy at "
              f"{median(r_floor):.2f}; sparky.forward takes {median(r_above):.2f} x the floor")
        print(f"per call: sparky.forward {t_scalar * 1e6:.2f} us, plain function "
              f"{t_plain * 1e6:.3f} us")


if __name__ == "__main__":
    main()
