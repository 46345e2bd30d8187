#!/usr/bin/env python3
"""full_validity.py - where the source's quasi-static model holds: a map
from `sparky-dyn simulate --model full --compare`.

Over theta, phi and the torque (default Sparky; theta where the hand lies
on the box's rear face), a step to constant torque from rest in contact,
0.5 s: whether the full model stays in the source's mode (wheels rolling,
hand sticking, box flat and sliding or at rest), the time it leaves it,
the largest pitch rate, and the relative difference of the full model's
acceleration from the closed form's while in the source's mode (the wheel
inertia's share).  Writes a CSV and, with gnuplot, one panel per torque.

Usage: full_validity.py SPARKY_DYN OUT.csv [OUT.png]
"""
import csv
import io
import math
import subprocess
import sys


def run(exe, theta, phi, torque):
    args = [exe, "simulate", "--model", "full", "--compare", "--theta", f"{theta:.6g}", "--phi", f"{phi:.6g}",
            "--torque", f"{torque:.6g}", "--duration", "0.5", "--dt-out", "0.01", "--format", "csv", "-q"]
    p = subprocess.run(args, capture_output=True, text=True)
    if p.returncode not in (0, 4, 5):
        return None
    rows = list(csv.DictReader(io.StringIO(p.stdout)))
    left = None
    for r in rows:
        if (r["wheels"], r["hand"], r["box"]) != ("roll", "stick", "flat"):
            left = float(r["t"])
            break
    rate = max(abs(float(r["phi_dot"])) for r in rows)
    # the acceleration against the closed form's while both are in the source's mode
    rel = 0.0
    for r in rows:
        if r["event"] != "none" or r["a_qs"] == "" or (left is not None and float(r["t"]) >= left):
            continue
        a, q = float(r["x_dd"]), float(r["a_qs"])
        if abs(q) > 1e-9:
            rel = max(rel, abs(a - q) / abs(q))
    return left, rate, rel, p.returncode


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    exe, out = sys.argv[1], sys.argv[2]
    png = sys.argv[3] if len(sys.argv) > 3 else None
    torques = (5.0, 10.0, 15.0, 20.0)
    thetas = [1.06 + 0.04 * i for i in range(17)]  # hand height on the face: r1 + l2 cos(theta) in (0, e_y)
    phis = [-0.3 + 0.075 * j for j in range(13)]
    res = []
    for T in torques:
        for th in thetas:
            for ph in phis:
                r = run(exe, th, ph, T)
                if r is None:
                    continue
                left, rate, rel, rc = r
                res.append((T, th, ph, 1 if left is None else 0, 0.5 if left is None else left, rate, rel, rc))
    with open(out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["torque", "theta", "phi", "holds", "t_leave", "max_pitch_rate", "a_rel_diff", "exit"])
        w.writerows(res)
    holds = sum(r[3] for r in res)
    worst = max((r[6] for r in res if r[3]), default=0.0)
    print(f"{len(res)} runs: the source's mode holds for 0.5 s in {holds}; where it holds, the full model's "
          f"acceleration differs from the closed form's by at most {worst:.3g} (relative: the wheel inertia)")
    if png:
        script = f"""set terminal pngcairo size 1000,800 font 'sans,9'
set output '{png}'
set datafile separator ','
set multiplot layout 2,2 title 'full model, step to constant torque from rest: time in the source mode (0.5 s: it holds)'
set xlabel 'theta [rad]'; set ylabel 'phi [rad]'; set cblabel 't leaving [s]'
set cbrange [0:0.5]; set palette defined (0 '#b2182b', 0.25 '#f4a582', 0.5 '#2166ac')
"""
        for T in torques:
            script += (f"set title 'T = {T:g} N m'\nplot '{out}' every ::1 using (($1=={T})?$2:1/0):3:5 "
                       "with points pt 5 ps 2.2 palette notitle\n")
        script += "unset multiplot\n"
        g = subprocess.run(["gnuplot"], input=script, text=True, capture_output=True)
        if g.returncode != 0:
            sys.exit("gnuplot failed: " + g.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
