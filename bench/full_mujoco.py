#!/usr/bin/env python3
"""full_mujoco.py - `sparky-dyn simulate --model full` against MuJoCo.

An equivalent MuJoCo model, written from docs/model.md section 10 and
calling nothing of this project's: a base on two slide joints (x, z) at the
axle, the torso on a hinge about y (its pitch), the wheels on a hinge about
y below it, so that a motor on the wheel hinge puts +T on the wheels and -T
on the torso; the hand a small sphere at L; the box on slide x, slide z and
a hinge about y.  Only three contact pairs exist: wheels-floor (mu_w),
hand-box (mu_L), box-floor (mu3), with elliptic cones, impratio 10,
noslip iterations, stiff solref and a 1e-4 s timestep (shared notes,
full-dynamics.md).  MuJoCo's contacts are soft where the full model is
rigid: the contacts penetrate (a few micrometres under these loads), sticking
contacts creep, and a mode change is a smooth transition over a few
milliseconds rather than an event; the comparison bounds the differences
(tests/full/check_full_mujoco.py) and does not tune them away.

This file is also the module that the test imports: the model (mjcf), the
scenarios, both runs (run_sparky, run_mujoco), MuJoCo's contact-state
detectors and the comparison (compare).

Usage: full_mujoco.py SPARKY_DYN
Prints, per scenario, the largest differences of the trajectories and the
time of every mode change in both (no bounds: the test has them).
"""
import argparse
import csv
import io
import math
import os
import subprocess
import sys
import tempfile
from dataclasses import dataclass

import mujoco
import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))


def load_params(path):
    p = {}
    with open(path) as f:
        for line in f:
            line = line.split("#", 1)[0].strip()
            if line:
                k, _, v = line.partition("=")
                p[k.strip()] = float(v)
    return p


# The contacts' time constant (critically damped) and impedance: as stiff as
# MuJoCo's guidance allows at the 1e-4 s step (a time constant of at least
# two steps), on each pair (a pair does not take a geom's defaults).
SOLREF_S = 0.0005


def mjcf(p, theta, phi, mu_w, timestep=1e-4, jw_scale=1.0):
    """The model at the source's configuration: the box against the hand.
    jw_scale multiplies the wheels' inertia (1: the full model's default)."""
    arm = theta - phi
    m1, m2, M, r1, r2, l2 = p["m1"], p["m2"], p["M"], p["r1"], p["r2"], p["l2"]
    ex, ey = p["e_x"], p["e_y"]
    Jw = 0.5 * m1 * r1 * r1 * jw_scale  # the full model's default, per wheel
    I2 = m2 * r2 * r2 / 3.0  # likewise
    rh = 0.005  # the hand's sphere
    # the hand in the torso's frame, moved back by its radius along world x
    hx = l2 * math.sin(arm) - rh * math.cos(phi)
    hz = l2 * math.cos(arm) - rh * math.sin(phi)
    xb = l2 * math.sin(theta) + 0.5 * ex
    SOFT = f'solref="{SOLREF_S} 1" solimp="0.99 0.999 0.0001"'
    return f"""
<mujoco>
  <compiler angle="radian"/>
  <option timestep="{timestep}" gravity="0 0 -{p['g']}" cone="elliptic" impratio="10"
          noslip_iterations="30" integrator="implicitfast"/>
  <default><geom contype="0" conaffinity="0"/></default>
  <worldbody>
    <geom name="floor" type="plane" size="50 2 0.1"/>
    <body name="base" pos="0 0 {r1}">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="1e-6" diaginertia="1e-9 1e-9 1e-9"/>
      <body name="torso" euler="0 {phi} 0">
        <joint name="phi" type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 {r2}" mass="{m2}" diaginertia="{I2} {I2} {I2}"/>
        <geom name="hand" type="sphere" size="{rh}" pos="{hx} 0 {hz}" mass="0"/>
        <body name="wheel">
          <joint name="wheel" type="hinge" axis="0 1 0"/>
          <inertial pos="0 0 0" mass="{2 * m1}" diaginertia="{2 * Jw} {2 * Jw} {2 * Jw}"/>
          <geom name="wheel" type="cylinder" size="{r1} 0.02" euler="1.5707963267948966 0 0" mass="0"/>
        </body>
      </body>
    </body>
    <body name="box" pos="{xb} 0 {0.5 * ey}">
      <joint name="xb" type="slide" axis="1 0 0"/>
      <joint name="zb" type="slide" axis="0 0 1"/>
      <joint name="beta" type="hinge" axis="0 1 0"/>
      <geom name="box" type="box" size="{0.5 * ex} 0.2 {0.5 * ey}" mass="{M}"/>
    </body>
  </worldbody>
  <contact>
    <pair geom1="wheel" geom2="floor" condim="3" {SOFT} friction="{mu_w} {mu_w}"/>
    <pair geom1="hand" geom2="box" condim="3" {SOFT} friction="{p['mu_L']} {p['mu_L']}"/>
    <pair geom1="box" geom2="floor" condim="3" {SOFT} friction="{p['mu3']} {p['mu3']}"/>
  </contact>
  <actuator><motor joint="wheel" gear="1" ctrlrange="-1000 1000"/></actuator>
</mujoco>"""


@dataclass
class Scenario:
    """One run from the source's configuration at rest: a torque profile
    (knots (t, T), linear between them, as simulate --profile), the pose
    and the wheels' friction; overrides are --set keys of both models."""
    key: str
    name: str
    theta: float
    phi: float
    knots: tuple
    duration: float
    mu_w: float = 0.9


# Each leaves the source's mode (wheels rolling, hand sticking, box flat)
# part-way through a ramp of the torque, so that every mode change is an
# event at t > 0 in both models.
SCENARIOS = [
    Scenario("tip", "a hard push tips the box, then the hand slides up", 1.2, 0.3, ((0.0, 8.0), (0.3, 16.0)), 0.3),
    Scenario("slide", "the box starts sliding, then the hand slides up the face", 1.5, 0.0,
             ((0.0, 2.0), (0.3, 14.0)), 0.25),
    Scenario("release", "the torque drops, the hand slides down and loses the box", 1.2, 0.3,
             ((0.0, 10.0), (0.1, 10.0), (0.2, -5.0)), 0.3),
    Scenario("spin", "the wheels spin on a slippery floor", 1.2, 0.3, ((0.0, 8.0), (0.3, 16.0)), 0.15, mu_w=0.4),
    Scenario("land", "the box tips, the torque drops, the box lands (plastic)", 1.2, 0.3,
             ((0.0, 8.0), (0.1, 14.0), (0.15, 14.0), (0.17, 4.0)), 0.4),
]

# Contacts and the mode classes both models are reduced to (MuJoCo's
# detectors cannot tell a slide's direction from its onset reliably, the
# full model's modes are mapped onto the same classes).
CONTACTS = ("wheels", "hand", "box", "box_floor")
CLASS_OF = {
    "wheels": {"roll": "roll", "slip_fwd": "slip", "slip_back": "slip"},
    "hand": {"stick": "stick", "slide_up": "slide", "slide_down": "slide", "separated": "separated"},
    "box": {"flat": "flat", "tip_front": "tip", "tip_back": "tip"},
    "box_floor": {"stick": "stick", "slide_fwd": "slide", "slide_back": "slide"},
}

# The detectors, the same for both models (applied to MuJoCo's every step
# and to the full model's rows every DT_DETECT_S): each signal averaged over
# AVERAGE_S (MuJoCo's soft contacts ring from step to step), classified by
# its threshold, and a class change kept when it has held DEBOUNCE_S, at the
# time it began less half the averaging window (the average's lag).
DETECT = {
    "hand_N": 5.0,  # the hand presses the face: its normal force above this
    "hand_mps": 0.05,  # the hand slides: |h'| above this (MuJoCo's sticking hand creeps at about 0.013 m/s)
    "tilt_rad": 1e-4,  # the box tips: |beta| above this (its soft support tilts it by about 3e-5 rad)
    "slip_mps": 0.003,  # wheels or box slip: the contact point's velocity above this
}
AVERAGE_S = 0.004
DEBOUNCE_S = 0.003
DT_DETECT_S = 0.0005


def classify(sig):
    """The contact classes of one (averaged) signal vector: the hand's
    normal force, h', beta, the wheels' and the box's support point's slip
    velocities."""
    hand_n, h_dot, beta, wheel_slip, floor_slip = sig
    return {
        "wheels": "slip" if abs(wheel_slip) > DETECT["slip_mps"] else "roll",
        "hand": ("separated" if hand_n < DETECT["hand_N"]
                 else ("slide" if abs(h_dot) > DETECT["hand_mps"] else "stick")),
        "box": "tip" if abs(beta) > DETECT["tilt_rad"] else "flat",
        "box_floor": "slide" if abs(floor_slip) > DETECT["slip_mps"] else "stick",
    }


def detect(t, sig, start):
    """The class changes [(t, contact, class)] of signals sig[i] at times
    t[i] (uniform steps), from the classes start."""
    dt = t[1] - t[0]
    n_avg = max(1, int(round(AVERAGE_S / dt)))
    n_deb = max(1, int(round(DEBOUNCE_S / dt)))
    c = np.cumsum(np.vstack([np.zeros(sig.shape[1]), sig]), axis=0)
    cur, cand, since, events = dict(start), {}, {}, []
    for k in range(len(t)):
        lo = max(0, k + 1 - n_avg)
        state = classify((c[k + 1] - c[lo]) / (k + 1 - lo))
        for ct in CONTACTS:
            s = state[ct]
            if s == cur[ct]:
                cand.pop(ct, None)
                continue
            if cand.get(ct) != s:
                cand[ct], since[ct] = s, k
            if k - since[ct] + 1 >= n_deb:
                events.append((max(0.0, t[since[ct]] - 0.5 * (n_avg - 1) * dt), ct, s))
                cur[ct] = s
                cand.pop(ct)
    return events


def torque_at(knots, t):
    if t <= knots[0][0]:
        return knots[0][1]
    for (t0, T0), (t1, T1) in zip(knots, knots[1:]):
        if t <= t1:
            return T0 + (T1 - T0) * (t - t0) / (t1 - t0)
    return knots[-1][1]


SPARKY_COLS = ("t", "x", "phi", "xb", "beta", "F_Lx", "F_Oy", "F_Wx")


def _sparky_rows(exe, sc, dt_out, extra):
    with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as f:
        f.write("t,torque,theta,phi\n")
        for t, T in sc.knots:
            f.write(f"{t!r},{T!r},{sc.theta!r},{sc.phi!r}\n")
        prof = f.name
    try:
        args = [exe, "simulate", "--model", "full", "--profile", prof, "--duration", repr(sc.duration),
                "--dt-out", repr(dt_out), "--format", "csv", "-q", "--set", f"mu_w={sc.mu_w!r}", *extra]
        out = subprocess.run(args, capture_output=True, text=True)
    finally:
        os.unlink(prof)
    if out.returncode not in (0, 4, 5):
        raise RuntimeError(f"sparky-dyn failed ({out.returncode}): {out.stderr}")
    return list(csv.DictReader(io.StringIO(out.stdout))), out


@dataclass
class SparkyRun:
    """The full model's run: its samples every 0.01 s (SPARKY_COLS), whether
    its mode changes within 0.01 s of each (no forces compared there:
    MuJoCo's transitions take milliseconds and ring), its mode changes [(t, contact, class)] from its events, the
    detectors' changes on its rows, its exit status, last event and start
    classes."""
    rows: np.ndarray
    changed: np.ndarray
    events: list
    detected: list
    rc: int
    last: str
    stderr: str
    start: dict
    jam_landing: float = None


def run_sparky(exe, sc, extra=()):
    rows, out = _sparky_rows(exe, sc, 0.01, extra)
    reg = [r for r in rows if r["event"] == "none"]
    start = {c: CLASS_OF[c][rows[0][c]] for c in CONTACTS}
    events, last = [], dict(start)
    for r in rows:
        for c in CONTACTS:
            k = CLASS_OF[c][r[c]]
            if k != last[c]:
                events.append((float(r["t"]), c, k))
                last[c] = k
    t_reg = np.array([float(r["t"]) for r in reg])
    changed = np.array([any(abs(te - t) <= 0.01 + 1e-9 for te, _, _ in events) for t in t_reg])
    ev = [r["event"] for r in rows if r["event"] != "none"]
    jam_landing = None
    if ev and ev[-1] == "jam" and rows[-1]["box"] != "flat" and abs(float(rows[-1]["beta"])) < 1e-6:
        # the run ends where the tipping box lands (the impact found no
        # consistent outcome): the landing's time
        jam_landing = float(rows[-1]["t"])
        events.append((jam_landing, "box", "flat"))
    fine, _ = _sparky_rows(exe, sc, DT_DETECT_S, extra)
    fine = [r for r in fine if r["event"] == "none"]
    t = np.array([float(r["t"]) for r in fine])
    h = np.array([float(r["h"]) for r in fine])
    sig = np.column_stack([
        [float(r["lambda_n"]) for r in fine], np.gradient(h, t), [float(r["beta"]) for r in fine],
        [float(r["wheel_slip_v"]) for r in fine], [float(r["floor_slip_v"]) for r in fine]])
    return SparkyRun(np.array([[float(r[k]) for k in SPARKY_COLS] for r in reg]), changed, events,
                     detect(t, sig, start), out.returncode, ev[-1] if ev else None, out.stderr.strip(), start,
                     jam_landing)


class _Mj:
    """The MuJoCo run's state reduced to the full model's quantities."""

    def __init__(self, p, sc, timestep, jw_scale=1.0):
        self.p, self.sc = p, sc
        self.m = mujoco.MjModel.from_xml_string(mjcf(p, sc.theta, sc.phi, sc.mu_w, timestep=timestep,
                                                     jw_scale=jw_scale))
        self.d = mujoco.MjData(self.m)
        self.q = {n: self.m.joint(n).qposadr[0] for n in ("x", "z", "phi", "wheel", "xb", "zb", "beta")}
        self.v = {n: self.m.joint(n).dofadr[0] for n in ("x", "z", "phi", "wheel", "xb", "zb", "beta")}
        self.g = {n: self.m.geom(n).id for n in ("hand", "box", "wheel", "floor")}
        self.xb0 = p["l2"] * math.sin(sc.theta) + 0.5 * p["e_x"]
        self.f6 = np.zeros(6)

    def contacts(self):
        """Per pair, the world force on the second body (box, box, wheels:
        the robot's on the box, the floor's on the box and on the wheels)
        and its contact points."""
        d, g = self.d, self.g
        out = {"hand": [], "floor": [], "wheel": []}
        for i in range(d.ncon):
            c = d.contact[i]
            pair = {c.geom1, c.geom2}
            if pair == {g["hand"], g["box"]}:
                key, onto = "hand", g["box"]
            elif pair == {g["box"], g["floor"]}:
                key, onto = "floor", g["box"]
            elif pair == {g["wheel"], g["floor"]}:
                key, onto = "wheel", g["wheel"]
            else:
                continue
            mujoco.mj_contactForce(self.m, d, i, self.f6)
            # the contact force acts on geom2 along the frame's normal (from
            # geom1 to geom2), its reaction on geom1
            fw = c.frame.reshape(3, 3).T @ self.f6[:3]
            if c.geom2 != onto:
                fw = -fw
            out[key].append((fw, c.pos.copy()))
        return out

    def sample(self):
        d, q, v, p = self.d, self.q, self.v, self.p
        phi = self.sc.phi + d.qpos[q["phi"]]
        psi_dot = d.qvel[v["phi"]] + d.qvel[v["wheel"]]  # the wheel's absolute rate
        beta = d.qpos[q["beta"]]
        xb, zb = self.xb0 + d.qpos[q["xb"]], 0.5 * p["e_y"] + d.qpos[q["zb"]]
        ct = self.contacts()
        F_L = sum((f for f, _ in ct["hand"]), np.zeros(3))
        F_O = sum((f for f, _ in ct["floor"]), np.zeros(3))
        F_W = sum((f for f, _ in ct["wheel"]), np.zeros(3))
        fwd = np.array([math.cos(beta), 0.0, -math.sin(beta)])
        # the hand's slip along the face: L's velocity relative to the box's
        # material point at L, along the face's up direction
        theta = phi + (self.sc.theta - self.sc.phi)
        L = np.array([d.qpos[q["x"]] + p["l2"] * math.sin(theta), p["r1"] + d.qpos[q["z"]] + p["l2"] * math.cos(theta)])
        vL = np.array([d.qvel[v["x"]] + p["l2"] * math.cos(theta) * d.qvel[v["phi"]],
                       d.qvel[v["z"]] - p["l2"] * math.sin(theta) * d.qvel[v["phi"]]])
        bd = d.qvel[v["beta"]]
        rel = L - np.array([xb, zb])
        # a point fixed in the box rotating at beta' (positive clockwise seen with x right, y up)
        vbox = np.array([d.qvel[v["xb"]] + bd * rel[1], d.qvel[v["zb"]] - bd * rel[0]])
        up = np.array([math.sin(beta), math.cos(beta)])
        h_dot = (vL - vbox) @ up
        # the box's support point: the bottom's centre (flat), the edge it tips about
        cx = math.copysign(0.5 * p["e_x"], beta) if abs(beta) > DETECT["tilt_rad"] else 0.0
        P = np.array([xb + cx * math.cos(beta) - 0.5 * p["e_y"] * math.sin(beta),
                      zb - cx * math.sin(beta) - 0.5 * p["e_y"] * math.cos(beta)])
        floor_slip = d.qvel[v["xb"]] + bd * (P[1] - zb)
        wheel_slip = d.qvel[v["x"]] - p["r1"] * psi_dot
        sig = (F_L @ fwd, h_dot, beta, wheel_slip, floor_slip)
        row = (d.time, d.qpos[q["x"]], phi, xb, beta, F_L[0], F_O[2], F_W[0])
        return row, np.array(sig)


def run_mujoco(p, sc, start, timestep=1e-4, dt_out=0.01, jw_scale=1.0):
    """MuJoCo's samples every dt_out (SPARKY_COLS; the forces averaged over
    the dt_out before each sample, as its soft contacts ring from step to
    step) and its contact-class changes by the detectors from the start's
    classes (the full model's at t = 0)."""
    r = _Mj(p, sc, timestep, jw_scale)
    n_out = int(round(dt_out / timestep))
    rows, ts, sigs, forces = [], [], [], []
    for k in range(int(round(sc.duration / timestep)) + 1):
        r.d.ctrl[0] = torque_at(sc.knots, r.d.time)
        mujoco.mj_forward(r.m, r.d)
        row, sig = r.sample()
        ts.append(r.d.time)
        sigs.append(sig)
        forces.append(row[5:])
        if k % n_out == 0:
            rows.append(row[:5] + tuple(np.mean(forces[-n_out:], axis=0)))
        mujoco.mj_step(r.m, r.d)
    return np.array(rows), detect(np.array(ts), np.array(sigs), start)


def pair_events(s_ev, j_ev):
    """Each of the full model's class changes with MuJoCo's first change of
    the same contact into the same class not yet paired: [(contact, class,
    t_full, t_mujoco or None)], and MuJoCo's unpaired changes."""
    used, out = set(), []
    for t, c, k in s_ev:
        match = next((i for i, (tj, cj, kj) in enumerate(j_ev) if i not in used and cj == c and kj == k), None)
        if match is not None:
            used.add(match)
        out.append((c, k, t, j_ev[match][0] if match is not None else None))
    return out, [e for i, e in enumerate(j_ev) if i not in used]


def compare(s, j):
    """The largest |difference| per column of SPARKY_COLS but t over the
    samples both runs have: the positions over all, the forces over those
    after t = 0 (MuJoCo's contacts start unloaded) not within 0.01 s of a
    mode change of the full model.  Returns (dict, samples, samples with
    forces)."""
    n = min(len(s.rows), len(j))
    d = np.abs(s.rows[:n, 1:] - j[:n, 1:])
    ok = (s.rows[:n, 0] > 0) & ~s.changed[:n]
    out = {}
    for i, c in enumerate(SPARKY_COLS[1:]):
        col = d[:, i] if i < 4 else d[ok, i]
        out[c] = float(np.max(col)) if col.size else 0.0
    return out, n, int(np.sum(ok))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("sparky_dyn")
    a = ap.parse_args()
    p = load_params(os.path.join(ROOT, "data", "sparky.params"))
    for sc in SCENARIOS:
        s = run_sparky(a.sparky_dyn, sc)
        j, j_ev = run_mujoco(p, sc, s.start)
        diff, n, nf = compare(s, j)
        print(f"{sc.name}: {n} samples to t = {s.rows[n - 1, 0]:.3g} s ({nf} with forces; exit {s.rc}, last event "
              f"{s.last}); largest |difference|: " + ", ".join(f"{c} {v:.3g}" for c, v in diff.items()))
        for t, c, k in s.events:
            print(f"  full model event {t:.4f} s: {c} -> {k}")
        pairs, extra = pair_events(s.detected, j_ev)
        for c, k, ts, tj in pairs:
            print(f"  detected {c} -> {k}: full {ts:.4f} s, MuJoCo " + (f"{tj:.4f} s" if tj is not None else "none"))
        for tj, c, k in extra:
            print(f"  MuJoCo only: {c} -> {k} at {tj:.4f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
