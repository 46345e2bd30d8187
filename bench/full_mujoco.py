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
rigid: the contacts penetrate (about 1e-4 m under these loads), sticking
contacts creep, and a mode change is a smooth transition over a few
milliseconds rather than an event; the comparison bounds the differences
and does not tune them away.

Usage: full_mujoco.py SPARKY_DYN [--out DIR]
Prints, per scenario, the largest differences of x, phi, xb and beta over
the compared time, and the time of the hand's loss of contact in each.
Exit status 0 when every scenario stays within its bound, 1 otherwise.
"""
import argparse
import csv
import io
import math
import os
import subprocess
import sys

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


def mjcf(p, theta, phi, mu_w):
    """The model at the source's configuration: the box against the hand."""
    arm = theta - phi
    m1, m2, M, r1, r2, l2 = p["m1"], p["m2"], p["M"], p["r1"], p["r2"], p["l2"]
    ex, ey = p["e_x"], p["e_y"]
    Jw = 0.5 * m1 * r1 * r1        # the full model's default, per wheel
    I2 = m2 * r2 * r2 / 3.0        # likewise
    rh = 0.005                     # the hand's sphere
    # the hand in the torso's frame, moved back by its radius along world x
    hx = l2 * math.sin(arm) - rh * math.cos(phi)
    hz = l2 * math.cos(arm) - rh * math.sin(phi)
    xb = l2 * math.sin(theta) + 0.5 * ex
    return f"""
<mujoco>
  <compiler angle="radian"/>
  <option timestep="1e-4" gravity="0 0 -{p['g']}" cone="elliptic" impratio="10"
          noslip_iterations="30" integrator="implicitfast"/>
  <default><geom contype="0" conaffinity="0" solref="0.0005 1" solimp="0.99 0.999 0.0001"/></default>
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
    <pair geom1="wheel" geom2="floor" condim="3" friction="{mu_w} {mu_w}"/>
    <pair geom1="hand" geom2="box" condim="3" friction="{p['mu_L']} {p['mu_L']}"/>
    <pair geom1="box" geom2="floor" condim="3" friction="{p['mu3']} {p['mu3']}"/>
  </contact>
  <actuator><motor joint="wheel" gear="1" ctrlrange="-1000 1000"/></actuator>
</mujoco>"""


def run_mujoco(p, theta, phi, torque, mu_w, duration, dt_out):
    m = mujoco.MjModel.from_xml_string(mjcf(p, theta, phi, mu_w))
    d = mujoco.MjData(m)
    q = {n: m.joint(n).qposadr[0] for n in ("x", "z", "phi", "wheel", "xb", "zb", "beta")}
    d.ctrl[0] = torque
    hand, box = m.geom("hand").id, m.geom("box").id
    rows, lost, apart = [], None, 0
    n_out = int(round(dt_out / m.opt.timestep))
    for k in range(int(round(duration / m.opt.timestep)) + 1):
        if k % n_out == 0:
            rows.append((d.time, d.qpos[q["x"]], phi + d.qpos[q["phi"]], p["l2"] * math.sin(theta) + 0.5 * p["e_x"]
                         + d.qpos[q["xb"]], d.qpos[q["beta"]]))
        # the hand has lost the box once it has been apart for 5 ms (soft
        # contacts flicker at a light touch); the time is when that began
        touching = any({d.contact[i].geom1, d.contact[i].geom2} == {hand, box} and d.contact[i].dist < 0
                       for i in range(d.ncon))
        apart = 0 if touching else apart + 1
        if lost is None and apart == 50:
            lost = d.time - 49 * m.opt.timestep
        mujoco.mj_step(m, d)
    return np.array(rows), lost


def run_sparky(exe, theta, phi, torque, mu_w, duration, dt_out):
    args = [exe, "simulate", "--model", "full", "--theta", str(theta), "--phi", str(phi), "--torque", str(torque),
            "--duration", str(duration), "--dt-out", str(dt_out), "--format", "csv", "-q", "--set", f"mu_w={mu_w}"]
    out = subprocess.run(args, capture_output=True, text=True)
    if out.returncode not in (0, 4):
        sys.exit(f"sparky-dyn failed ({out.returncode}): {out.stderr}")
    rows = list(csv.DictReader(io.StringIO(out.stdout)))
    lost = next((float(r["t"]) for r in rows if r["hand"] == "separated"), None)
    reg = [r for r in rows if r["event"] == "none"]
    modes = []
    for r in rows:
        md = "/".join((r["wheels"], r["hand"], r["box"], r["box_floor"]))
        if not modes or modes[-1][1] != md:
            modes.append((float(r["t"]), md))
    return np.array([[float(r[k]) for k in ("t", "x", "phi", "xb", "beta")] for r in reg]), lost, modes


SCENARIOS = [
    # name, theta, phi, torque, mu_w, duration, bounds (x m, phi rad, xb m, beta rad)
    ("hard push: the hand slides up, the box tips", 1.2, 0.3, 14.0, 0.9, 0.3, (0.02, 0.1, 0.02, 0.05)),
    ("slippery floor: the wheels spin", 1.2, 0.3, 10.0, 0.05, 0.3, (0.02, 0.1, 0.02, 0.05)),
    ("torque reversed: contact lost", 1.2, 0.3, -5.0, 0.9, 0.3, (0.02, 0.1, 0.02, 0.05)),
    ("source's mode: pushing, all contacts hold", 1.2, 0.3, 10.0, 0.9, 0.3, (0.02, 0.1, 0.02, 0.05)),
]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("sparky_dyn")
    a = ap.parse_args()
    p = load_params(os.path.join(ROOT, "data", "sparky.params"))
    fails = 0
    for name, theta, phi, torque, mu_w, duration, bounds in SCENARIOS:
        s, s_lost, modes = run_sparky(a.sparky_dyn, theta, phi, torque, mu_w, duration, 0.01)
        j, j_lost = run_mujoco(p, theta, phi, torque, mu_w, duration, 0.01)
        n = min(len(s), len(j))
        diff = np.max(np.abs(s[:n, 1:] - j[:n, 1:]), axis=0)
        within = bool(np.all(diff <= np.array(bounds)))
        fails += 0 if within else 1
        print(f"{name}: full model's modes (from t, wheels/hand/box/support): "
              + "; ".join(f"{t:.4g} s {md}" for t, md in modes))
        print(f"  {n} samples to t = {s[n - 1, 0]:.3g} s; "
              f"largest |difference|: x {diff[0]:.3g} m, phi {diff[1]:.3g} rad, xb {diff[2]:.3g} m, "
              f"beta {diff[3]:.3g} rad; hand loses the box at t = {s_lost} s (full), {j_lost} s (MuJoCo): "
              f"{'within' if within else 'OUTSIDE'} the bounds {bounds}")
    print(f"{len(SCENARIOS) - fails} passed, {fails} failed")
    return 0 if fails == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
