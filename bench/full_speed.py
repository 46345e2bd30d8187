#!/usr/bin/env python3
"""full_speed.py - `sparky-dyn simulate --model full` against MuJoCo: time
and accuracy on the same scenarios, side by side in one run.

Scenarios (default Sparky, data/sparky.params; theta 1.2 rad, phi 0.3 rad;
from rest in contact, a step to constant torque; samples every 0.01 s):
  source:  T = 10 N m for 0.3 s: the source's mode throughout (wheels
           rolling, hand sticking, box flat and sliding);
  modes:   T = 14 N m for 0.3 s: the hand slides up the face, the box tips,
           the hand loses the box, the wheels slip (four mode changes; the
           run would jam at 0.32 s, the wheels lifting);
  source2: the first for 2 s (simulate's default duration).  MuJoCo's soft
           hand contact creeps: its torso pitch drifts and the robot falls
           back after about 0.5 s, a different motion, so its error there is
           reported and not bounded.
sparky-dyn is timed in process (bench_full_speed: the CLI's own
cmd_simulate, CSV rows formatted to /dev/null; thread CPU time) and as a
whole process (wall time of `sparky-dyn simulate ... -o -` to /dev/null).
MuJoCo (the equivalent model of bench/full_mujoco.py, imported, not
copied) is timed in this process: mj_step over the run (thread CPU time),
the state read at every sample.

Accuracy: the largest position error over the run's samples, against the
rigid-body reference (sparky-dyn at rtol 1e-13, atol 1e-15): in metres over
the axle's x and the box's x_b, in radians over the pitch phi and the box's
tilt beta.  MuJoCo's error against that reference is mostly its soft
contacts' (a model difference, not a step-size one): MuJoCo's own step
error, against itself at a 1e-5 s step, is reported beside it.

Rounds interleave the contenders (the order rotating each round);
medians, ratios of medians and the range of the per-round ratios.

Usage: full_speed.py [--smoke] --speed-bin BIN --cli SPARKY_DYN [--out KV] [--md MD]
Exit 1 on a failed check (an answer out of its bound, a run failing);
goals missed are reported, not failed.
"""
import argparse
import csv
import io
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import full_mujoco  # noqa: E402  (its mjcf(): the equivalent MuJoCo model)
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
THETA, PHI, DT_OUT = 1.2, 0.3, 0.01
# Given explicitly: make bench runs a copy of the program outside the tree,
# where it would not find its default parameter file.
PARAMS = os.path.join(ROOT, "data", "sparky.params")
SCENARIOS = [
    # key, label, torque N m, duration s, MuJoCo's answer bounded (the same motion)
    ("source", "T = 10 N m, 0.3 s: the source's mode throughout", 10.0, 0.3, True),
    ("modes", "T = 14 N m, 0.3 s: four mode changes", 14.0, 0.3, True),
    ("source2", "T = 10 N m, 2 s (simulate's default duration): the source's mode throughout", 10.0, 2.0,
     False),
]
MJ_DTS = (2e-4, 1e-4, 5e-5)  # MuJoCo's timesteps (full_mujoco.py uses 1e-4)
MJ_REF_DT = 1e-5
REF_TOL = ("1e-13", "1e-15")
# Bounds of the checks: sparky-dyn at its defaults against the reference,
# MuJoCo against it (full_mujoco.py's bounds: its soft contacts).
BOUND_SPARKY = (1e-6, 1e-6)
BOUND_MUJOCO = (0.02, 0.1)

problems = []


def problem(msg):
    print("full_speed: " + msg, file=sys.stderr)
    problems.append(msg)


def sim_args(torque, duration, rtol=None, atol=None):
    a = ["simulate", "--model", "full", "--params", PARAMS, "--theta", repr(THETA), "--phi", repr(PHI),
         "--torque", repr(torque),
         "--duration", repr(duration), "--dt-out", repr(DT_OUT), "--format", "csv", "-q"]
    if rtol is not None:
        a += ["--rtol", rtol, "--atol", atol]
    return a


def sparky_rows(cli, torque, duration, rtol=None, atol=None):
    """The regular samples (t, x, phi, xb, beta) and the event rows."""
    p = subprocess.run([cli] + sim_args(torque, duration, rtol, atol), capture_output=True, text=True)
    if p.returncode not in (0, 4, 5):
        raise RuntimeError(f"sparky-dyn exited {p.returncode}: {p.stderr.strip()[-300:]}")
    rows = list(csv.DictReader(io.StringIO(p.stdout)))
    reg = np.array([[float(r[k]) for k in ("t", "x", "phi", "xb", "beta")] for r in rows if r["event"] == "none"])
    events = [(float(r["t"]), r["event"]) for r in rows if r["event"] not in ("none", "start")]
    return reg, events


def mujoco_model(p, torque, dt):
    m = mujoco.MjModel.from_xml_string(full_mujoco.mjcf(p, THETA, PHI, p.get("mu_w", 0.9)))
    m.opt.timestep = dt
    d = mujoco.MjData(m)
    d.ctrl[0] = torque
    return m, d


def mujoco_run(p, torque, duration, dt, model=None):
    """(samples t, x, phi, xb, beta; thread CPU seconds of the stepping)."""
    m, d = model if model is not None else mujoco_model(p, torque, dt)
    mujoco.mj_resetData(m, d)
    d.ctrl[0] = torque
    q = [m.joint(n).qposadr[0] for n in ("x", "phi", "xb", "beta")]
    xb0 = p["l2"] * np.sin(THETA) + 0.5 * p["e_x"]
    per = int(round(DT_OUT / dt))
    n = int(round(duration / DT_OUT))
    out = np.empty((n + 1, 5))
    c0 = time.thread_time()
    for k in range(n + 1):
        out[k] = (d.time, d.qpos[q[0]], d.qpos[q[1]], d.qpos[q[2]], d.qpos[q[3]])
        if k < n:
            mujoco.mj_step(m, d, per)
    cpu = time.thread_time() - c0
    out[:, 2] += PHI
    out[:, 3] += xb0
    return out, cpu


def errors(a, ref):
    """Largest |difference| over the common samples: (metres over x, xb;
    radians over phi, beta)."""
    n = min(len(a), len(ref))
    if n == 0 or np.max(np.abs(a[:n, 0] - ref[:n, 0])) > 1e-6:
        raise RuntimeError("samples not on the same times")
    d = np.abs(a[:n, 1:] - ref[:n, 1:])
    return float(max(d[:, 0].max(), d[:, 2].max())), float(max(d[:, 1].max(), d[:, 3].max()))


def inproc(speed_bin, args, reps, tmp):
    """Median thread CPU seconds of reps in-process runs."""
    path = os.path.join(tmp, "speed.txt")
    p = subprocess.run([speed_bin, path, str(reps)] + args, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"bench_full_speed exited {p.returncode}: {p.stderr.strip()[-300:]}")
    with open(path) as f:
        cpu = [float(line.split()[2]) for line in f if line.startswith("run ")]
    return statistics.median(cpu)


def whole(cli, args):
    t0 = time.perf_counter()
    p = subprocess.run([cli] + args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    w = time.perf_counter() - t0
    if p.returncode not in (0, 4, 5):
        raise RuntimeError(f"sparky-dyn exited {p.returncode}: {p.stderr.strip()[-300:]}")
    return w


def fmt_range(xs):
    return f"{min(xs):.3g}..{max(xs):.3g}"


def cvode_steps(cli, args):
    """CVODE's steps over the run (the summary line of -v)."""
    loud = [("-v" if x == "-q" else x) for x in args]
    p = subprocess.run([cli] + loud, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    m = re.search(r"(\d+) CVODE steps", p.stderr)
    return int(m.group(1)) if m else -1


def bench_scenario(a, p, key, label, torque, duration, bounded, tmp, out, md):
    rounds, reps = (1, 1) if a.smoke else (a.rounds, 5)
    ref, ref_ev = sparky_rows(a.cli, torque, duration, *REF_TOL)
    mine, my_ev = sparky_rows(a.cli, torque, duration)
    e_s = errors(mine, ref)
    if not (e_s[0] <= BOUND_SPARKY[0] and e_s[1] <= BOUND_SPARKY[1]):
        problem(f"{key}: sparky-dyn at its default tolerances is {e_s} from its reference")
    if [k for _, k in my_ev] != [k for _, k in ref_ev]:
        problem(f"{key}: events differ from the reference's: {my_ev} / {ref_ev}")
    dts = MJ_DTS[1:2] if a.smoke else MJ_DTS
    models = {dt: mujoco_model(p, torque, dt) for dt in dts}
    mj_rows = {dt: mujoco_run(p, torque, duration, dt, models[dt])[0] for dt in dts}
    mj_ref = None if a.smoke else mujoco_run(p, torque, duration, MJ_REF_DT)[0]
    e_m = {dt: errors(mj_rows[dt], ref) for dt in dts}
    e_mself = {dt: errors(mj_rows[dt], mj_ref) for dt in dts} if mj_ref is not None else {}
    for dt in dts if bounded else ():
        if not (e_m[dt][0] <= BOUND_MUJOCO[0] and e_m[dt][1] <= BOUND_MUJOCO[1]):
            problem(f"{key}: MuJoCo at dt {dt:g} is {e_m[dt]} from the rigid reference (bounds {BOUND_MUJOCO})")
    args = sim_args(torque, duration)
    t_in, t_whole, t_mj = [], [], {dt: [] for dt in dts}
    jobs = [("in", None)] + [("mj", dt) for dt in dts] + [("whole", None)]
    for r in range(rounds):
        for kind, dt in jobs[r % len(jobs):] + jobs[:r % len(jobs)]:
            if kind == "in":
                t_in.append(inproc(a.speed_bin, args, reps, tmp))
            elif kind == "whole":
                t_whole.append(whole(a.cli, args))
            else:
                t_mj[dt].append(mujoco_run(p, torque, duration, dt, models[dt])[1])
    m_in, m_whole = statistics.median(t_in), statistics.median(t_whole)
    rt_in, rt_whole = duration / m_in, duration / m_whole
    head = max(dts)  # MuJoCo's fastest step here: the ratio is the least of them
    ratio = statistics.median(t_mj[head]) / m_in
    per_round = [mj / s for mj, s in zip(t_mj[head], t_in)]
    acc_ok = bounded and e_s[0] <= e_m[head][0] and e_s[1] <= e_m[head][1]
    steps = cvode_steps(a.cli, args)
    out.update({f"{key}_inproc_s": f"{m_in:.6g}", f"{key}_whole_s": f"{m_whole:.6g}",
                f"{key}_realtime_inproc": f"{rt_in:.0f}", f"{key}_realtime_whole": f"{rt_whole:.0f}",
                f"{key}_mujoco_over_sparky": f"{ratio:.2f}", f"{key}_ratio_range": fmt_range(per_round),
                f"{key}_err_m_sparky": f"{e_s[0]:.3g}", f"{key}_err_rad_sparky": f"{e_s[1]:.3g}",
                f"{key}_accuracy_equal_or_better": str(int(acc_ok)), f"{key}_cvode_steps": str(steps)})
    for dt in dts:
        out[f"{key}_mujoco_{dt:g}_s"] = f"{statistics.median(t_mj[dt]):.6g}"
        out[f"{key}_err_m_mujoco_{dt:g}"] = f"{e_m[dt][0]:.3g}"
        out[f"{key}_err_rad_mujoco_{dt:g}"] = f"{e_m[dt][1]:.3g}"
    print(f"{key}: sparky-dyn in process {m_in * 1e3:.3f} ms ({rt_in:.0f}x real time), whole process "
          f"{m_whole * 1e3:.2f} ms ({rt_whole:.0f}x); MuJoCo at {head:g} s "
          f"{statistics.median(t_mj[head]) * 1e3:.2f} ms: ratio {ratio:.1f} ({fmt_range(per_round)}); "
          f"errors sparky-dyn {e_s[0]:.2g} m {e_s[1]:.2g} rad, MuJoCo {e_m[head][0]:.2g} m {e_m[head][1]:.2g} rad")
    w = md.append
    w(f"### {label}")
    w("")
    w(f"`sparky-dyn {' '.join(args).replace(PARAMS, 'data/sparky.params')}` ({len(my_ev)} events after the start: "
      f"{', '.join(f'{k} at {t:.4g} s' for t, k in my_ev) or 'none'}; {steps} CVODE steps).")
    w("")
    w("| contender | median time | real time / run time | largest position error | largest angle error "
      "| MuJoCo's own step error |")
    w("|---|---:|---:|---:|---:|---:|")
    w(f"| sparky-dyn, in process (rtol 1e-10, atol 1e-12: the defaults) | {m_in * 1e3:.3f} ms | "
      f"{rt_in:.0f} | {e_s[0]:.2g} m | {e_s[1]:.2g} rad | |")
    w(f"| sparky-dyn, whole process (wall) | {m_whole * 1e3:.2f} ms | {rt_whole:.0f} | | | |")
    for dt in dts:
        own = e_mself.get(dt)
        own_s = f"{own[0]:.2g} m, {own[1]:.2g} rad" if own else "(not in --smoke)"
        mt = statistics.median(t_mj[dt])
        w(f"| MuJoCo {mujoco.__version__}, timestep {dt:g} s | {mt * 1e3:.2f} ms | {duration / mt:.0f} | "
          f"{e_m[dt][0]:.2g} m | {e_m[dt][1]:.2g} rad | {own_s} |")
    w("")
    if not bounded:
        w("MuJoCo's errors here are not a step error: its soft hand contact creeps, its torso pitch "
          "drifts, and after about 0.5 s the robot falls back (a different motion; see "
          "docs/model.md 10.9), so the ratio below compares times only.")
        w("")
    w(f"MuJoCo at {head:g} s (its largest step here) / sparky-dyn in process: **{ratio:.1f}** "
      f"(per-round range {fmt_range(per_round)}); sparky-dyn's accuracy "
      f"{'equal or better' if acc_ok else '**worse**'}. Goal 1000x real time in process: "
      f"{'**meets**' if rt_in >= 1000 else '**misses**'} ({rt_in:.0f}x); faster than MuJoCo at equal "
      f"or better accuracy: {'**meets**' if ratio > 1 and acc_ok else '**misses**'}.")
    if rt_in < 1000:
        w(f"Where the time goes when the goal is missed: CVODE takes {steps} steps at the default "
          f"tolerances (each an Adams step of the 12 states with about two right-hand sides and a root "
          f"evaluation, every one a `sparky_full_evaluate`), and at each mode change the next mode is "
          f"chosen by evaluating all 108 candidates (docs/model.md 10.5).")
        w("")
    w("")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--speed-bin", required=True)
    ap.add_argument("--cli", required=True)
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--out")
    ap.add_argument("--md")
    a = ap.parse_args()
    p = full_mujoco.load_params(os.path.join(ROOT, "data", "sparky.params"))
    out, md = {}, []
    md.append("## 9. The full model: `simulate --model full` against MuJoCo")
    md.append("")
    md.append("Command: `make bench-full-speed` (bench/full_speed.py). Default Sparky, theta 1.2 rad, "
              "phi 0.3 rad, from rest in contact, a step to constant torque, samples every 0.01 s. "
              "sparky-dyn in process: bench_full_speed runs the CLI's own `cmd_simulate` (parsing, "
              "CVODE, mode choice, the CSV rows formatted to /dev/null), median of 5 runs per round, "
              "thread CPU time; whole process: wall time of the program writing its CSV to /dev/null "
              "(start-up included). MuJoCo: bench/full_mujoco.py's equivalent model (soft contacts, "
              "elliptic cones, noslip), `mj_step` in this Python process, the state read at every "
              "sample, thread CPU time. Accuracy: the largest error over the samples against the "
              "rigid-body reference (sparky-dyn at rtol 1e-13, atol 1e-15), in metres over the "
              "axle's x and the box's x_b and in radians over the pitch and the box's tilt; MuJoCo's "
              "is mostly its soft contacts' (it hardly changes with the step), its own step error "
              "(against itself at a 1e-5 s step) beside it. Rounds interleaved, the order rotating; "
              "medians.")
    md.append("")
    with tempfile.TemporaryDirectory(prefix="sparky-full-speed-") as tmp:
        for key, label, torque, duration, bounded in SCENARIOS:
            try:
                bench_scenario(a, p, key, label, torque, duration, bounded, tmp, out, md)
            except RuntimeError as e:
                problem(f"{key}: {e}")
    if a.out:
        with open(a.out, "w") as f:
            f.writelines(f"{k} {v}\n" for k, v in out.items())
    if a.md:
        with open(a.md, "w") as f:
            f.write("\n".join(md) + "\n")
    print(f"full_speed: {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
