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

Usage: sim_model.py --params FILE --theta RAD --phi RAD --torque NM
         --x0 M --v0 MPS --duration S --dt-out S --rtol R --atol A --out CSV
Writes CSV t,x,v,a at t = 0, dt, 2 dt, ... and prints one line of JSON on
stdout: {"solve_s": seconds spent in solve_ivp, "events": [[t, kind]],
"nfev": right-hand-side calls}.
"""
import argparse
import json
import math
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


def simulate(model, x0, v0, duration, dt_out, rtol, atol):
    t_out = np.arange(0.0, duration + 0.5 * dt_out, dt_out)
    t_out = t_out[t_out <= duration * (1 + 1e-12)]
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
        later = ~first
        y2 = sol2.sol(t_out[later])
        xs[later], vs[later], acc[later] = y2[0], y2[1], 0.0
    solve_s = time.perf_counter() - t0
    return t_out, xs, vs, acc, events, solve_s, nfev


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    for name in ("theta", "phi", "torque", "x0", "v0", "duration", "dt-out", "rtol", "atol"):
        ap.add_argument("--" + name, type=float, required=True)
    ap.add_argument("--params", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    model = Model(load_params(a.params), a.theta, a.phi, a.torque)
    t, x, v, acc, events, solve_s, nfev = simulate(model, a.x0, a.v0, a.duration, a.dt_out,
                                                   a.rtol, a.atol)
    with open(a.out, "w") as f:
        f.write("t,x,v,a\n")
        for row in zip(t, x, v, acc):
            f.write("%.17g,%.17g,%.17g,%.17g\n" % row)
    print(json.dumps({"solve_s": solve_s, "events": events, "nfev": nfev}))


if __name__ == "__main__":
    main()
