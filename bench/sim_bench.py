#!/usr/bin/env python3
"""sim_bench.py - benchmarks of `sparky-dyn simulate` and `sparky-dyn sweep`.

4. simulate over 10 simulated seconds with a stop event (constant inputs, the
   object decelerates to rest and static friction holds it), whole process,
   against the same model written in Python for scipy's solve_ivp
   (bench/sim_model.py) at the same tolerances; both compared with the
   analytic solution x = x0 + v0 t + a t^2/2 up to the stop at -v0/a.
4b. the same comparison with real integration work: 10 s of a time-varying
   torque profile (bench writes it: a sine through the start threshold,
   201 knots), the object starting and stopping four times each (8 events),
   thousands of right-hand-side calls; whole process and in process (time
   inside solve_ivp against sparky-dyn's CPU time less its start-up, per
   right-hand-side call and per library evaluation, sparky-dyn's calls counted
   by callgrind), both answers against a tight-tolerance reference (DOP853,
   rtol 1e-13).
5. sweep throughput: evaluations per CPU-second of `sparky-dyn sweep` over a
   large theta x torque grid, as CSV and npy to /dev/null, npy to a file,
   and --stats (no per-point output), interleaved, as ratios to --stats;
   the answers checked against each other first (numpy).
6. growth: simulate time against simulated duration and sweep time against
   grid size, with a least-squares line, plotted with gnuplot (PNG).
Before timing, the Python model's acceleration is checked against
`sparky-dyn eval`.  Contenders are interleaved and repeated; medians.

Usage: sim_bench.py [--smoke] [--out KV] [--md FILE] [--plots DIR]
Writes "key value" lines to --out, a Markdown fragment to --md (sections
4-6 of bench/RESULTS.md) and bench DIR/growth.png.  Exit 1 on any failed
check.  Run from the top of the tree with the venv's python.
"""
import argparse
import csv
import io
import json
import math
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sim_model  # noqa: E402  (the Python model; nothing of the project's)

CLI = os.environ.get("SPARKY_DYN", "build/bin/sparky-dyn")
PARAMS = "data/sparky.params"
PY = sys.executable
# The scenario: pushing forward at 2 m/s with too little torque to keep going.
SCEN = {"theta": 1.3, "phi": 0.05, "torque": 2.0, "x0": 0.0, "v0": 2.0}
RTOL, ATOL = 1e-10, 1e-12  # sparky-dyn simulate's defaults, given to both

problems = []


def problem(msg):
    print("sim_bench: " + msg, file=sys.stderr)
    problems.append(msg)


def run_timed(cmd, stdout=subprocess.DEVNULL):
    """Run cmd; return (wall seconds, cpu seconds of the child, stdout text or None)."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run(cmd, stdout=stdout, stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {p.returncode}: {p.stderr.strip()[-400:]}")
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    return wall, cpu, p.stdout if stdout == subprocess.PIPE else None


def cli_sim_cmd(duration, dt_out, out_path, scen=SCEN):
    return [CLI, "simulate", "--params", PARAMS, "--theta", repr(scen["theta"]),
            "--phi", repr(scen["phi"]), "--torque", repr(scen["torque"]),
            "--x0", repr(scen["x0"]), "--v0", repr(scen["v0"]), "--duration", repr(duration),
            "--dt-out", repr(dt_out), "--rtol", repr(RTOL), "--atol", repr(ATOL),
            "--format", "csv", "--quiet", "--output", out_path]


def py_sim_cmd(duration, dt_out, out_path, scen=SCEN):
    return [PY, "bench/sim_model.py", "--params", PARAMS, "--theta", repr(scen["theta"]),
            "--phi", repr(scen["phi"]), "--torque", repr(scen["torque"]),
            "--x0", repr(scen["x0"]), "--v0", repr(scen["v0"]), "--duration", repr(duration),
            "--dt-out", repr(dt_out), "--rtol", repr(RTOL), "--atol", repr(ATOL),
            "--out", out_path]


def analytic(model, t):
    """x, v of the exact solution (constant a to the stop, then at rest)."""
    a = model.accel(1.0 if SCEN["v0"] > 0 else -1.0)
    x0, v0 = SCEN["x0"], SCEN["v0"]
    ts = -v0 / a if a * v0 < 0 else math.inf
    if t <= ts:
        return x0 + v0 * t + 0.5 * a * t * t, v0 + a * t, ts
    return x0 + v0 * ts + 0.5 * a * ts * ts, 0.0, ts


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def errors(model, rows, event_times):
    ex = ev = 0.0
    ts = None
    for r in rows:
        t = float(r["t"])
        x, v, ts = analytic(model, t)
        ex = max(ex, abs(float(r["x"]) - x))
        ev = max(ev, abs(float(r["v"]) - v))
    et = min((abs(te - ts) for te in event_times), default=math.inf)
    return ex, ev, et


def check_eval(model_for, out):
    """The Python model's a against `sparky-dyn eval` at a few inputs."""
    worst = 0.0
    for theta, phi, torque, direction in [(1.3, 0.05, 2.0, "forward"), (1.1, -0.1, 15.0, "forward"),
                                          (1.4, 0.2, -12.0, "backward"), (0.9, 0.0, 25.0, "forward"),
                                          (1.2, 0.1, -3.0, "backward")]:
        _, _, text = run_timed([CLI, "eval", "--params", PARAMS, "--theta", repr(theta), "--phi",
                                repr(phi), "--torque", repr(torque), "--direction", direction,
                                "--format", "csv"], stdout=subprocess.PIPE)
        row = next(csv.DictReader(io.StringIO(text)))
        a_cli = float(row["a"])
        s = 1.0 if direction == "forward" else -1.0
        a_py = model_for(theta, phi, torque).accel(s)
        worst = max(worst, abs(a_py - a_cli) / max(1.0, abs(a_cli)))
    print(f"Python model vs sparky-dyn eval: largest relative difference in a {worst:.2e}")
    out["check_py_vs_eval"] = f"{worst:.3e}"
    if not worst <= 1e-12:
        problem(f"the Python model disagrees with sparky-dyn eval ({worst:.2e})")


def bench_simulate(tmp, reps, out, md):
    p = sim_model.load_params(PARAMS)
    model = sim_model.Model(p, SCEN["theta"], SCEN["phi"], SCEN["torque"])
    dur, dt = 10.0, 0.01
    cli_out, py_out = os.path.join(tmp, "cli.csv"), os.path.join(tmp, "py.csv")
    t_cli, t_py, t_solve, c_cli, c_py, t_bare, c_bare = [], [], [], [], [], [], []
    py_info = None
    bare_out = os.path.join(tmp, "bare.csv")
    for _ in range(reps):  # interleaved
        w, c, _ = run_timed(cli_sim_cmd(dur, dt, cli_out))
        t_cli.append(w)
        c_cli.append(c)
        # The same run with two samples only: start-up and integration without the CSV.
        w, c, _ = run_timed(cli_sim_cmd(dur, dur, bare_out))
        t_bare.append(w)
        c_bare.append(c)
        w, c, text = run_timed(py_sim_cmd(dur, dt, py_out), stdout=subprocess.PIPE)
        t_py.append(w)
        c_py.append(c)
        py_info = json.loads(text)
        t_solve.append(py_info["solve_s"])
    rows_cli = read_csv(cli_out)
    cli_events = [float(r["t"]) for r in rows_cli if r.get("event") == "stop"]
    regular = [r for r in rows_cli if r.get("event") in ("", "none")]
    ex_c, ev_c, et_c = errors(model, rows_cli, cli_events)
    rows_py = read_csv(py_out)
    py_events = [e[0] for e in py_info["events"] if e[1] == "stop"]
    ex_p, ev_p, et_p = errors(model, rows_py, py_events)
    a = model.accel(1.0)
    ts = -SCEN["v0"] / a
    m_cli, m_py, m_solve = (statistics.median(v) for v in (t_cli, t_py, t_solve))
    mc_cli, mc_py = statistics.median(c_cli), statistics.median(c_py)
    m_bare, mc_bare = statistics.median(t_bare), statistics.median(c_bare)
    r_whole, r_solve = m_py / m_cli, m_solve / m_cli
    r_cpu = mc_py / mc_cli if mc_cli > 0 else math.inf
    per_round = sorted(p / c for p, c in zip(t_py, t_cli))
    # "Equal" accuracy allows for rounding: errors within 64 ulp of the largest
    # |x| (or |v0|, or the stop time) count as equal.
    ulp = 2.220446049250313e-16
    xs = max(abs(float(r["x"])) for r in rows_cli)
    fl_x, fl_v, fl_t = 64 * ulp * xs, 64 * ulp * abs(SCEN["v0"]), 64 * ulp * ts
    acc_ok = (ex_c <= max(ex_p, fl_x) and ev_c <= max(ev_p, fl_v) and et_c <= max(et_p, fl_t))
    out.update({"sim_bare_cli_s": f"{m_bare:.6f}", "sim_cpu_cli_s": f"{mc_cli:.6f}", "sim_cpu_py_s": f"{mc_py:.6f}",
                "sim_ratio_cpu": f"{r_cpu:.1f}",
                "sim_accuracy_equal_or_better": str(int(acc_ok)), "sim_cli_s": f"{m_cli:.6f}", "sim_py_s": f"{m_py:.6f}",
                "sim_py_solve_s": f"{m_solve:.6f}", "sim_ratio_whole": f"{r_whole:.1f}",
                "sim_ratio_solve": f"{r_solve:.2f}", "sim_err_x_cli": f"{ex_c:.3e}",
                "sim_err_x_py": f"{ex_p:.3e}", "sim_err_v_cli": f"{ev_c:.3e}",
                "sim_err_v_py": f"{ev_p:.3e}", "sim_err_tstop_cli": f"{et_c:.3e}",
                "sim_err_tstop_py": f"{et_p:.3e}", "sim_rows_cli": str(len(rows_cli)),
                "sim_rows_py": str(len(rows_py)), "sim_py_nfev": str(py_info["nfev"])})
    print(f"simulate CPU: sparky-dyn {mc_cli * 1e3:.2f} ms, python {mc_py * 1e3:.1f} ms, ratio {r_cpu:.0f}")
    print(f"simulate: sparky-dyn {m_cli * 1e3:.2f} ms, python+scipy {m_py * 1e3:.1f} ms whole "
          f"process ({t_solve and m_solve * 1e3:.2f} ms in solve_ivp); ratio {r_whole:.0f} "
          f"(whole), {r_solve:.2f} (solve_ivp alone vs sparky-dyn whole)")
    print(f"  max |x error| cli {ex_c:.2e} py {ex_p:.2e}; |v| {ev_c:.2e} / {ev_p:.2e}; "
          f"stop time {et_c:.2e} / {et_p:.2e}")
    if len(cli_events) != 1 or len(py_events) != 1:
        problem(f"expected one stop event each, got {len(cli_events)} (cli), {len(py_events)} (py)")
    if len(regular) != round(dur / dt) + 1:
        problem(f"sparky-dyn wrote {len(regular)} regular rows, expected {round(dur / dt) + 1}")
    if not (ex_c < 1e-6 and ex_p < 1e-3):
        problem(f"simulation errors implausible (cli {ex_c:.2e}, py {ex_p:.2e})")
    w = md.append
    w("## 4. Simulation: `sparky-dyn simulate` against scipy's `solve_ivp`")
    w("")
    w(f"Scenario: constant inputs theta = {SCEN['theta']} rad, phi = {SCEN['phi']} rad, "
      f"T = {SCEN['torque']} N m, push mode, x0 = 0, v0 = {SCEN['v0']} m/s, {dur:g} simulated "
      f"seconds, samples every {dt} s. The object decelerates at a = {a:.6f} m/s^2, stops at "
      f"t = -v0/a = {ts:.6f} s (the stop event: Coulomb friction would reverse) and static "
      f"friction then holds it. Both sides use rtol = {RTOL:g}, atol = {ATOL:g} (sparky-dyn's "
      f"defaults). The Python model (bench/sim_model.py) writes Eq. 13 and the rest condition "
      f"from the equations, calls nothing of this project's, and integrates with "
      f"`solve_ivp` (RK45) with a terminal event at v = 0, then a second `solve_ivp` at rest. "
      f"Its acceleration agrees with `sparky-dyn eval` to {out['check_py_vs_eval']} (relative).")
    w("")
    w("Commands (each run {0} times, alternating, medians; sparky-dyn is run from a copy of "
      "build/bin/sparky-dyn taken when the benchmark starts):".format(reps))
    w("")
    w("    " + " ".join(cli_sim_cmd(dur, dt, "cli.csv")).replace(CLI, "build/bin/sparky-dyn"))
    w("    " + " ".join(py_sim_cmd(dur, dt, "py.csv")).replace(PY, "build/venv-bench/bin/python"))
    w("")
    w("| | sparky-dyn simulate | Python + scipy |")
    w("|---|---:|---:|")
    w(f"| whole process, median wall time | {m_cli * 1e3:.2f} ms | {m_py * 1e3:.1f} ms |")
    w(f"| whole process, median CPU time (user + system) | {mc_cli * 1e3:.2f} ms | "
      f"{mc_py * 1e3:.1f} ms |")
    w(f"| time inside `solve_ivp` (measured by the script) | | {m_solve * 1e3:.2f} ms |")
    w(f"| the same simulate with `--dt-out {dur:g}` (2 samples + the event: start-up and "
      f"integration without the CSV), wall / CPU | {m_bare * 1e3:.2f} / {mc_bare * 1e3:.2f} ms | |")
    w(f"| columns written per row | 32 (every state column) | 4 (t,x,v,a) |")
    w(f"| rows written | {len(rows_cli)} (incl. event rows) | {len(rows_py)} |")
    w(f"| max abs error in x vs analytic | {ex_c:.2e} m | {ex_p:.2e} m |")
    w(f"| max abs error in v vs analytic | {ev_c:.2e} m/s | {ev_p:.2e} m/s |")
    w(f"| stop event time error | {et_c:.2e} s | {et_p:.2e} s |")
    w("")
    w(f"Accuracy: errors up to 64 ulp of the quantity's size ({fl_x:.1e} m in x, {fl_v:.1e} m/s "
      f"in v, {fl_t:.1e} s in the stop time) count as rounding, i.e. as equal. By that measure "
      f"sparky-dyn's accuracy is {'equal or better' if acc_ok else 'WORSE'} on all three.")
    w("")
    w(f"Whole process: sparky-dyn is **{r_whole:.0f} times** faster in wall time (per-run ratios "
      f"{per_round[0]:.0f}..{per_round[-1]:.0f}) and **{r_cpu:.0f} times** in CPU time (goal 50 "
      f"at equal or better accuracy: wall {'**meets**' if r_whole >= 50 and acc_ok else '**misses**'}"
      f", CPU {'**meets**' if r_cpu >= 50 and acc_ok else '**misses**'}). Most of "
      f"Python's time is starting the interpreter and importing numpy and scipy; counting only "
      f"the time inside `solve_ivp` against sparky-dyn's whole process, the ratio is "
      f"{r_solve:.1f} (this constant-acceleration problem needs only {py_info['nfev']} "
      f"right-hand-side calls, so there is little integration work to win on); against "
      f"sparky-dyn without the CSV rows ({m_bare * 1e3:.2f} ms whole process) it is "
      f"{m_solve / m_bare:.1f}. sparky-dyn's time goes into formatting {len(rows_cli)} rows of 32 "
      f"numbers (shortest round-trip digits), about {(mc_cli - mc_bare) / len(rows_cli) * 1e6:.0f} us of CPU per "
      f"row.")
    w("")


# 4b: the work scenario.  Knots are offset from the 0.01 s sample grid by
# 2.5 ms: a knot on a sample time makes sparky-dyn stop with CVODE's "tout
# too close to t0" (reported to the lead; see RESULTS.md).
WORK = {"period_s": 2.5, "mean_Nm": 4.9, "amp_Nm": 2.6, "theta": 1.3, "phi": 0.05,
        "knots": 201, "dt_knot_s": 0.05, "offset_s": 0.0025, "duration": 10.0, "dt_out": 0.01}


def write_work_profile(path):
    w = WORK
    with open(path, "w") as f:
        f.write("t,torque,theta,phi\n")
        for i in range(w["knots"]):
            t = 0.0 if i == 0 else w["offset_s"] + i * w["dt_knot_s"]
            T = w["mean_Nm"] + w["amp_Nm"] * math.sin(2.0 * math.pi * t / w["period_s"])
            f.write(f"{t:.4f},{T:.9f},{w['theta']},{w['phi']}\n")


def cli_prof_cmd(prof, duration, dt_out, out_path):
    return [CLI, "simulate", "--params", PARAMS, "--profile", prof, "--x0", "0", "--v0", "0",
            "--duration", repr(duration), "--dt-out", repr(dt_out), "--rtol", repr(RTOL),
            "--atol", repr(ATOL), "--format", "csv", "--quiet", "--output", out_path]


def cli_steps(cmd):
    """CVODE's step count over the whole run, from the summary `-v` prints
    ("N samples, N events, N CVODE steps, ..."), for cmd with --quiet."""
    loud = [("-v" if a == "--quiet" else a) for a in cmd]
    p = subprocess.run(loud, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    m = re.search(r"(\d+) CVODE steps", p.stderr)
    if p.returncode != 0 or not m:
        raise RuntimeError(f"{' '.join(loud)}: no step count (exit {p.returncode}): {p.stderr.strip()[-400:]}")
    return int(m.group(1))


def py_prof_cmd(prof, duration, dt_out, out_path):
    return [PY, "bench/sim_model.py", "--params", PARAMS, "--profile", prof, "--x0", "0",
            "--v0", "0", "--duration", repr(duration), "--dt-out", repr(dt_out), "--rtol",
            repr(RTOL), "--atol", repr(ATOL), "--out", out_path]


def callgrind_calls(cmd, tmp, names):
    """Calls of each function in names during cmd, counted by callgrind (None if
    valgrind is missing or fails)."""
    cg = os.path.join(tmp, "cg.out")
    try:
        p = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=" + cg] + cmd,
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    except OSError:
        return None
    if p.returncode != 0 or not os.path.exists(cg):
        return None
    ids, counts, pending = {}, {n: 0 for n in names}, None
    with open(cg) as f:
        for line in f:
            if line.startswith(("fn=", "cfn=")):
                head, _, rest = line.rstrip("\n").partition(" ")
                cid = head.split("=", 1)[1]
                if rest:
                    ids[cid] = rest
                pending = ids.get(cid) if line.startswith("cfn=") else None
            elif line.startswith("calls=") and pending in counts:
                counts[pending] += int(line.split("=", 1)[1].split()[0])
                pending = None
    return counts


def bench_work(tmp, reps, out, md, smoke):
    p = sim_model.load_params(PARAMS)
    w = WORK
    prof_path = os.path.join(tmp, "work_profile.csv")
    write_work_profile(prof_path)
    dur, dt = w["duration"], w["dt_out"]
    cli_out, py_out = os.path.join(tmp, "wcli.csv"), os.path.join(tmp, "wpy.csv")
    quiet_out = os.path.join(tmp, "wq.csv")
    t_cli, c_cli, t_py, c_py, t_solve, c_int, c_base = [], [], [], [], [], [], []
    info = None
    for _ in range(reps):  # interleaved
        wl, c, _ = run_timed(cli_prof_cmd(prof_path, dur, dt, cli_out))
        t_cli.append(wl)
        c_cli.append(c)
        # In process: the integration without the CSV rows (2 samples) less
        # start-up (the same command over 10 ms: load, one sample, exit).
        _, c, _ = run_timed(cli_prof_cmd(prof_path, dur, dur, quiet_out))
        c_int.append(c)
        _, c, _ = run_timed(cli_prof_cmd(prof_path, 0.01, 0.01, quiet_out))
        c_base.append(c)
        wl, c, text = run_timed(py_prof_cmd(prof_path, dur, dt, py_out), stdout=subprocess.PIPE)
        t_py.append(wl)
        c_py.append(c)
        info = json.loads(text)
        t_solve.append(info["solve_s"])
    # Reference: the Python model with DOP853 at rtol 1e-13, in this process.
    ref = sim_model.simulate_profile(p, sim_model.load_profile(prof_path), 0.0, 0.0, dur, dt,
                                     1e-13, 1e-15, "DOP853")
    t_ref, x_ref, v_ref, _, ev_ref = ref[0], ref[1], ref[2], ref[3], ref[4]

    def compare(rows, events):
        ex = ev = 0.0
        for r in rows:
            i = int(round(float(r["t"]) / dt))
            if abs(float(r["t"]) - t_ref[i]) > 1e-9:
                raise RuntimeError(f"sample time {r['t']} not on the reference grid")
            ex = max(ex, abs(float(r["x"]) - x_ref[i]))
            ev = max(ev, abs(float(r["v"]) - v_ref[i]))
        if len(events) != len(ev_ref):
            return ex, ev, math.inf
        et = max((abs(a[0] - b[0]) for a, b in zip(events, ev_ref)), default=0.0)
        return ex, ev, et

    rows_cli = read_csv(cli_out)
    reg_cli = [r for r in rows_cli if r.get("event") in ("", "none")]
    # the motion's events: the Python model has no constraint events
    # (contact_dir and its clearing, which sparky-dyn also reports)
    cli_events = [(float(r["t"]), r["event"]) for r in rows_cli
                  if r.get("event") in ("start", "stop", "reverse")]
    ex_c, ev_c, et_c = compare(reg_cli, cli_events)
    ex_p, ev_p, et_p = compare(read_csv(py_out), [tuple(e) for e in info["events"]])
    kinds_ok = [k for _, k in cli_events] == [e[1] for e in ev_ref] == [e[1] for e in info["events"]]
    m_cli, m_py, m_solve = (statistics.median(v) for v in (t_cli, t_py, t_solve))
    mc_cli, mc_py = statistics.median(c_cli), statistics.median(c_py)
    mc_int, mc_base = statistics.median(c_int), statistics.median(c_base)
    cli_inproc = max(mc_int - mc_base, 1e-6)
    steps_cli = cli_steps(cli_prof_cmd(prof_path, dur, dt, quiet_out))
    calls = None if smoke else callgrind_calls(cli_prof_cmd(prof_path, dur, dur, quiet_out), tmp,
                                               ["rhs", "roots", "sparky_forward"])
    out.update({"work_cli_s": f"{m_cli:.6f}", "work_py_s": f"{m_py:.6f}",
                "work_cpu_cli_s": f"{mc_cli:.6f}", "work_cpu_py_s": f"{mc_py:.6f}",
                "work_py_solve_s": f"{m_solve:.6f}", "work_cli_inproc_s": f"{cli_inproc:.6f}",
                "work_py_nfev": str(info["nfev"]), "work_py_steps": str(info["steps"]),
                "work_cli_steps": str(steps_cli),
                "work_events": str(len(cli_events)), "work_err_x_cli": f"{ex_c:.3e}",
                "work_err_x_py": f"{ex_p:.3e}", "work_err_v_cli": f"{ev_c:.3e}",
                "work_err_v_py": f"{ev_p:.3e}", "work_err_tev_cli": f"{et_c:.3e}",
                "work_err_tev_py": f"{et_p:.3e}"})
    if calls:
        out.update({f"work_cli_calls_{k}": str(v) for k, v in calls.items()})
    print(f"work scenario: {len(cli_events)} events; whole process sparky-dyn {m_cli * 1e3:.2f} ms, "
          f"python {m_py * 1e3:.1f} ms; in process sparky-dyn ~{cli_inproc * 1e3:.2f} ms CPU, "
          f"solve_ivp {m_solve * 1e3:.1f} ms ({info['nfev']} RHS calls, {info['steps']} steps); "
          f"sparky-dyn calls {calls}")
    print(f"  vs reference: x {ex_c:.2e} / {ex_p:.2e} m, v {ev_c:.2e} / {ev_p:.2e} m/s, "
          f"event times {et_c:.2e} / {et_p:.2e} s")
    if len(cli_events) < 4 or not kinds_ok:
        problem(f"work scenario: events differ: cli {cli_events}, py {info['events']}, "
                f"reference {ev_ref}")
    if not (ex_c < 1e-5 and ex_p < 1e-5 and et_c < 1e-5 and et_p < 1e-5):
        problem(f"work scenario: answers far from the reference (x {ex_c:.2e} / {ex_p:.2e}, "
                f"event times {et_c:.2e} / {et_p:.2e})")
    if len(reg_cli) != round(dur / dt) + 1:
        problem(f"work scenario: sparky-dyn wrote {len(reg_cli)} regular rows")
    r_whole, r_cpu = m_py / m_cli, mc_py / mc_cli
    r_inproc = m_solve / cli_inproc
    wr = md.append
    wr("### 4b. The same with real integration work: a time-varying torque profile")
    wr("")
    wr(f"Section 4's problem is too easy to measure integration (constant acceleration, "
       f"{out.get('sim_py_nfev', '?')} right-hand-side calls): there the comparison is mostly "
       f"Python's start-up. Here the torque follows a profile, T(t) = {w['mean_Nm']} + "
       f"{w['amp_Nm']} sin(2 pi t / {w['period_s']} s) N m at {w['knots']} knots "
       f"({w['dt_knot_s']} s apart, linear interpolation), theta = {w['theta']} rad, "
       f"phi = {w['phi']} rad, from rest, {dur:g} s, samples every {dt} s. The torque crosses the "
       f"start threshold (about 5.2 N m) every period: the object starts, accelerates, "
       f"decelerates, stops and waits, {len(cli_events)} events in all "
       f"({', '.join(k for _, k in cli_events)}). The Python side (bench/sim_model.py "
       f"`--profile`) interpolates the inputs with `np.interp` and evaluates Eq. 13 on every "
       f"call, with terminal events for stop and start, as a user would write it.")
    wr("")
    wr("Commands (each run {0} times, interleaved, medians; the profile is written by "
       "bench/sim_bench.py):".format(reps))
    wr("")
    wr("    " + " ".join(cli_prof_cmd("profile.csv", dur, dt, "cli.csv")).replace(CLI, "build/bin/sparky-dyn"))
    wr("    " + " ".join(py_prof_cmd("profile.csv", dur, dt, "py.csv")).replace(PY, "build/venv-bench/bin/python"))
    wr("")
    wr("| | sparky-dyn simulate | Python + scipy (RK45) |")
    wr("|---|---:|---:|")
    wr(f"| whole process, median wall time | {m_cli * 1e3:.2f} ms | {m_py * 1e3:.1f} ms |")
    wr(f"| whole process, median CPU time | {mc_cli * 1e3:.2f} ms | {mc_py * 1e3:.1f} ms |")
    wr(f"| in process: integration and events (sparky-dyn: CPU of the run with 2 samples less "
       f"CPU of the same command over 10 ms; Python: time inside `solve_ivp`) | "
       f"{cli_inproc * 1e3:.2f} ms | {m_solve * 1e3:.1f} ms |")
    if calls:
        wr(f"| right-hand-side calls | {calls['rhs']} (CVODE Adams; callgrind) | {info['nfev']} |")
        wr(f"| root-function calls (events) | {calls['roots']} | (not counted by scipy) |")
        wr(f"| library evaluations (`sparky_forward`, RHS + roots + samples) | "
           f"{calls['sparky_forward']} | |")
    wr(f"| integrator steps (every segment between events) | {steps_cli} (`-v` summary) | "
       f"{info['steps']} |")
    wr(f"| max abs error in x vs the reference (DOP853, rtol 1e-13) | {ex_c:.2e} m | {ex_p:.2e} m |")
    wr(f"| max abs error in v vs the reference | {ev_c:.2e} m/s | {ev_p:.2e} m/s |")
    wr(f"| largest event time error vs the reference | {et_c:.2e} s | {et_p:.2e} s |")
    wr("")
    line = (f"Whole process: sparky-dyn is **{r_whole:.0f} times** faster in wall time and "
            f"**{r_cpu:.0f} times** in CPU time. In process (integration only): **{r_inproc:.0f} "
            f"times**")
    if calls:
        per_py = m_solve / info["nfev"] * 1e6
        per_cli = cli_inproc / calls["rhs"] * 1e6
        per_ev = cli_inproc / calls["sparky_forward"] * 1e6
        out.update({"work_us_per_rhs_cli": f"{per_cli:.3f}", "work_us_per_rhs_py": f"{per_py:.3f}"})
        line += (f"; per right-hand-side call {per_py:.1f} us in Python (everything inside "
                 f"`solve_ivp` divided by its {info['nfev']} calls) against {per_cli:.2f} us in "
                 f"sparky-dyn (its in-process CPU divided by its {calls['rhs']} calls; "
                 f"{per_ev:.2f} us per library evaluation), a ratio of **{per_py / per_cli:.0f}**. "
                 f"The integrators differ (RK45 needs {info['nfev'] / calls['rhs']:.1f} times as many "
                 f"right-hand-side calls as CVODE's Adams method here), so the per-call ratio is the "
                 f"cost of one Python call against one C call, while the in-process ratio compares "
                 f"the integration work of each tool as it is used, method included")
    wr(line + ". The in-process figure for sparky-dyn is a difference of two CPU times of a few "
       "milliseconds each, so it is rough (getrusage resolution and noise).")
    wr("")


def linear_fit(xs, ys):
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    sxy = sum((x - mx) * (y - my) for x, y in zip(xs, ys))
    c1 = sxy / sxx
    c0 = my - c1 * mx
    ss_res = sum((y - (c0 + c1 * x)) ** 2 for x, y in zip(xs, ys))
    ss_tot = sum((y - my) ** 2 for y in ys)
    return c0, c1, 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0


def sweep_cmd(n_theta, n_torque, fmt=("--format", "csv")):
    """The sweep of sections 5 and 6; fmt: the output options (stdout goes
    to /dev/null in run_timed unless -o is among them)."""
    return [CLI, "sweep", "--params", PARAMS, "--phi", "0.05", "--direction", "forward",
            "--vary", f"theta=0.9:1.4:{n_theta}", "--vary", f"torque=-20:30:{n_torque}", *fmt]


def check_sweep_answers(tmp, n):
    """The contenders give the same answer: the npy file (loaded with numpy)
    has every grid point, the CSV's numbers bit for bit on a small grid, and
    the --stats row's counts and best point on the benchmark grid."""
    import numpy as np  # the venv's (bench/requirements.txt)
    small = os.path.join(tmp, "small.npy")
    subprocess.run(sweep_cmd(7, 9, ("--format", "npy", "-o", small)), check=True)
    txt = subprocess.run(sweep_cmd(7, 9), check=True, capture_output=True, text=True).stdout
    rows = list(csv.reader(io.StringIO(txt)))
    g = np.load(small)
    head = rows[0]
    for i, r in enumerate(rows[1:]):
        for name in g.dtype.names:
            t = r[head.index(name)]
            v = g[name][i]
            if (t == "" and not math.isnan(v)) or (t != "" and float(t) != float(v)):
                raise RuntimeError(f"sweep npy and CSV differ at row {i} {name}: {v!r} vs {t!r}")
    big = os.path.join(tmp, "grid.npy")
    subprocess.run(sweep_cmd(n, n, ("--format", "npy", "-o", big)), check=True)
    st = subprocess.run(sweep_cmd(n, n, ("--stats", "--format", "csv")), check=True, capture_output=True,
                        text=True).stdout
    sr = dict(zip(*list(csv.reader(io.StringIO(st)))))
    g = np.load(big)
    feas = g["feasible"] == 1
    invalid = (g["flag_bits"] & 0x1f00) != 0
    best = int(np.argmax(np.where(feas, g["a"], -np.inf)))
    if (g.shape != (n * n,) or int(feas.sum()) != int(float(sr["feasible"]))
            or int(invalid.sum()) != int(float(sr["invalid"])) or float(sr["best_a"]) != float(g["a"][best])
            or float(sr["best_theta"]) != float(g["theta"][best])):
        raise RuntimeError(f"sweep --stats {sr} disagrees with the npy grid")
    rec = g.dtype.itemsize
    os.unlink(big)
    return int(feas.sum()), rec


def callgrind_split(cmd, tmp):
    """Instructions of cmd (callgrind, deterministic) split by where they
    run: lib/ (the library), cli/ (sparky-dyn's own code), std::to_chars
    (libstdc++, linked statically: the CSV number digits), the rest (libc,
    start-up).
    None if valgrind or callgrind_annotate is missing or fails."""
    cg = os.path.join(tmp, "cg.split")
    try:
        p = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=" + cg] + cmd,
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if p.returncode != 0:
            return None
        a = subprocess.run(["callgrind_annotate", "--threshold=100", "--auto=no", cg], capture_output=True,
                           text=True)
    except OSError:
        return None
    if a.returncode != 0:
        return None
    split = {"total": 0, "lib": 0, "cli": 0, "fmt": 0, "other": 0}
    for line in a.stdout.splitlines():
        m = re.match(r"^\s*([\d,]+)\s+\(\s*[\d.]+%\)\s+(.*)$", line)  # "1,234 ( 5.67%)  file:function [obj]"
        if not m:
            continue
        ir = int(m.group(1).replace(",", ""))
        where = m.group(2)
        if where.startswith("PROGRAM TOTALS"):
            split["total"] = ir
            continue
        src = where.split(":", 1)[0]  # the source file, relative or absolute
        key = ("lib" if src.startswith("lib/src/") or "/lib/src/" in src
               else "cli" if src.startswith("cli/") or "/cli/" in src
               else "fmt" if "libstdc++" in where or "to_chars" in where else "other")
        split[key] += ir
    if os.path.exists(cg):
        os.unlink(cg)
    return split if split["total"] > 0 else None


def bench_sweep(tmp, n, reps, out, md, lib_ns):
    """Section 5: the same grid written as CSV and as npy (to /dev/null and
    to a file), and summarised by --stats (no per-point output: the loop
    around the library alone); interleaved, order rotating, medians of CPU
    time, ratios against --stats."""
    pts = n * n
    npy_file = os.path.join(tmp, "sweep.npy")
    contenders = [
        ("csv", "CSV to /dev/null", ("--format", "csv")),
        ("npy", "npy to /dev/null", ("--format", "npy")),
        ("npy_file", "npy to a file (-o, written whole: temporary file, fsync, rename)",
         ("--format", "npy", "-o", npy_file)),
        ("stats", "`--stats` (one summary row: evaluation and the loop only)", ("--stats", "--format", "csv")),
    ]
    feasible, rec = check_sweep_answers(tmp, n)
    times = {k: ([], []) for k, _, _ in contenders}
    for r in range(reps):
        order = contenders[r % len(contenders):] + contenders[:r % len(contenders)]
        for key, _, fmt in order:
            wl, c, _ = run_timed(sweep_cmd(n, n, fmt))
            times[key][0].append(wl)
            times[key][1].append(c)
    if os.path.exists(npy_file):
        os.unlink(npy_file)
    med = {k: (statistics.median(v[0]), statistics.median(v[1])) for k, v in times.items()}
    # Where the instructions go (deterministic, unlike the times): a 200 x 200 grid under callgrind.
    cgn = min(n, 200)
    split = {} if n < 100 else {  # not in the smoke run (seconds under callgrind)
        k: callgrind_split(sweep_cmd(cgn, cgn, fmt), tmp) for k, _, fmt in contenders if k != "npy_file"}
    rate = {k: pts / med[k][1] if med[k][1] > 0 else math.inf for k in med}
    for k, _, _ in contenders:
        out.update({f"sweep_{k}_wall_s": f"{med[k][0]:.4f}", f"sweep_{k}_cpu_s": f"{med[k][1]:.4f}",
                    f"sweep_{k}_evals_per_cpu_s": f"{rate[k]:.4g}"})
        print(f"sweep {n}x{n} {k}: {med[k][0]:.3f} s wall, {med[k][1]:.3f} s CPU, "
              f"{rate[k]:.3g} evaluations per CPU-second")
    out.update({"sweep_points": str(pts), "sweep_evals_per_cpu_s": f"{rate['npy']:.4g}"})

    def ratio_range(k):
        rs = [a / b for a, b in zip(times[k][1], times["stats"][1]) if b > 0]
        return f"{min(rs):.2f}..{max(rs):.2f}" if rs else "?"

    def verdict(x):
        return "**meets**" if x >= 1e7 else "**misses**"
    w = md.append
    w("## 5. Sweep throughput")
    w("")
    w(f"One grid of {pts} points written four ways; {reps} rounds, the four interleaved in each "
      f"(order rotating), medians; CPU time is the child's user + system time from getrusage, whole "
      f"process (start-up, parameter file, the grid, the output). The command, with the output "
      f"options of each row:")
    w("")
    w("    " + " ".join(sweep_cmd(n, n, ())).replace(CLI, "build/bin/sparky-dyn") + " OUTPUT")
    w("")
    w("| OUTPUT | CPU time | wall | evaluations per second per core | CPU / `--stats` (range) | goal 10 million |")
    w("|---|---:|---:|---:|---:|---|")
    for k, label, fmt in contenders:
        shown = " ".join(fmt).replace(npy_file, "FILE.npy")
        if k in ("csv", "npy"):
            shown += " > /dev/null"
        w(f"| `{shown}`: {label} | {med[k][1]:.3f} s | {med[k][0]:.3f} s | {rate[k]:.3g} | "
          f"{med[k][1] / med['stats'][1]:.2f} ({ratio_range(k)}) | {verdict(rate[k])} |")
    if lib_ns:
        lr = 1e9 / lib_ns
        w(f"| for reference: `sparky_forward` alone in a tight loop over a theta x T grid (grid_d of "
          f"section 1, thread CPU time), what each sweep point cost before the pre-validated model | "
          f"{lib_ns:.1f} ns each | | {lr:.3g} | | {verdict(lr)} |")
    w("")
    meets = [f"`{' '.join(fmt).replace(npy_file, 'FILE.npy')}`" for k, _, fmt in contenders if rate[k] >= 1e7]
    per = {k: 1e9 / rate[k] for k in rate}
    w(f"All four give the same answer (checked before timing: the npy file loaded with numpy equals "
      f"the CSV bit for bit on a small grid, and its feasible count ({feasible}), invalid count and "
      f"best feasible point equal the `--stats` row on this grid). CPU per grid point: CSV "
      f"{per['csv']:.0f} ns, npy {per['npy']:.0f} ns, npy to a file {per['npy_file']:.0f} ns, "
      f"`--stats` {per['stats']:.0f} ns. Writing npy ({rec}-byte records) costs "
      f"{per['npy'] - per['stats']:.0f} ns per point over `--stats`; CSV costs "
      f"{per['csv'] - per['stats']:.0f} ns (the shortest round-trip digits of 8 numbers per row, "
      f"std::to_chars, and the text). The grid has torque as its inner axis, so sweep linearises "
      f"once per theta (`sparky_model_linearize`) and evaluates the row's torques on it 64 at a "
      f"time (`sparky_linear_evaluate_n`: SIMD lanes, AVX2 where the CPU has it, else SSE2, each "
      f"state bit for bit `sparky_linear_evaluate`'s): sparky_forward's results, without its "
      f"per-call parameter check and solve.")
    w("")
    if all(split.get(k) for k in ("csv", "npy", "stats")):
        g = cgn * cgn
        w(f"Where the instructions go (callgrind, deterministic; the same command on a {cgn} x {cgn} "
          f"grid, whole process, per grid point):")
        w("")
        w("| OUTPUT | instructions per point | in the library (lib/) | sparky-dyn (cli/) | "
          "std::to_chars | libc, start-up |")
        w("|---|---:|---:|---:|---:|---:|")
        for k, label, fmt in contenders:
            sp = split.get(k)
            if not sp:
                continue
            t = sp["total"]
            w(f"| {label.split(' (')[0]} | {t / g:.0f} | {sp['lib'] / g:.0f} ({100 * sp['lib'] / t:.0f}%) | "
              f"{sp['cli'] / g:.0f} | {sp['fmt'] / g:.0f} | {sp['other'] / g:.0f} |")
            out[f"sweep_{k}_ir_per_point"] = f"{t / g:.1f}"
            out[f"sweep_{k}_lib_share"] = f"{sp['lib'] / t:.4f}"
        w("")
        st = split["stats"]
        share = st["lib"] / st["total"]
        w(f"`--stats`: {100 * share:.0f}% of its instructions are the library's "
          f"({'library-bound' if share >= 0.8 else 'start-up dominates a grid this small' if g < 10000 else 'not library-bound'}); "
          f"npy adds {(split['npy']['total'] - st['total']) / g:.0f} instructions per point (the record "
          f"copy), CSV {(split['csv']['total'] - st['total']) / g:.0f} (the digits and the text).")
        w("")
    elif split:  # e.g. an AddressSanitizer build, which valgrind cannot run
        w("(Instruction split not available: valgrind's callgrind could not run this sparky-dyn.)")
        w("")
    w(f"Meeting the 10 million evaluations per second per core (whole process, CPU time): "
      f"{', '.join(meets) if meets else 'none of the four in this run'}.")
    w("")


def loglog_slope(xs, ys):
    lx = [math.log(x) for x in xs]
    ly = [math.log(y) for y in ys]
    c0, k, r2 = linear_fit(lx, ly)
    return math.exp(c0), k, r2


def bench_growth(tmp, durations, sizes, reps, out, md, plots, check_linear=True):
    """CPU time (user + system of the child) against size: less disturbed by
    the other jobs on the machine than wall time; wall time is listed too."""
    sim_rows, sweep_rows = [], []
    for d in durations:
        r = [run_timed(cli_sim_cmd(d, 0.01, os.path.join(tmp, "g.csv"))) for _ in range(reps)]
        sim_rows.append((d, statistics.median(x[1] for x in r), statistics.median(x[0] for x in r)))
    for n in sizes:
        r = [run_timed(sweep_cmd(n, n)) for _ in range(reps)]
        sweep_rows.append((n * n, statistics.median(x[1] for x in r),
                           statistics.median(x[0] for x in r)))
    c0s, c1s, r2s = linear_fit([r[0] for r in sim_rows], [r[1] for r in sim_rows])
    c0w, c1w, r2w = linear_fit([r[0] for r in sweep_rows], [r[1] for r in sweep_rows])
    ps = loglog_slope([r[0] for r in sim_rows], [r[1] for r in sim_rows])
    pw = loglog_slope([r[0] for r in sweep_rows], [r[1] for r in sweep_rows])
    out.update({"growth_sim_r2": f"{r2s:.5f}", "growth_sim_s_per_simsec": f"{c1s:.4g}",
                "growth_sim_exponent": f"{ps[1]:.3f}", "growth_sweep_exponent": f"{pw[1]:.3f}",
                "growth_sweep_r2": f"{r2w:.5f}", "growth_sweep_s_per_point": f"{c1w:.4g}"})
    print(f"growth (CPU time): simulate {c0s * 1e3:.1f} ms + {c1s * 1e3:.3f} ms per simulated s "
          f"(R^2 {r2s:.4f}, exponent {ps[1]:.3f}); sweep {c0w * 1e3:.1f} ms + {c1w * 1e9:.0f} ns "
          f"per point (R^2 {r2w:.4f}, exponent {pw[1]:.3f})")
    for k, what in ((ps[1], "simulate"), (pw[1], "sweep")):
        if check_linear and not 0.8 <= k <= 1.2:
            problem(f"{what} time does not grow linearly (exponent {k:.2f})")
    w = md.append
    w("## 6. How cost grows")
    w("")
    w(f"`sparky-dyn simulate` (the scenario of section 4, samples every 0.01 s) over "
      f"{', '.join('%g' % d for d in durations)} simulated seconds, and `sparky-dyn sweep` "
      f"(section 5) over square grids of {', '.join(str(n * n) for n in sizes)} points; whole "
      f"process, median of {reps}. The fits use CPU time (user + system, from getrusage), which "
      f"the other jobs on this machine disturb less than wall time; wall time is listed too.")
    w("")
    w(f"- simulate: CPU time = {c0s * 1e3:.2f} ms + {c1s * 1e3:.4f} ms per simulated second "
      f"(R^2 = {r2s:.4f}); power-law fit exponent {ps[1]:.3f} (1 = linear)")
    w(f"- sweep: CPU time = {c0w * 1e3:.2f} ms + {c1w * 1e9:.1f} ns per grid point "
      f"(R^2 = {r2w:.4f}); power-law fit exponent {pw[1]:.3f}")
    w("")
    w("| simulated s | simulate CPU s | wall s | | grid points | sweep CPU s | wall s |")
    w("|---:|---:|---:|---|---:|---:|---:|")
    for i in range(max(len(sim_rows), len(sweep_rows))):
        a = sim_rows[i] if i < len(sim_rows) else None
        b = sweep_rows[i] if i < len(sweep_rows) else None
        fa = f"| {a[0]:g} | {a[1]:.4f} | {a[2]:.4f} |" if a else "| | | |"
        fb = f" {b[0]} | {b[1]:.4f} | {b[2]:.4f} |" if b else " | | |"
        w(fa + " |" + fb)
    w("")
    if plots:
        png = plot_growth(tmp, sim_rows, sweep_rows, ps, pw, plots)
        w(f"![cost growth]({os.path.basename(png)})")
        w("")
        w(f"Plot: {png} (gnuplot, written by bench/sim_bench.py from the numbers above).")
        w("")


def plot_growth(tmp, sim_rows, sweep_rows, fs, fw, plots):
    d1, d2 = os.path.join(tmp, "sim.dat"), os.path.join(tmp, "sweep.dat")
    with open(d1, "w") as f:
        f.writelines(f"{a} {b} {c}\n" for a, b, c in sim_rows)
    with open(d2, "w") as f:
        f.writelines(f"{a} {b} {c}\n" for a, b, c in sweep_rows)
    png = os.path.join(plots, "growth.png")
    tmp_png = os.path.join(tmp, "growth.png")
    gp = f"""set terminal pngcairo size 1100,450 noenhanced
set output '{tmp_png}'
set multiplot layout 1,2 title 'sparky-dyn: whole-process time against problem size (log-log)'
set logscale xy
set grid
set key top left
set title 'simulate (samples every 0.01 s)'
set xlabel 'simulated duration (s)'
set ylabel 'time (s)'
plot '{d1}' using 1:2 with points pt 7 ps 1.5 title 'CPU time (median)', \\
     '{d1}' using 1:3 with points pt 6 ps 1.5 title 'wall time (median)', \\
     {fs[0]!r} * x**{fs[1]!r} with lines lw 2 title sprintf('fit c n^k to CPU, k = %.3f', {fs[1]!r}), \\
     {sim_rows[-1][1]!r} * (x / {sim_rows[-1][0]!r}) with lines dt 2 lc rgb 'gray40' title 'slope 1 (linear)'
set title 'sweep (theta x torque grid, CSV to /dev/null)'
set xlabel 'grid points'
set ylabel 'time (s)'
plot '{d2}' using 1:2 with points pt 7 ps 1.5 title 'CPU time (median)', \\
     '{d2}' using 1:3 with points pt 6 ps 1.5 title 'wall time (median)', \\
     {fw[0]!r} * x**{fw[1]!r} with lines lw 2 title sprintf('fit c n^k to CPU, k = %.3f', {fw[1]!r}), \\
     {sweep_rows[-1][1]!r} * (x / {sweep_rows[-1][0]!r}) with lines dt 2 lc rgb 'gray40' title 'slope 1 (linear)'
unset multiplot
"""
    gpf = os.path.join(tmp, "growth.gp")
    with open(gpf, "w") as f:
        f.write(gp)
    subprocess.run(["gnuplot", gpf], check=True)
    with open(tmp_png, "rb") as f:
        if f.read(8) != b"\x89PNG\r\n\x1a\n":
            raise RuntimeError("gnuplot did not write a PNG")
    os.replace(tmp_png, png) if os.stat(tmp).st_dev == os.stat(plots).st_dev else \
        (subprocess.run(["cp", tmp_png, png + ".tmp"], check=True), os.replace(png + ".tmp", png))
    return png


def main():
    ap = argparse.ArgumentParser(description="sparky-dyn simulate/sweep benchmarks")
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--out")
    ap.add_argument("--md")
    ap.add_argument("--plots")
    ap.add_argument("--only", choices=["sweep"], help="run section 5 alone (its fragment to --md)")
    ap.add_argument("--eval-kv", default="build/bench/results/eval.kv",
                    help="bench_eval output, for the library-alone grid figure")
    a = ap.parse_args()
    out, md = {}, []
    lib_ns = None
    if os.path.exists(a.eval_kv) and not a.smoke:
        with open(a.eval_kv) as f:
            for line in f:
                if line.startswith("ns_grid_d "):
                    lib_ns = float(line.split()[1])
    p = sim_model.load_params(PARAMS)
    with tempfile.TemporaryDirectory() as tmp:
        try:
            check_eval(lambda th, ph, T: sim_model.Model(p, th, ph, T), out)
            if a.only == "sweep":
                bench_sweep(tmp, 20 if a.smoke else 1000, 1 if a.smoke else 5, out, md, lib_ns)
            elif a.smoke:
                bench_simulate(tmp, 1, out, md)
                bench_work(tmp, 1, out, md, True)
                bench_sweep(tmp, 20, 1, out, md, None)
                bench_growth(tmp, [1, 2, 4], [10, 20, 40], 1, out, md, None, check_linear=False)
            else:
                bench_simulate(tmp, 11, out, md)
                bench_work(tmp, 7, out, md, False)
                bench_sweep(tmp, 1000, 5, out, md, lib_ns)
                bench_growth(tmp, [10, 30, 100, 300, 1000], [100, 200, 400, 700, 1000], 3, out,
                             md, a.plots)
        except (RuntimeError, subprocess.CalledProcessError, OSError, KeyError, ValueError,
                StopIteration) as e:
            problem(f"{type(e).__name__}: {e}")
    if a.out:
        with open(a.out, "w") as f:
            f.writelines(f"{k} {v}\n" for k, v in out.items())
    if a.md:
        with open(a.md, "w") as f:
            f.write("\n".join(md) + "\n")
    print(f"sim_bench: {'ok' if not problems else 'FAILED'} ({len(problems)} problem(s))")
    return 0 if not problems else 1


if __name__ == "__main__":
    sys.exit(main())
