#!/usr/bin/env python3
"""check_full_mujoco.py - `simulate --model full` against MuJoCo (make check-full-mujoco).

Five scenarios from the source's configuration at rest (bench/full_mujoco.py,
SCENARIOS), each leaving the source's mode part-way through a torque ramp:
the box tipping under a hard push, the hand sliding up the face, contact
lost when the torque drops, wheel spin on a slippery floor, and the box
landing after tipping (an impact, plastic by default).  Both models run
the same torque profile; MuJoCo's model is built from docs/model.md
section 10 alone (bench/full_mujoco.py, mjcf).

Checked per scenario, each against a bound written below with its reason:
  - the trajectories every 0.01 s: the axle's x, the pitch phi, the box's
    x and tilt beta, and the contact forces F_Lx (hand on box), F_Oy (floor
    on box) and F_Wx (floor on wheels) away from the mode changes;
  - the time of each of the scenario's mode changes: the full model's event
    (its CSV's mode columns) and the same detectors (bench/full_mujoco.py,
    DETECT: the hand's normal force, its slip along the face, the box's
    tilt, the wheels' and the box's slip velocities; averaged, debounced)
    applied to both models' motion; the bound is on the detectors'
    difference, so that the detectors' own lag (a slip velocity needs time
    to reach its threshold) cancels.
The differences are MuJoCo's soft contacts (docs/model.md 10.9): its
contacts penetrate (a few micrometres here), its sticking contacts creep (the
hand at about 0.013 m/s in the source's mode), its contact forces ring from
step to step (about 15 N even in 0.01 s averages), and a light contact
flickers.

Usage: check_full_mujoco.py SPARKY_DYN [--sparky-arg ARG]...
(--sparky-arg passes ARG to every simulate run of the full model, e.g.
--sparky-arg=--set --sparky-arg=mu_L=0.4: a wrong model must fail here.)
Prints a line per scenario, then `N passed, N failed`; exit 0 when none failed.
"""
import argparse
import copy
import os
import sys

import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "bench"))
import full_mujoco as fm  # noqa: E402

# Trajectory bounds (m, rad, N).  Reasons, from the soft contacts:
#  x: the soft contacts' creep lets MuJoCo's robot run ahead of the rigid
#     one by a few mm in 0.3 s (x grows as t^2: a bound of 1.5 cm where the
#     box tips, 4 mm elsewhere);
#  phi: the pitch, which a sticking hand locks in the rigid model, drifts in
#     MuJoCo as the hand creeps along the face (about 0.013 m/s over the
#     0.6 m arm: 0.02 rad/s); where the hand slides the drift compounds with
#     the tipping box's lever arms: 0.04 rad where the box tips, 0.015 rad
#     elsewhere;
#  xb: the box moves with the hand in both; a bound of 1.5 mm (the creep's
#     horizontal share);
#  beta: MuJoCo's box starts to tip a few milliseconds early or late (its
#     support is soft), and beta grows as t^2 after: 0.01 rad where it tips,
#     5e-4 rad where it stays flat (the soft support tilts it by about
#     3e-5 rad, a landing by a little more);
#  forces: 0.01 s averages of MuJoCo's ringing contact forces, about 15 N
#     about their mean (box-floor: the four corners share the load
#     unevenly from step to step): F_Oy within 70 N, F_Lx within 35 N,
#     F_Wx within 35 N; the light contacts' flicker near a separation is
#     outside the compared samples (0.01 s around a mode change).
TIPPING = {"x": 0.015, "phi": 0.04, "xb": 0.0015, "beta": 0.01, "F_Lx": 35.0, "F_Oy": 70.0, "F_Wx": 35.0}
FLAT = {"x": 0.004, "phi": 0.015, "xb": 0.0015, "beta": 5e-4, "F_Lx": 35.0, "F_Oy": 70.0, "F_Wx": 35.0}

# Event-time bounds (s), per (contact, class) change the scenario must
# show in both models.  Reasons:
#  box tips: MuJoCo's soft support lets its tilt start before the rigid
#     centre of pressure reaches the edge (the front corners sink, the rear
#     ones unload gradually), and on a slow ramp a small offset of the
#     tipping margin is a long time: 0.05 s;
#  hand slides: MuJoCo's sticking hand creeps at a rate that grows with its
#     tangential force, so its slip velocity reaches the detector's
#     threshold before the rigid hand leaves its cone: 0.1 s where the box
#     tips at the same time (the face turns under the hand), 0.04 s
#     elsewhere;
#  hand separates: MuJoCo's light contact flickers and lets go while the
#     rigid model's normal force, falling at about 1 N per ms, is still
#     some 20 N: 0.035 s;
#  slips (wheels, box): the slip velocity grows from zero in both at about
#     the same rate; the soft contacts' creep advances MuJoCo's: 0.025 s;
#  landing: MuJoCo's box, which began to tip earlier, reaches a larger
#     tilt (by about 7 %) about 0.01 s later and falls back from there; its
#     soft support then takes about 0.01 s to settle flat: 0.05 s.
EVENTS = {
    "tip": [("box", "tip", 0.05), ("hand", "slide", 0.1)],
    "slide": [("box_floor", "slide", 0.025), ("hand", "slide", 0.04)],
    "release": [("hand", "slide", 0.04), ("hand", "separated", 0.035), ("box_floor", "stick", 0.025)],
    "spin": [("wheels", "slip", 0.025)],
    "land": [("box", "tip", 0.05), ("box", "flat", 0.05)],
}
TRAJ = {"tip": TIPPING, "slide": FLAT, "release": FLAT, "spin": TIPPING, "land": TIPPING}

# After the landing (land scenario): MuJoCo's box lands later (above), and
# then its hand bounces on the face (it lets go and strikes again every few
# ms, its 0.01 s averages of F_Lx swinging between 0 and some 120 N) while
# the rigid, plastic hand strikes once and slides down the face with a
# steady force.  The forces are compared sample by sample up to the first
# of the two landings (between them one box has landed and its hand struck
# again while the other still tips: the landing's time difference, bounded
# above) and, from 0.01 s after MuJoCo's (its soft landing settles), as means
# over the rest of the run: those means average the bouncing out (a few N
# of each other), the bounds leave room for the bounces that a short mean
# still catches (one bounce more or less in a 0.06 s mean moves it by about
# 10 N).  The positions are compared throughout with the bounds above.
POST_LANDING_MEANS = {"F_Lx": 15.0, "F_Oy": 30.0, "F_Wx": 10.0}
FORCES = ("F_Lx", "F_Oy", "F_Wx")


def first_after(events, contact, cls, t0=-1.0):
    return next((t for t, c, k in events if c == contact and k == cls and t > t0), None)


def check_events(sc, s, j_ev):
    """[(text, ok)] per expected change: the full model's event time, the
    detectors' times on both and their difference against the bound."""
    out = []
    for contact, cls, bound in EVENTS[sc.key]:
        t_ev = first_after(s.events, contact, cls)
        if contact == "box" and cls == "flat":
            # the landing: after the tip, the full model's event (its run may
            # end there) against MuJoCo's tilt returning to zero
            t_tip = first_after(s.detected, "box", "tip")
            t_full = t_ev
            t_mj = first_after(j_ev, "box", "flat", first_after(j_ev, "box", "tip") or 0.0)
            if t_tip is None:
                t_full = None
        else:
            # skip the detectors' settling at t = 0 (a slide from rest reads
            # as stick until its velocity grows)
            t_full = first_after(s.detected, contact, cls, 0.0)
            t_mj = first_after(j_ev, contact, cls, 0.0)
        if t_ev is None or t_full is None or t_mj is None:
            out.append((f"{contact}->{cls}: event {t_ev}, detected full {t_full}, MuJoCo {t_mj}: MISSING", False))
            continue
        d = t_mj - t_full
        ok = abs(d) <= bound
        out.append((f"{contact}->{cls} event {t_ev:.4f} s, detected full {t_full:.4f} s, MuJoCo {t_mj:.4f} s "
                    f"(diff {d * 1e3:+.1f} ms, bound {bound * 1e3:.0f})", ok))
    return out


def landing_split(s, j, j_ev):
    """The land scenario: MuJoCo's landing time (its first flat after its
    tip), the full run with the samples from the first of both models'
    landings excluded from the sample-by-sample forces, and the means of the forces of both over the
    samples from 0.01 s after MuJoCo's landing ({column: (full, MuJoCo)});
    (None, s, {}) where MuJoCo's box does not land."""
    t_land = first_after(j_ev, "box", "flat", first_after(j_ev, "box", "tip") or 0.0)
    if t_land is None:
        return None, s, {}
    n = min(len(s.rows), len(j))
    t = s.rows[:n, 0]
    cut = copy.copy(s)
    cut.changed = s.changed.copy()
    t_full = first_after(s.events, "box", "flat")
    cut.changed[:n] |= t >= min(t_land, t_full if t_full is not None else t_land)
    late = t >= t_land + 0.01
    means = {}
    if late.any():
        for c in FORCES:
            i = fm.SPARKY_COLS.index(c)
            means[c] = (float(np.mean(s.rows[:n][late, i])), float(np.mean(j[:n][late, i])))
    return t_land, cut, means


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("sparky_dyn")
    ap.add_argument("--sparky-arg", action="append", default=[])
    a = ap.parse_args()
    p = fm.load_params(os.path.join(ROOT, "data", "sparky.params"))
    passed = failed = 0
    for sc in fm.SCENARIOS:
        try:
            s = fm.run_sparky(a.sparky_dyn, sc, a.sparky_arg)
        except RuntimeError as e:
            print(f"FAIL {sc.key}: {e}")
            failed += 1
            continue
        j, j_ev = fm.run_mujoco(p, sc, s.start)
        means, post = {}, ""
        if sc.key == "land":
            t_land, cut, means = landing_split(s, j, j_ev)
            diff, n, nf = fm.compare(cut, j)
        else:
            diff, n, nf = fm.compare(s, j)
        bounds = TRAJ[sc.key]
        over = [c for c, v in diff.items() if not v <= bounds[c]]
        if sc.key == "land":
            # past the landing: the run goes on, and the forces' means agree
            over += [f"{c}_after_landing" for c in FORCES
                     if c not in means or not abs(means[c][0] - means[c][1]) <= POST_LANDING_MEANS[c]]
            post = "; after the landing, means full/MuJoCo: " + (", ".join(
                f"{c} {a:.1f}/{b:.1f} (bound {POST_LANDING_MEANS[c]:g})" for c, (a, b) in means.items())
                or "NONE (MuJoCo's box did not land, or no samples after it)")
        evs = check_events(sc, s, j_ev)
        ok = not over and all(e_ok for _, e_ok in evs) and n >= 0.8 * (sc.duration / 0.01)
        # every scenario runs to its end (exit 0: no jam, no failure)
        ok = ok and s.rc == 0
        passed, failed = passed + ok, failed + (not ok)
        traj = ", ".join(f"{c} {v:.3g}/{bounds[c]:g}" for c, v in diff.items())
        print(f"{'PASS' if ok else 'FAIL'} {sc.key} ({sc.name}): {n} samples to t = {s.rows[n - 1, 0]:.3g} s "
              f"({nf} with forces), exit {s.rc}{' (jam at the landing)' if s.jam_landing is not None else ''}; "
              f"largest |difference|/bound: {traj}{post}{'; OUTSIDE: ' + ' '.join(over) if over else ''}")
        for text, e_ok in evs:
            print(f"    {'ok ' if e_ok else 'BAD'} {text}")
    print(f"{passed} passed, {failed} failed")
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
