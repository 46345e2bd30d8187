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
             ("mujoco", f"MuJoCo {e['mujoco_version']} `mj_forward` (C API, double)"),
             ("grid_d", f"`sparky_forward` over a {e['grid']} theta x T grid, double"),
             ("grid_f", f"`sparky_forward` over a {e['grid']} theta x T grid, float"),
             ("bare_d", "Eq. 13 alone (a only, libm sin/cos), double: a floor, not the library")]
    for k, label in names:
        w(f"| {label} | {num(e, 'ns_' + k):.1f} | {num(e, 'ns_min_' + k):.1f} | "
          f"{num(e, 'ns_max_' + k):.1f} | {1e9 / num(e, 'ns_' + k):.3g} |")
    w("")
    w("Ratios (goal: the closed form at least 100 times faster than each):")
    w("")
    w("| ratio | median | per-round range | goal 100x |")
    w("|---|---:|---:|---|")
    for k, label in [("eigen_d_over_sparky_d", "Eigen LU / closed form, double"),
                     ("eigen_f_over_sparky_f", "Eigen LU / closed form, float"),
                     ("mujoco_over_sparky_d", "MuJoCo / closed form, double"),
                     ("mujoco_over_sparky_f", "MuJoCo / closed form, float")]:
        q = num(e, "ratio_" + k)
        w(f"| {label} | {q:.1f} | {e['ratio_range_' + k]} | {verdict(q >= 100.0)} |")
    w("")
    w("Correctness before timing (the program fails otherwise): largest difference over the 64 "
      "inputs, relative to the largest force: closed form vs dense solve "
      f"{e['check_sparky_d_vs_eigen']} (double), {e['check_sparky_f_vs_eigen']} (float build vs "
      f"double solve); Eq. 13 alone agrees with the library's a. MuJoCo finds {e['mujoco_contacts']} "
      "contacts per call (wheel on floor, box on floor at its corners, hand on box).")
    w("")
    w("What each contender computes: `sparky_forward` returns a, the eight internal forces, the "
      "centre of pressure, ten margins and fourteen flags, validates the parameters and inputs and "
      "computes sin/cos by its own fixed-cost polynomials, on every call. The Eigen solve returns "
      "the nine unknowns only (std::sin/cos, fixed-size 9x9 matrix, -O2 -DNDEBUG, the same "
      "compiler flags as the library). MuJoCo's model (bench/sparky_mujoco.xml) is the planar "
      "robot a user would write for a general engine: base sliding in x and z, wheel hinge driven "
      "by the torque, torso and arm hinges held at phi and theta by position servos, box sliding "
      "and pitching on the floor with Coulomb friction; one `mj_forward` call "
      "(kinematics, collision, constraint solve) per evaluation, the state set in the timed loop.")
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
    for p, label in (("d", "double"), ("f", "float")):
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
    for p, label in (("d", "double"), ("f", "float")):
        flops = float(fc["fp_" + p + "_flops"])
        ndiv = float(fc["fp_" + p + "_div"])
        nins = float(fc["fp_" + p + "_instructions"])
        t_flop = flops / FLOPS_PER_CYCLE / (mhz * 1e-3)
        t_div = ndiv * DIV_CYCLES / (mhz * 1e-3)
        t_issue = nins / ISSUE_WIDTH / (mhz * 1e-3)
        meas = num(e, "ns_sparky_" + p)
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
    for fn in ("forward", "linearize", "inverse", "torque_range", "envelope", "push_pull",
               "params_check", "sincos"):
        d0, d1 = fc[f"ir_d_{fn}_min"], fc[f"ir_d_{fn}_max"]
        f0, f1 = fc[f"ir_f_{fn}_min"], fc[f"ir_f_{fn}_max"]
        ok = d0 == d1 and f0 == f1
        w(f"| `sparky_{fn}` | {d0} | {d1} | {f0} | {f1} | {fc[f'ir_d_{fn}_cases']} | "
          f"{'yes' if ok else '**NO**'} |")
    w("")
    w("The same is measured on the emulated Cortex-M4F by the [mcu] part once it lands (not in "
      "this file). `make fixed-cost` (tests/fixedcost/, another part) measures the host counts "
      "independently, when present.")
    w("")
    if sim is None:
        w("## 4-6. Simulation, sweep, growth")
        w("")
        w("Not run: `build/bin/sparky-dyn` was not built when `make bench` ran.")
    else:
        L.append(sim.rstrip("\n"))
    w("")
    text = "\n".join(L) + "\n"
    tmp = out + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, out)


if __name__ == "__main__":
    main()
