#!/usr/bin/env python3
"""sim_model.py - the Sparky model as a user would write it for scipy.

The comparison for `sparky-dyn simulate` (bench/sim_bench.py): the same
planar model, written from the equations (docs/model.md; Eq. 13 with the
library's conventions), calling nothing of this project's, integrated with
scipy.integrate.solve_ivp (RK45, the default) with a terminal event where
the velocity reaches zero.  At that event Coulomb friction would change
direction; the object then stays at rest while the static friction needed
stays within mu3 F_Oy (it checks this and fails otherwise), so the rest of
the run is integrated with a = 0, as a second solve_ivp call.

With --profile FILE (a CSV t,torque,theta,phi as `sparky-dyn simulate
--profile` reads it, linear interpolation, held outside the knots) the inputs
vary in time: the right-hand side interpolates them and evaluates Eq. 13 on
every call, and the run is a sequence of solve_ivp calls: moving until v
reaches 0 (a stop; if the inputs then drive it the other way, a reverse), at
rest until the static friction needed exceeds mu3 F_Oy (a start, in the
direction the acceleration then has).  The stick condition has the same
tolerance as sparky-dyn's (1e-9 of the total weight).

Usage: sim_model.py --params FILE (--theta RAD --phi RAD --torque NM | --profile CSV)
         --x0 M --v0 MPS --duration S --dt-out S --rtol R --atol A --out CSV
         [--method RK45|DOP853|...]
Writes CSV t,x,v,a at t = 0, dt, 2 dt, ... and prints one line of JSON on
stdout: {"solve_s": seconds spent in solve_ivp, "events": [[t, kind]],
"nfev": right-hand-side calls, "steps": integrator steps}.
"""
import argparse
import json
import math
import os
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

KEYS = ("m1", "m2", "M", "r1", "r2", "l2", "mu3", "g", "e_x", "e_y", "l_L", "mu_w", "mu_L",
        "T_max", "eq6_inertia")


def load_params(path):
    p = {}
    with open(path) as f:
        for n, line in enumerate(f, 1):
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            key, sep, value = line.partition("=")
            key = key.strip()
            if not sep or key not in KEYS or key in p:
                sys.exit(f"{path}:{n}: bad or repeated key '{key}'")
            p[key] = float(value)
    missing = [k for k in KEYS if k not in p]
    if missing:
        sys.exit(f"{path}: missing keys {missing}")
    return p


class Model:
    """Eq. 13 and the rest condition, for fixed theta, phi, torque."""

    def __init__(self, p, theta, phi, torque):
        st, ct = math.sin(theta), math.cos(theta)
        sphi, cphi = math.sin(phi), math.cos(phi)
        self.K = 2.0 * p["m1"] + p["m2"]
        self.Mt = p["M"] + self.K
        self.S, self.C = p["l2"] * st, p["l2"] * ct
        self.n0 = -p["r2"] * sphi * p["m2"] * p["g"]
        self.n1 = 1.0 + self.C / p["r1"]
        self.Q = self.C * self.K - p["eq6_inertia"] * p["r2"] * cphi * p["m2"]
        self.FG = p["M"] * p["g"]
        self.p, self.T = p, torque

    def accel(self, s):
        """Acceleration moving in direction s = +1 / -1 (Coulomb friction -s mu3 F_Oy)."""
        smu = s * self.p["mu3"]
        D = self.S * self.Mt + smu * self.Q
        return (smu * (self.n0 - self.S * self.FG) +
                (self.S / self.p["r1"] + smu * self.n1) * self.T) / D

    def holds_at_rest(self):
        """a = 0: F_Lx = T/r1, F_Ly from Eq. 12, F_Oy from Eq. 8, F_Ox = -F_Lx (Eq. 7)."""
        F_Lx = self.T / self.p["r1"]
        F_Ly = (self.n0 + self.n1 * self.T) / self.S
        F_Oy = self.FG - F_Ly
        return abs(F_Lx) <= self.p["mu3"] * F_Oy


def sample_times(duration, dt_out):
    t_out = np.arange(0.0, duration + 0.5 * dt_out, dt_out)
    return t_out[t_out <= duration * (1 + 1e-12)]


def load_profile(path):
    """CSV t,torque,theta,phi (header names the columns) -> dict of arrays."""
    with open(path) as f:
        rows = [line.strip() for line in f if line.strip() and not line.startswith("#")]
    head = [h.strip() for h in rows[0].split(",")]
    if sorted(head) != ["phi", "t", "theta", "torque"]:
        sys.exit(f"{path}: header must name t,torque,theta,phi")
    cols = {h: [] for h in head}
    for n, line in enumerate(rows[1:], 2):
        vals = line.split(",")
        if len(vals) != 4:
            sys.exit(f"{path}:{n}: 4 fields expected")
        for h, v in zip(head, vals):
            cols[h].append(float(v))
    prof = {h: np.array(v) for h, v in cols.items()}
    if len(prof["t"]) < 1 or np.any(np.diff(prof["t"]) <= 0):
        sys.exit(f"{path}: t must be strictly increasing")
    return prof


def eq13(p, theta, phi, T, s):
    """Acceleration moving in direction s (Eq. 13, Coulomb friction -s mu3 F_Oy)."""
    K = 2.0 * p["m1"] + p["m2"]
    S, C = p["l2"] * math.sin(theta), p["l2"] * math.cos(theta)
    n0 = -p["r2"] * math.sin(phi) * p["m2"] * p["g"]
    n1 = 1.0 + C / p["r1"]
    Q = C * K - p["eq6_inertia"] * p["r2"] * math.cos(phi) * p["m2"]
    smu = s * p["mu3"]
    D = S * (p["M"] + K) + smu * Q
    return (smu * (n0 - S * p["M"] * p["g"]) + (S / p["r1"] + smu * n1) * T) / D


def stick_margin(p, theta, phi, T):
    """At rest (a = 0): mu3 F_Oy - |F_Ox| with F_Ox = -F_Lx (Eq. 7), F_Lx = T/r1."""
    S, C = p["l2"] * math.sin(theta), p["l2"] * math.cos(theta)
    n0 = -p["r2"] * math.sin(phi) * p["m2"] * p["g"]
    n1 = 1.0 + C / p["r1"]
    F_Ly = (n0 + n1 * T) / S
    return p["mu3"] * (p["M"] * p["g"] - F_Ly) - abs(T / p["r1"])


def simulate_profile(p, prof, x0, v0, duration, dt_out, rtol, atol, method="RK45"):
    """Piecewise solve_ivp over moving and resting phases (see the docstring)."""
    tk, Tk, thk, phk = prof["t"], prof["torque"], prof["theta"], prof["phi"]
    tol = 1e-9 * (p["M"] + 2.0 * p["m1"] + p["m2"]) * p["g"]

    def inputs(t):
        return np.interp(t, tk, Tk), np.interp(t, tk, thk), np.interp(t, tk, phk)

    def decide(t):
        T, th, ph = inputs(t)
        if eq13(p, th, ph, T, 1.0) > 0.0:
            return 1.0
        if eq13(p, th, ph, T, -1.0) < 0.0:
            return -1.0
        return 0.0

    t, y = 0.0, [x0, v0]
    s = math.copysign(1.0, v0) if v0 != 0.0 else decide(0.0)
    segs, events, nfev, steps = [], [], 0, 0
    t0 = time.perf_counter()
    while t < duration and len(events) < 10000:
        if s != 0.0:
            def rhs(tt, yy, s=s):
                T, th, ph = inputs(tt)
                return (yy[1], eq13(p, th, ph, T, s))

            def ev(tt, yy, s=s):
                return yy[1] * s
            ev.direction = -1.0
        else:
            def rhs(tt, yy):
                return (0.0, 0.0)

            def ev(tt, yy):
                T, th, ph = inputs(tt)
                return stick_margin(p, th, ph, T) + tol
            ev.direction = -1.0
        ev.terminal = True
        sol = solve_ivp(rhs, (t, duration), y, method=method, rtol=rtol, atol=atol, events=ev,
                        dense_output=True)
        if sol.status < 0:
            sys.exit(f"solve_ivp failed: {sol.message}")
        nfev += sol.nfev
        steps += len(sol.t) - 1
        segs.append((t, sol.t[-1], sol.sol, s))
        if sol.status != 1:
            break
        t = float(sol.t_events[0][0])
        y = [float(sol.y_events[0][0][0]), 0.0 if s != 0.0 else float(sol.y_events[0][0][1])]
        new = decide(t)
        kind = "start" if s == 0.0 else ("stop" if new == 0.0 else "reverse")
        events.append([t, kind])
        s = new
    solve_s = time.perf_counter() - t0
    t_out = sample_times(duration, dt_out)
    xs, vs, acc = np.empty_like(t_out), np.empty_like(t_out), np.empty_like(t_out)
    for i, tt in enumerate(t_out):
        seg = next((g for g in segs if g[0] <= tt <= g[1]), segs[-1])
        yy = seg[2](tt)
        T, th, ph = inputs(tt)
        xs[i], vs[i] = yy[0], yy[1]
        acc[i] = eq13(p, th, ph, T, seg[3]) if seg[3] != 0.0 else 0.0
    return t_out, xs, vs, acc, events, solve_s, nfev, steps


def simulate(model, x0, v0, duration, dt_out, rtol, atol):
    t_out = sample_times(duration, dt_out)
    s = 1.0 if v0 > 0 else -1.0
    nfev = 0

    def rhs(t, y):
        return (y[1], model.accel(s))

    def stop(t, y):
        return y[1]

    stop.terminal = True
    stop.direction = -s
    events = []
    t0 = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, duration), (x0, v0), rtol=rtol, atol=atol, events=stop,
                    dense_output=True)
    nfev += sol.nfev
    steps = len(sol.t) - 1
    if sol.status < 0:
        sys.exit(f"solve_ivp failed: {sol.message}")
    t_end = sol.t[-1]
    xs = np.empty_like(t_out)
    vs = np.empty_like(t_out)
    acc = np.empty_like(t_out)
    first = t_out <= t_end
    y = sol.sol(t_out[first])
    xs[first], vs[first], acc[first] = y[0], y[1], model.accel(s)
    if sol.status == 1:  # stopped: the rest of the run at rest
        events.append([float(sol.t_events[0][0]), "stop"])
        if not model.holds_at_rest():
            sys.exit("static friction cannot hold the object: this scenario is not supported")
        x_stop = float(sol.y_events[0][0][0])

        def rest(t, y):
            return (0.0, 0.0)

        sol2 = solve_ivp(rest, (t_end, duration), (x_stop, 0.0), rtol=rtol, atol=atol,
                         dense_output=True)
        nfev += sol2.nfev
        steps += len(sol2.t) - 1
        later = ~first
        y2 = sol2.sol(t_out[later])
        xs[later], vs[later], acc[later] = y2[0], y2[1], 0.0
    solve_s = time.perf_counter() - t0
    return t_out, xs, vs, acc, events, solve_s, nfev, steps


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    for name in ("theta", "phi", "torque"):
        ap.add_argument("--" + name, type=float)
    for name in ("x0", "v0", "duration", "dt-out", "rtol", "atol"):
        ap.add_argument("--" + name, type=float, required=True)
    ap.add_argument("--params", required=True)
    ap.add_argument("--profile")
    ap.add_argument("--method", default="RK45")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    p = load_params(a.params)
    if a.profile is not None:
        if a.theta is not None or a.phi is not None or a.torque is not None:
            sys.exit("--profile excludes --theta --phi --torque")
        res = simulate_profile(p, load_profile(a.profile), a.x0, a.v0, a.duration, a.dt_out,
                               a.rtol, a.atol, a.method)
    else:
        if a.theta is None or a.phi is None or a.torque is None:
            sys.exit("--theta --phi --torque (or --profile) are required")
        model = Model(p, a.theta, a.phi, a.torque)
        res = simulate(model, a.x0, a.v0, a.duration, a.dt_out, a.rtol, a.atol)
    t, x, v, acc, events, solve_s, nfev, steps = res
    tmp = a.out + ".tmp"
    with open(tmp, "w") as f:
        f.write("t,x,v,a\n")
        for row in zip(t, x, v, acc):
            f.write("%.17g,%.17g,%.17g,%.17g\n" % row)
    os.replace(tmp, a.out)
    print(json.dumps({"solve_s": solve_s, "events": events, "nfev": nfev, "steps": steps}))


if __name__ == "__main__":
    main()
