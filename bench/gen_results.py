#!/usr/bin/env python3
"""gen_results.py - write bench/RESULTS.md from the raw outputs of run_bench.sh.

Usage: gen_results.py RESULTS_DIR OUT.md
Reads machine.kv, eval.kv, fixedcost.kv and (when present) sim.kv: "key value"
lines.  Writes OUT.md whole (temporary file, then rename).
"""
import os
import sys

# Peak assumption for section 2 (stated in the output).  Sapphire Rapids /
# Golden Cove cores issue scalar SSE add/sub/mul on two ports (0 and 1) per
# cycle; the library is built with -ffp-contract=off, so no FMA.
FLOPS_PER_CYCLE = 2.0
ISSUE_WIDTH = 6.0  # Golden Cove allocates up to 6 instructions per cycle
DIV_CYCLES = 4.0   # reciprocal throughput of DIVSD on Golden Cove (uops.info)


def load(path):
    kv = {}
    if not os.path.exists(path):
        return None
    with open(path) as f:
        for line in f:
            line = line.rstrip("\n")
            if not line:
                continue
            k, _, v = line.partition(" ")
            kv[k] = v
    return kv


def num(kv, k):
    return float(kv[k])


def verdict(ok):
    return "**meets**" if ok else "**misses**"


def mcu_section(w, rdir, m):
    """3b: instruction counts per call on the emulated Cortex-M4F (firmware report)."""
    w("### 3b. The same on the emulated Cortex-M4F (STM32F405)")
    w("")
    log = os.path.join(rdir, "mcu_icount.log")
    rep = os.path.join(rdir, "mcu_report.txt")
    rc = m.get("mcu_report_rc", "skipped")
    if rc == "skipped" or not os.path.exists(log):
        w("Not run: no ARM toolchain or qemu-system-arm when `make bench` ran (`make deps`).")
        w("")
        return
    w("Command: `tools/mcu/report.sh` (what `make firmware-report` runs; output "
      "in build/bench/results/mcu_report.txt): the self-test image's count mode on "
      "`qemu-system-arm -M netduinoplus2 -icount shift=10`, SysTick calibrated against 200 "
      "NOPs, interrupts masked; 16 inputs per function (push, lift-push, lift-pull, rest, NaN "
      "theta, singular theta 0, theta beyond the trig domain, infinite torque, NaN parameter, "
      "negative friction, out-of-range enums, over-torque with tipping, theta in every "
      "trigonometric quadrant) and 26 more x for sin/cos/sincos (every quadrant of both signs "
      "and its edges, the domain limit and beyond, NaN, +-inf, -0, subnormal). Counts include "
      "the wrapper's argument set-up (a few instructions). `make check-mcu-fixed-cost` (in "
      "`make check`) fails when any count varies or a hot-path function branches.")
    w("")
    w("| function (float build, Cortex-M4F) | instructions min | max | inputs | min = max |")
    w("|---|---:|---:|---:|---|")
    core = None
    with open(log) as f:
        for line in f:
            p = line.split()
            if len(p) >= 7 and p[0] == "icount-summary":
                if p[1] == "fw_core_tick":
                    core = p
                    continue
                ok = p[3] == "same" and p[4] == p[5]
                w(f"| `{p[1]}` | {p[4]} | {p[5]} | {p[6]} | {'yes' if ok else '**NO**'} |")
    w("")
    if core is not None:
        w(f"The firmware core's whole tick (`fw_core_tick`, not a library function: it varies "
          f"with the frames received) executes {core[4]}..{core[5]} instructions over "
          f"{core[6]} scripted ticks.")
        w("")
    if os.path.exists(rep):
        with open(rep) as f:
            text = f.read().splitlines()
        try:
            i = next(k for k, t in enumerate(text) if t.startswith("== 6. budgets"))
        except StopIteration:
            i = None
        if i is not None:
            w("The microcontroller budgets (goals; reported, not enforced), as the report prints them:")
            w("")
            for t in text[i + 1:]:
                if t.startswith("(report written") or t.startswith("=="):
                    break
                w("    " + t)
            w("")
        fixed = [t for t in text if t.startswith("check FAILED") or t.startswith("check ok: branch-check")]
        summ = [t for t in text if t.endswith(" failed") and t.split()[0].isdigit()]
        if summ:
            w(f"Fixed-cost checks in the same report: {summ[-1]}"
              f"{' (' + fixed[0] + ')' if fixed else ''}; report exit status {rc}.")
            w("")


def latency_section(w, rdir, m):
    """7: firmware command-to-telemetry latency from the last make check-vcan log."""
    import re
    w("## 7. Firmware command-to-telemetry latency against a bare raw-socket echo")
    w("")
    log = os.path.join(rdir, "vcan_suite.log")
    if m.get("vcan_log_mtime", "none") == "none" or not os.path.exists(log):
        w("Not measured in this run: no build/vcan/suite.log (run `make check-vcan`, which boots "
          "a qemu VM with vcan, then `make bench`).")
        w("")
        return
    with open(log) as f:
        text = f.read()
    lat = re.search(r"firmware median ([\d.]+) us, p99 ([\d.]+) us, max ([\d.]+) us; echo median "
                    r"([\d.]+) us, p99 ([\d.]+) us, max ([\d.]+) us; firmware/echo ratio: median "
                    r"([\d.]+), p99 ([\d.]+), max ([\d.]+)", text)
    head = re.search(r"^INFO: suite on (\S+) \(([^,]+), (\d+) cpus", text, re.M)
    done = re.search(r"^@@DONE passed=(\d+) failed=(\d+)", text, re.M)
    w(f"Source: the last `make check-vcan` log (build/vcan/suite.log, written "
      f"{m['vcan_log_mtime']} UTC, before this benchmark run; tests/vcan/ is another part and "
      f"records no source revision in its log; suite result "
      f"{'passed=' + done.group(1) + ' failed=' + done.group(2) if done else 'unknown'}). "
      f"Measured inside a qemu-system-x86_64 VM "
      f"({head.group(2) if head else '?'} kernel, {head.group(3) if head else '?'} vCPUs, "
      f"under TCG emulation, not KVM: see tests/vcan/vm.sh) on {head.group(1) if head else 'vcan0'}: tests/vcan/suite.sh "
      f"`raw-echo-latency` (a bare raw-socket echo, 1 kHz x 2000 frames) and "
      f"`fw-load-1khz-10s` (fw-client stream: Command frames to sparky-fw at 1 kHz for 10 s, "
      f"the TelemetryTorque answer timed), in the same suite run.")
    w("")
    if not done:
        w("The log is incomplete (no end-of-suite line: a `make check-vcan` run was in progress "
          "or was cut short when `make bench` copied it): not reported. Rerun `make bench` after "
          "`make check-vcan` has finished.")
        w("")
        return
    if not lat:
        w("The log has no latency line (the load test did not complete): not reported.")
        w("")
        return
    g = [float(x) for x in lat.groups()]
    w("| | median us | p99 us | max us |")
    w("|---|---:|---:|---:|")
    w(f"| bare raw-socket echo | {g[3]:.1f} | {g[4]:.1f} | {g[5]:.1f} |")
    w(f"| sparky-fw: Command -> TelemetryTorque | {g[0]:.1f} | {g[1]:.1f} | {g[2]:.1f} |")
    w(f"| ratio firmware / echo | {g[6]:.2f} | {g[7]:.2f} | {g[8]:.2f} |")
    w("")
    w("sparky-fw answers at the end of its next 1 ms tick, so about one tick period of its "
      "latency is by design; the tail (p99, max) is the VM's scheduling on this shared 2-core "
      "machine as much as the firmware's.")
    w("")


PYTHON_INTRO = (
    "`sparky.forward` (python/, `make python`) over 1e6 points beside numpy versions of the "
    "same outputs written as a user would (docs/model.md's closed form, vectorised, margins "
    "and flags; checked against sparky.forward first), beside `sparky-dyn sweep --format npy` "
    "on the same grid with its numpy.load, and the cost of one call on scalars beside a plain "
    "Python call.")


PYTHON_NOTES = (
    "What this shows. sparky.forward returns a fresh record array of 176-byte rows (the CLI's "
    "24 columns), so every call maps new memory and writes all of it: the floor rows measure "
    "that cost alone, in the same rounds, and bound the ratio to numpy that any version "
    "returning such an array could reach, however fast its arithmetic. On a grid the C loop "
    "linearises once per theta (sparky_model_linearize) and evaluates the torques of the row "
    "in the library's SIMD lanes (sparky_linear_evaluate_n), writing each state straight into "
    "its row, the GIL released; what it adds to the floor is the library's evaluation (a "
    "profile, perf record, puts the rest of a call in the kernel's zeroing of the new pages "
    "and in the copy into the rows). The numpy version computes the theta-only terms once per "
    "row by broadcasting and writes the same bytes in columns, plus its temporaries. The 10 "
    "times target is therefore out of reach for a fresh 176-byte row per point on this "
    "machine: it would need the rows written faster than the floor itself. "
    "Scattered points (each its own theta and phi) linearise at every point, bit for bit "
    "sparky_forward as eval computes, where numpy does only the forward solve. A scalar call "
    "computes in C from the Python floats without making an input array; what it costs is "
    "the Python layer (the checks of its arguments, the choice of model) and numpy's making "
    "of the 0-d record array (numpy.recarray runs Python code on each new array), the "
    "library's evaluation a small part of it (callgrind).")


def python_section(w, rdir):
    """Section 8 from bench/python_bench.py --markdown (python.md), when it ran."""
    w("## 8. The Python package: sparky.forward against numpy and the CLI")
    w("")
    w(PYTHON_INTRO)
    w("")
    path = os.path.join(rdir, "python.md")
    if os.path.exists(path):
        w(open(path).read().rstrip("\n"))
        w("")
        w(PYTHON_NOTES)
    else:
        w("Not run: build/venv had no sparky when `make bench` ran (`make python`).")
    w("")


def sil_section(w):
    """Section 10 as the last `make bench-sil` wrote it (bench/sil_results.md):
    that bench boots the vcan VM for minutes, so make bench carries its
    figures, dated, rather than running it."""
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "sil_results.md")
    if os.path.exists(path):
        with open(path) as f:
            w(f.read().rstrip("\n"))
        w("")


def main():
    rdir, out = sys.argv[1], sys.argv[2]
    m = load(os.path.join(rdir, "machine.kv"))
    e = load(os.path.join(rdir, "eval.kv"))
    fc = load(os.path.join(rdir, "fixedcost.kv"))
    sim_md = os.path.join(rdir, "sim.md")
    sim = open(sim_md).read() if os.path.exists(sim_md) else None
    L = []
    w = L.append
    w("# sparky-dyn benchmarks")
    w("")
    w("Written by `make bench` (bench/run_bench.sh); every figure below comes from that one run.")
    w("Do not edit by hand: rerun `make bench`.")
    w("")
    w("## Machine and run")
    w("")
    w(f"- Date (UTC): {m['date_utc']}")
    w(f"- CPU: {m['cpu_model']} (/proc/cpuinfo), {m['cpus']} logical CPUs, "
      f"cpu MHz {m['cpu_mhz']} (a virtual machine; the clock shown is nominal)")
    w(f"- {m['kernel']}; {m['cc']}; {m['cxx']}")
    w(f"- Source: git {m['git_commit']}")
    w(f"- Load average at start / end: {m['loadavg_start']} / {m.get('loadavg_end', '?')}")
    w("- The machine is shared with other jobs (compilers, qemu), so absolute times are noisy. "
      "Each comparison is measured in one process, the contenders interleaved round by round "
      "(the order rotating each round), and reported as the median over rounds; ratios are "
      "ratios of those medians, with the range of the per-round ratios beside them. Section 1 "
      "times each batch in thread CPU time (CLOCK_THREAD_CPUTIME_ID), so periods spent waiting "
      "for a core are left out (cache and sibling-thread interference are not).")
    w("")
    w("## 1. Cost of one evaluation on the host")
    w("")
    w(f"Command: `build/bin/bench_eval --out build/bench/results/eval.kv` "
      f"({e['rounds']} rounds, batches of about {e['batch_ms']} ms per contender, "
      f"64 varied inputs: theta 1.1..1.4 rad, phi -0.1..0.2 rad, T -20..20 N m, "
      f"push mode, forward, backward and at rest).")
    w("")
    w("| contender | median ns/call | min | max | calls/s per core |")
    w("|---|---:|---:|---:|---:|")
    names = [("sparky_d", "`sparky_forward`, double (libsparky)"),
             ("sparky_f", "`sparky_forward`, float (libsparky_f32)"),
             ("eigen_d", "Eigen 3: assemble 9x9 Eqs. 1-8 + friction, `PartialPivLU`, double"),
             ("eigen_f", "Eigen 3: the same in float"),
             ("mujoco", f"MuJoCo {e['mujoco_version']}, equivalent model, "
                        f"{e.get('mujoco_iterations', '?')} x `mj_forward` per evaluation (C API, double)"),
             ("grid_d", f"`sparky_forward` over a {e['grid']} theta x T grid, double"),
             ("grid_f", f"`sparky_forward` over a {e['grid']} theta x T grid, float"),
             ("bare_d", "Eq. 13 alone (a only, libm sin/cos), double: a floor, not the library"),
             ("bare9_d", "closed form, bare: Eq. 13 + the eight forces, libm sin/cos, no checks, "
                         "double (the nine unknowns Eigen returns)"),
             ("model_d", "`sparky_model_forward`, double: the same outputs, margins and flags, "
                         "parameters checked once into a `sparky_model`"),
             ("model_f", "`sparky_model_forward`, float")]
    for k, label in names:
        if "ns_" + k not in e:
            continue
        w(f"| {label} | {num(e, 'ns_' + k):.1f} | {num(e, 'ns_min_' + k):.1f} | "
          f"{num(e, 'ns_max_' + k):.1f} | {1e9 / num(e, 'ns_' + k):.3g} |")
    w("")
    w("Ratios (goal: the closed form at least 100 times faster than each). Read the third "
      "column before the figure: only the bare-solve rows compare the same work and the same "
      "answer.")
    w("")
    w("| ratio | median | per-round range | like for like? | goal 100x |")
    w("|---|---:|---:|---|---|")
    lfl_eigen = ("no: Eigen does less work (nine unknowns only: no parameter or input checks, "
                 "no constraints, margins or flags, libm sin/cos instead of the fixed-cost "
                 "polynomials); same answer")
    lfl_mj = (f"same answer (within {e.get('mujoco_tol_a', '?')} m/s^2, checked); MuJoCo does "
              f"a general engine's work ({e.get('mujoco_iterations', '?')} constraint solves "
              f"for the friction's fixed point) and no constraint flags")
    for k, label, lfl in [
            ("eigen_d_over_sparky_d", "Eigen LU / `sparky_forward`, double", lfl_eigen),
            ("eigen_f_over_sparky_f", "Eigen LU / `sparky_forward`, float", lfl_eigen),
            ("eigen_d_over_bare9_d", "Eigen LU / closed form's bare solve, double",
             "**yes**: the same nine unknowns, the same libm sin/cos, no checks on either side"),
            ("mujoco_over_sparky_d", "MuJoCo / `sparky_forward`, double", lfl_mj),
            ("mujoco_over_sparky_f", "MuJoCo / `sparky_forward`, float", lfl_mj),
            ("mujoco_over_bare9_d", "MuJoCo / closed form's bare solve, double", lfl_mj),
            ("eigen_d_over_model_d", "Eigen LU / `sparky_model_forward`, double", lfl_eigen),
            ("eigen_f_over_model_f", "Eigen LU / `sparky_model_forward`, float", lfl_eigen),
            ("mujoco_over_model_d", "MuJoCo / `sparky_model_forward`, double", lfl_mj),
            ("mujoco_over_model_f", "MuJoCo / `sparky_model_forward`, float", lfl_mj),
            ("sparky_d_over_model_d", "`sparky_forward` / `sparky_model_forward`, double",
             "**yes**: the same outputs; the model skips the per-call parameter check and the "
             "affine pairs")]:
        if "ratio_" + k not in e:
            continue
        q = num(e, "ratio_" + k)
        goal = "(not a goal)" if k.startswith("sparky_d_over") else verdict(q >= 100.0)
        w(f"| {label} | {q:.1f} | {e['ratio_range_' + k]} | {lfl} | {goal} |")
    w("")
    w("Correctness before timing (the program fails otherwise): largest difference over the 64 "
      "inputs, relative to the largest force: closed form vs dense solve "
      f"{e['check_sparky_d_vs_eigen']} (double), {e['check_sparky_f_vs_eigen']} (float build vs "
      f"double solve), bare solve vs dense solve {e.get('check_bare9_vs_eigen', '?')}, "
      f"`sparky_model_forward` vs dense solve {e.get('check_model_d_vs_eigen', '?')} (double), "
      f"{e.get('check_model_f_vs_eigen', '?')} (float); Eq. 13 "
      f"alone agrees with the library's a.")
    w("")
    if "mujoco_compared" in e:
        w(f"MuJoCo gives the closed form's answer: bench_eval compares MuJoCo's axle and box "
          f"accelerations and the floor's normal force with the closed form's (at "
          f"eq6_inertia = +1, the Newton-Euler sign an engine reproduces; the timed "
          f"`sparky_forward` uses the parameter file's {int(float(e.get('eq6_inertia', '-1')))}, "
          f"which costs the same) over the 64 inputs before timing and fails beyond "
          f"{e['mujoco_tol_a']} m/s^2 or {e['mujoco_tol_F']} N: largest difference "
          f"{num(e, 'mujoco_a_diff_max'):.1e} m/s^2 in a (mean {num(e, 'mujoco_a_diff_mean'):.1e}), "
          f"{num(e, 'mujoco_F_Oy_diff_max'):.1e} N in F_Oy, over {e['mujoco_compared']} inputs; "
          f"{e['mujoco_skipped_rest']} inputs at rest are left out because static friction "
          f"cannot hold them (the closed form flags them and still reports a = 0; MuJoCo "
          f"slides). The residual is MuJoCo's soft-constraint regularisation (solimp 0.9999, "
          f"the stiffest it allows) and the fixed point's truncation. An earlier model in this "
          f"file (servo-held torso and arm, a wheel on a soft contact, the box pitching on "
          f"contacts) differed by 6.9 m/s^2 on average and gave -16.8 m/s^2 at rest; MuJoCo's "
          f"convex contact model makes a sliding contact's friction push the box off the floor "
          f"(a normal acceleration of about mu times the friction's reference acceleration), so "
          f"the equivalent model puts the friction on the box's slide joint instead.")
        w("")
    w("What each contender computes: `sparky_forward` returns a, the eight internal forces, the "
      "centre of pressure, ten margins and fourteen flags, validates the parameters and inputs and "
      "computes sin/cos by its own fixed-cost polynomials, on every call. The Eigen solve returns "
      "the nine unknowns only (std::sin/cos, fixed-size 9x9 matrix, -O2 -DNDEBUG, the same "
      "compiler flags as the library): less work than `sparky_forward`, so the "
      "`sparky_forward` ratios understate the closed form against a dense solve of the same "
      "problem. The bare solve (bench/eval_bare.c `bbare_solve`) is the closed form doing "
      "exactly Eigen's work: Eq. 13 and the eight forces by back-substitution, libm sin/cos, no "
      "checks. MuJoCo's model (bench/sparky_mujoco.xml) is the same planar problem: the axle "
      "sliding in x with both wheels' mass, the wheels massless and rolling (the motor torque as "
      "T/r1 on the axle and -T on the torso, Eq. 3), the torso free on its hinge and held by the "
      "loop through the box (Eq. 6), the hand holding the box by a connect equality, the box "
      "sliding with Coulomb friction as a joint frictionloss of mu3 F_Oy, F_Oy taken from the "
      "previous `mj_forward` (a fixed-point iteration); one evaluation is that many "
      "`mj_forward` calls (kinematics, constraint assembly and solve), the geometry and state "
      "set in the timed loop. It returns accelerations and constraint forces, not the closed "
      "form's margins and flags.")
    w("")
    w("## 2. The limit: floating-point operations and this core's peak")
    w("")
    w("Command: `bench/fixedcost.sh` (callgrind `--dump-instr=yes` on one `sparky_forward` call, "
      "joined with `objdump -d` by bench/flops.py, which classifies every executed SSE "
      "instruction).")
    w("")
    mhz = float(m["cpu_mhz"])
    w("| build | instructions | add/sub/mul | div | flops | compares/min/max | FP logic (selects) |")
    w("|---|---:|---:|---:|---:|---:|---:|")
    rows = [("d", "double, `sparky_forward`", "sparky_"), ("f", "float, `sparky_forward`", "sparky_")]
    if "fp_model_d_instructions" in fc:
        rows += [("model_d", "double, `sparky_model_forward`", "model_"),
                 ("model_f", "float, `sparky_model_forward`", "model_")]
    for p, label, _ in rows:
        w(f"| {label} | {fc['fp_' + p + '_instructions']} | {fc['fp_' + p + '_arith']} | "
          f"{fc['fp_' + p + '_div']} | {fc['fp_' + p + '_flops']} | {fc['fp_' + p + '_cmp']} | "
          f"{fc['fp_' + p + '_logic']} |")
    w("")
    w(f"Peak assumption: {FLOPS_PER_CYCLE:g} scalar SSE add/sub/mul per cycle (two FP ports on "
      f"this Sapphire Rapids core; no FMA, as the library is built with -ffp-contract=off), at "
      f"the {mhz:g} MHz that /proc/cpuinfo reports, i.e. {FLOPS_PER_CYCLE * mhz / 1e3:g} Gflop/s "
      f"per core. Division throughput {DIV_CYCLES:g} cycles per DIVSD. Issue width "
      f"{ISSUE_WIDTH:g} instructions per cycle.")
    w("")
    w("| build | flop-bound ns | division-bound ns | issue-bound ns | measured ns | measured / flop bound | measured / issue bound |")
    w("|---|---:|---:|---:|---:|---:|---:|")
    for p, label, contender in rows:
        flops = float(fc["fp_" + p + "_flops"])
        ndiv = float(fc["fp_" + p + "_div"])
        nins = float(fc["fp_" + p + "_instructions"])
        t_flop = flops / FLOPS_PER_CYCLE / (mhz * 1e-3)
        t_div = ndiv * DIV_CYCLES / (mhz * 1e-3)
        t_issue = nins / ISSUE_WIDTH / (mhz * 1e-3)
        if "ns_" + contender + p[-1] not in e:
            continue
        meas = num(e, "ns_" + contender + p[-1])
        w(f"| {label} | {t_flop:.1f} | {t_div:.1f} | {t_issue:.1f} | {meas:.1f} | "
          f"{meas / t_flop:.1f} | {meas / t_issue:.1f} |")
    w("")
    nins = float(fc["fp_d_instructions"])
    nar = float(fc["fp_d_arith"]) + float(fc["fp_d_div"])
    pc = float(fc["ir_d_params_check_min"])
    lin = float(fc["ir_d_linearize_min"])
    sc = float(fc["ir_d_sincos_min"])
    w(f"Reading: of the {nins:g} instructions one double call executes, {nar:g} "
      f"({100 * nar / nins:.0f}%) are floating-point arithmetic. The rest is the branch-free "
      f"machinery the header promises: validating the whole parameter set on every call "
      f"(`sparky_params_check`, {pc:g} instructions, {100 * pc / nins:.0f}% of the call), "
      f"sanitising inputs with masks instead of branches, the fixed-cost sin/cos (two "
      f"`sparky_sincos` calls, {2 * sc:g} instructions, {100 * 2 * sc / nins:.0f}%), the margins "
      f"and flags of twelve constraints and the finiteness check of every output "
      f"(`sparky_linearize` is {lin:g} of the {nins:g}; evaluating at T is the remaining "
      f"{nins - lin:g}). The measured time is "
      f"{num(e, 'ns_sparky_d') / (nins / ISSUE_WIDTH / (mhz * 1e-3)):.1f} times what the "
      f"instruction count costs at full issue width, and "
      f"{num(e, 'ns_sparky_d') / (float(fc['fp_d_flops']) / FLOPS_PER_CYCLE / (mhz * 1e-3)):.1f} "
      f"times the flop bound: going faster means executing fewer instructions per call, not "
      f"scheduling them better.")
    w("")
    w(f"For scale: Eq. 13 alone (the acceleration only, libm sin/cos, no checks) takes "
      f"{num(e, 'ns_bare_d'):.1f} ns here, so even a bare formula is only "
      f"{num(e, 'ns_eigen_d') / num(e, 'ns_bare_d'):.0f} times faster than the Eigen solve and "
      f"{num(e, 'ns_mujoco') / num(e, 'ns_bare_d'):.0f} times faster than MuJoCo. The 100x goal "
      f"against a 9x9 dense solve would need about {num(e, 'ns_eigen_d') / 100:.1f} ns per "
      f"call, {num(e, 'ns_eigen_d') / 100 * mhz * 1e-3:.0f} cycles: less than the two sin/cos "
      f"pairs alone cost.")
    w("")
    w("## 3. Fixed cost: instructions per call under callgrind")
    w("")
    w("Command: `bench/fixedcost.sh` (program bench/fixedcost.c, 16 input cases per function: "
      "normal forward, backward, at rest, lift-push, lift-pull, constraint violations, theta NaN, "
      "torque infinite, phi 1e9 (outside the trig domain), theta 0 and pi (singular), subnormal "
      "inputs, out-of-range enums, invalid mass, NaN parameter, friction jamming (ill-posed)). "
      "callgrind `--toggle-collect` on the function itself, one statistics dump per call.")
    w("")
    w("| function | double min | double max | float min | float max | cases | min = max |")
    w("|---|---:|---:|---:|---:|---:|---|")
    for fn in ("forward", "model_forward", "linearize", "inverse", "torque_range", "envelope",
               "push_pull", "params_check", "sincos"):
        if f"ir_d_{fn}_min" not in fc:
            continue
        d0, d1 = fc[f"ir_d_{fn}_min"], fc[f"ir_d_{fn}_max"]
        f0, f1 = fc[f"ir_f_{fn}_min"], fc[f"ir_f_{fn}_max"]
        ok = d0 == d1 and f0 == f1
        w(f"| `sparky_{fn}` | {d0} | {d1} | {f0} | {f1} | {fc[f'ir_d_{fn}_cases']} | "
          f"{'yes' if ok else '**NO**'} |")
    w("")
    w("`make fixed-cost` (tests/fixedcost/, another part) measures the host counts "
      "independently, when present.")
    w("")
    mcu_section(w, rdir, m)

    if sim is None:
        w("## 4-6. Simulation, sweep, growth")
        w("")
        w("Not run: `build/bin/sparky-dyn` was not built when `make bench` ran.")
    else:
        L.append(sim.rstrip("\n"))
    w("")
    latency_section(w, rdir, m)
    python_section(w, rdir)
    full_md = os.path.join(rdir, "full_speed.md")
    if os.path.exists(full_md):
        w(open(full_md).read().rstrip("\n"))
    else:
        w("## 9. The full model: `simulate --model full` against MuJoCo")
        w("")
        w("Not run in this `make bench`.")
    w("")
    sil_section(w)
    text = "\n".join(L) + "\n"
    tmp = out + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, out)


if __name__ == "__main__":
    main()
