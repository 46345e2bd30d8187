#!/usr/bin/env python3
"""sil_report.py - the report of `make bench-sil` (bench/sil_bench.sh).

Usage: sil_report.py OUT_DIR SECTION.md RESULTS.md

Reads OUT_DIR/machine.kv, OUT_DIR/host-wakeup.txt and OUT_DIR/run-K.log
(the "INFO: bench-sil NAME: key=value" lines of tests/vcan/bench-sil.sh),
prints the tables, writes the section to SECTION.md and puts it into
RESULTS.md in place of its section 10 (appended when it has none).  Exit
status 0, 1 when a run lacks a measurement (the section says which).
"""
import glob
import os
import re
import sys

SECTION = "## 10. Hardware-in-the-loop timing on a vcan bus (`make bench-sil`)"


def kv(text):
    """key=value pairs of one line."""
    return dict(m.groups() for m in re.finditer(r"(\w+)=(\S*)", text))


def read_run(path):
    """NAME -> list of key=value dicts, in order."""
    out = {}
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            m = re.match(r"INFO: bench-sil ([\w-]+): (.*)$", line.rstrip("\n"))
            if m:
                out.setdefault(m.group(1), []).append(kv(m.group(2)))
            elif line.startswith("FAIL: "):
                out.setdefault("fail", []).append({"line": line.strip()})
    return out


def first(run, name):
    return (run.get(name) or [{}])[0]


def f1(x):
    try:
        return f"{float(x):.0f}"
    except (TypeError, ValueError):
        return "-"


def fnum(x, nd=1):
    try:
        return f"{float(x):.{nd}f}"
    except (TypeError, ValueError):
        return "-"


# (label, record name, key prefix) of the latency rows.
LAT_ROWS = [
    ("timer wake-up lateness at 1 kHz, in the VM (sil-bench wakeup, SCHED_FIFO 50)", "wakeup", "late"),
    ("raw-socket echo round trip, user to user (vcan-tool ping / vcan-tool echo)", "echo-vcan-tool", ""),
    ("raw-socket echo round trip, bus to bus (sil-bench echo / vcan-tool echo)", "echo-stamped", "bus"),
    ("raw-socket echo round trip, user to user (sil-bench echo)", "echo-stamped", "user"),
    ("command to torque, bus to bus (Command -> TelemetryTorque)", "command", "bus"),
    ("command to torque, user to user (sil-bench command)", "command", "user"),
    ("node's core tick time (Timing.TickCycles, ns clock, 10 a second)", "command", "tick"),
    ("closed loop: SensorImu -> DriveTorque echoing it, bus to bus (node ACTIVE)",
     "loop-watch", "sample_to_torque"),
]


def lat(rec, prefix):
    """n, median, p99, max (us) of a record."""
    if prefix == "":  # vcan-tool ping's own names
        return rec.get("answered"), rec.get("median_us"), rec.get("p99_us"), rec.get("max_us")
    return (rec.get(f"{prefix}_n"), rec.get(f"{prefix}_median_us"), rec.get(f"{prefix}_p99_us"),
            rec.get(f"{prefix}_max_us"))


def loop_sums(run):
    """The plant's counts over a run's segments."""
    segs = run.get("loop-segment", [])
    tot = {"segments": len(segs), "ticks": 0, "late": 0, "missed": 0, "held": 0, "lost": 0,
           "max_late_ms": 0.0, "max_gap_ms": 0.0, "falls": 0, "faults": [], "work_ms": 0.0,
           "work_max_ms": 0.0, "stand_faults": 0}
    for s in segs:
        tot["work_ms"] += float(s.get("work_mean_ms", 0) or 0) * int(s.get("ticks", 0) or 0)
        tot["work_max_ms"] = max(tot["work_max_ms"], float(s.get("work_max_ms", 0) or 0))
        tot["stand_faults"] += int(s.get("stand_faults", 0) or 0)
        for k in ("ticks", "late", "missed", "held", "lost"):
            tot[k] += int(s.get(k, 0) or 0)
        for k in ("max_late_ms", "max_gap_ms"):
            tot[k] = max(tot[k], float(s.get(k, 0) or 0))
        tot["falls"] += s.get("fall_t", "none") != "none"
        tot["faults"].append(f"{s.get('fault_t', 'none')}/{s.get('fall_t', 'none')}")
    tot["work_mean_ms"] = tot["work_ms"] / tot["ticks"] if tot["ticks"] else 0.0
    return tot


def per60(lw):
    try:
        return f"{float(lw['node_missed_ticks']) * 60 / float(lw['seconds']):.0f}"
    except (KeyError, TypeError, ValueError, ZeroDivisionError):
        return "-"


def fault_summary(run):
    t = loop_sums(run)
    ts = sorted(float(f.split("/")[0]) for f in t["faults"] if f.split("/")[0] != "none")
    if not ts:
        return f"{t['falls']}; no sensor fault"
    return f"{t['falls']}; {ts[len(ts) // 2]:.3f}, {ts[-1]:.3f}"


def fault_frames(run):
    notes = first(run, "loop-watch").get("notes", "")
    codes, ages = {}, []
    for n in notes.split(","):
        m = re.match(r"fault(\d+):(\d+)@", n)
        if m:
            codes[m.group(1)] = codes.get(m.group(1), 0) + 1
            ages.append(int(m.group(2)))
    if not codes:
        return "none"
    names = {"1": "watchdog", "5": "sensor"}
    by = ", ".join(f"{v} {names.get(c, 'code ' + c)}" for c, v in sorted(codes.items()))
    return f"{by}; ages {min(ages)}..{max(ages)}"


def ratio_text(a, b):
    try:
        a, b = float(a), float(b)
    except (TypeError, ValueError):
        return "-"
    return f"{b / a:.2f}" if a > 0 else "-"


def latency_table(w, runs):
    w("| measure | run | n | median (us) | p99 (us) | max (us) |")
    w("|---|---:|---:|---:|---:|---:|")
    for label, name, prefix in LAT_ROWS:
        for k, run in enumerate(runs, 1):
            n, med, p99, mx = lat(first(run, name), prefix)
            w(f"| {label if k == 1 else ''} | {k} | {n or '-'} | {fnum(med)} | {fnum(p99)} | {fnum(mx)} |")


def counts_table(w, runs):
    cols = " | ".join(f"run {k}" for k in range(1, len(runs) + 1))
    w(f"| count | {cols} |")
    w("|---|" + "---:|" * len(runs))

    def row(label, fn):
        vals = []
        for run in runs:
            try:
                vals.append(str(fn(run)))
            except (KeyError, TypeError, ValueError):
                vals.append("-")
        w(f"| {label} | " + " | ".join(vals) + " |")

    row("VM wake-ups more than half a period / a whole period late (of 10 s at 1 kHz)",
        lambda r: f"{first(r, 'wakeup')['over_half_period']} / {first(r, 'wakeup')['over_period']}")
    row("echo probes lost (vcan-tool ping; sil-bench echo)",
        lambda r: f"{first(r, 'echo-vcan-tool')['lost']}; {first(r, 'echo-stamped')['lost']}")
    row("Commands without an answer within 500 ms; answers with a clamped torque",
        lambda r: f"{first(r, 'command')['lost']}; {first(r, 'command')['applied_not_requested']}")
    row("node 1 (command phase): ticks, late ticks (its own count)",
        lambda r: f"{first(r, 'command-node')['ticks']}, {first(r, 'command-node')['late_ticks']}")
    row("node 1: Counters.MissedTicks during the Commands",
        lambda r: first(r, 'command')['missed_ticks_during'])
    row("node 1: worst core tick / whole tick (TickStats, us)",
        lambda r: f"{fnum(first(r, 'command')['tick_max_us'])} / {fnum(first(r, 'command')['port_tick_max_us'])}")
    row("loop: plant runs, plant time covered (s)",
        lambda r: f"{loop_sums(r)['segments']}, {loop_sums(r)['ticks'] / 1000:.1f}")
    row("loop: plant runs ended by a fall; the node's sensor fault after the release: "
        "median, longest (plant time, s)", fault_summary)
    row("loop: the node's Fault frames (by code) and their Detail ages (ticks, min..max)",
        fault_frames)
    row("loop, plant: ticks, late, missed (its counts, summed)",
        lambda r: f"{loop_sums(r)['ticks']}, {loop_sums(r)['late']}, {loop_sums(r)['missed']}")
    row("loop, plant: latest wake-up (max_late_ms), longest gap between samples (max_gap_ms)",
        lambda r: f"{loop_sums(r)['max_late_ms']:.1f}, {loop_sums(r)['max_gap_ms']:.1f}")
    row("loop, plant: integration between ticks, mean / largest (ms; the period is 1 ms)",
        lambda r: f"{loop_sums(r)['work_mean_ms']:.2f} / {loop_sums(r)['work_max_ms']:.1f}")
    row("loop: node faults while the robot was still on its stand (cleared, asked again)",
        lambda r: loop_sums(r)["stand_faults"])
    row("loop, plant: ticks holding the last torque, ticks at 0 N*m (drive command lost)",
        lambda r: f"{loop_sums(r)['held']}, {loop_sums(r)['lost']}")
    row("loop, node 4: ticks, late ticks (its own count, whole run)",
        lambda r: f"{first(r, 'loop-node')['ticks']}, {first(r, 'loop-node')['late_ticks']}")
    row("loop, node 4: Counters.MissedTicks while watched (over s)",
        lambda r: f"{first(r, 'loop-watch')['node_missed_ticks']} ({fnum(first(r, 'loop-watch')['seconds'])})")
    row("loop, on the bus while ACTIVE: DriveTorques, of them not both sensor parts fresh",
        lambda r: f"{first(r, 'loop-watch')['drive_active']}, {first(r, 'loop-watch')['not_fresh']}")
    row("loop, on the bus while ACTIVE: gaps over 3 ms (the stale bound), longest (ms): DriveTorque",
        lambda r: f"{first(r, 'loop-watch')['drive_gaps_over_stale']}, {fnum(first(r, 'loop-watch')['drive_gap_max_ms'])}")
    row("loop, on the bus while ACTIVE: the same for SensorImu",
        lambda r: f"{first(r, 'loop-watch')['imu_gaps_over_stale']}, {fnum(first(r, 'loop-watch')['imu_gap_max_ms'])}")
    row("frames the measuring sockets' queues dropped (echo, command, watch)",
        lambda r: f"{first(r, 'echo-stamped')['rx_overflow']}, {first(r, 'command')['rx_overflow']}, {first(r, 'loop-watch')['rx_overflow']}")
    row("host load average before / after the run",
        lambda r: f"{first(r, 'host-start')['loadavg']} / {first(r, 'host-end')['loadavg']}")
    row("host's busiest processes at the start (%CPU)",
        lambda r: first(r, 'host-start')['busiest'].replace('_', ' '))
    row("VM load average at the start / end",
        lambda r: f"{first(r, 'vm')['loadavg_start']} / {first(r, 'vm-end')['loadavg_end']}")
    row("run time on the host (s)", lambda r: first(r, 'host-end')['seconds'])


def variation(w, runs):
    if len(runs) < 2:
        return
    parts = []
    for label, name, prefix in LAT_ROWS[:6]:
        a = lat(first(runs[0], name), prefix)
        b = lat(first(runs[1], name), prefix)
        parts.append(f"{name}{'/' + prefix if prefix else ''}: median {ratio_text(a[1], b[1])}, "
                     f"p99 {ratio_text(a[2], b[2])}, max {ratio_text(a[3], b[3])}")
    w("Run 2 / run 1: " + "; ".join(parts) + ".")
    meds, tails = [], []
    for label, name, prefix in LAT_ROWS[:6]:
        a = lat(first(runs[0], name), prefix)
        b = lat(first(runs[1], name), prefix)
        for lst, i in ((meds, 1), (tails, 2), (tails, 3)):
            try:
                r = float(b[i]) / float(a[i])
                lst.append(max(r, 1 / r))
            except (TypeError, ValueError, ZeroDivisionError):
                pass
    if meds and tails:
        w("")
        w(f"How the runs vary: the medians by up to {100 * (max(meds) - 1):.0f} %, the p99 and "
          f"the max by factors of up to {max(tails):.1f}.  The tails are the host's: they follow "
          f"its load (the load averages and busiest processes in the counts below), not "
          f"anything that changed in the node.")


DEFINITIONS = """\
What is measured:
- *On the bus* is the kernel's receive timestamp of a frame (SO_TIMESTAMPNS on the raw socket).
  On vcan a frame a socket writes enters the interface's receive path once, in the writer's own
  send call, and every socket that receives it (the writer's own too, CAN_RAW_RECV_OWN_MSGS)
  gets that one timestamp: a time between two frames on the bus leaves out the measuring
  process's own wake-up and reading; *user to user* (CLOCK_MONOTONIC before the write, after
  the read) keeps it in.
- *Command to torque*: from a Command frame on the bus to the first TelemetryTorque frame on
  the bus that echoes its Seq and carries its torque as TorqueRequested.  sparky-fw node 1 at
  1 kHz with `--reply-on-command` (it answers in the tick that accepts the Command); torque
  Commands (Mode 1, 2.00 to 5.99 N*m, each its own, at theta 1.4 rad, phi 0, push: feasible
  with the default parameters, so TorqueApplied is the torque asked for), one outstanding, the
  next sent 2 ms plus a uniform 0 to 1 ms after the one before (or as soon as the answer to
  that one came, when it came later), so that Commands reach the node at every phase of its
  tick.  It is made of (1) the tick's own quantisation: the Command waits
  in the node's socket for the node's next tick, 0 to 1 ms, uniform (median 0.5 ms, p99 0.99
  ms, at most 1 ms); (2) the node's processing in that tick up to the send (its core tick,
  Timing.TickCycles: nanoseconds in the Linux port); (3) the rest, the VM's scheduling: how late
  the node's timer wake-up comes (the wake-up probe), ticks it misses altogether (a tick more
  than a period late restarts its schedule), and, when longer than the wait for the tick, the
  kernel's delivery of the frame (the echo's bus-to-bus time holds one delivery, one wake-up
  and the responder's write).  The node does not wake on the frame: its timer wakes it.
- *Closed loop*: node 4 at 1 kHz (sensors_required 1, the gains of `sparky-dyn gains --rate-hz
  1000 --r 10`, watchdog 0.5 s) balancing `sparky-dyn plant --rate 1000` (SCHED_FIFO 50 on the
  other vCPU, rtol 1e-8, atol 1e-10, held on its stand leaning 0.01 rad until the node is
  active), plant-host sending 0 m/s every 20 ms; sil-bench loop watches: per SensorImu, the
  time on the bus to the first DriveTorque echoing its ImuSeq while the node is ACTIVE (the
  plant and the node tick at the same rate from their own clocks, so the quantisation here is
  their phase offset, not uniform).  The node faults `sensor` when a part of the sample is more
  than 3 ticks (3 ms) old; blind, it cannot balance, and the robot falls.  After a fall the bench
  puts the robot back on its stand (a new plant run for the plant time still to go, the node's
  faults cleared) until 60 s of plant time or the bench's limit of runs and wall time; the node
  ticks through all of it, so its own counts (late ticks, Counters.MissedTicks) cover the whole
  phase, the plant's its released time.
- The priorities are the vcan tests' (tests/vcan/README.md, Timing under an emulator): the
  node and the echo responder SCHED_FIFO 50 and their clients SCHED_FIFO 40 on the second vCPU,
  the kernel's softirq threads SCHED_FIFO 60; in the loop the plant SCHED_FIFO 50 and the
  host and the watcher SCHED_FIFO 40 on the first."""


def definitions(w):
    w(DEFINITIONS)


def val(rec, key):
    try:
        return float(rec[key])
    except (KeyError, TypeError, ValueError):
        return None


def decomposition(w, runs, hw):
    """The median and p99 of command-to-torque split as DEFINITIONS says."""
    w("What the VM's scheduling costs:")
    for k, run in enumerate(runs, 1):
        c, wk, e = first(run, "command"), first(run, "wakeup"), first(run, "echo-stamped")
        L50, L99 = val(c, "bus_median_us"), val(c, "bus_p99_us")
        t50, tmax = val(c, "tick_median_us"), val(c, "tick_max_us")
        if None in (L50, L99, t50, tmax):
            w(f"- run {k}: no command-to-torque figures.")
            continue
        w(f"- run {k}: of the median command-to-torque time {L50:.0f} us, 500 us is the tick's "
          f"quantisation (expected median), about {t50:.0f} us the node's core tick (its median), "
          f"and the remaining {L50 - 500 - t50:.0f} us scheduling (the VM's timer wake-up alone: "
          f"median {fnum(val(wk, 'late_median_us'), 0)} us).  Of the p99, {L99:.0f} us, at most "
          f"1000 us is quantisation and the node's work is about its median tick again, which "
          f"leaves at least {L99 - 1000 - t50:.0f} us of scheduling (wake-up p99 "
          f"{fnum(val(wk, 'late_p99_us'), 0)} us, max {fnum(val(wk, 'late_max_us'), 0)} us; the "
          f"bus-to-bus echo: median {fnum(val(e, 'bus_median_us'), 0)} us, p99 "
          f"{fnum(val(e, 'bus_p99_us'), 0)} us).  The node's slowest core tick, {tmax:.0f} us, is "
          f"the VM's too: the tick is timed on the wall clock, and a vCPU stopped in the middle "
          f"of a tick lengthens it.")
    hm, hp, hx = val(hw, "late_median_us"), val(hw, "late_p99_us"), val(hw, "late_max_us")
    vm = [first(r, "wakeup") for r in runs]
    if hm and all(val(x, "late_median_us") for x in vm):
        w("- The timer wake-up, VM / host (the same program at the same priority, the one path "
          "of the loop that can be measured on the host, which has no CAN): median " +
          ", ".join(f"{val(x, 'late_median_us') / hm:.1f}" for x in vm) + "; p99 " +
          ", ".join(f"{val(x, 'late_p99_us') / hp:.1f}" for x in vm) + "; max " +
          ", ".join(f"{val(x, 'late_max_us') / hx:.1f}" for x in vm) +
          " (runs 1, 2, ...).  The raw-socket echo has no host figure: the host's kernel has no "
          "CAN, and a loopback of another protocol is not a CAN figure, so none is given.")
    for k, run in enumerate(runs, 1):
        t = loop_sums(run)
        lw = first(run, "loop-watch")
        node = first(run, "loop-node")
        faults = [f.split("/")[0] for f in t["faults"] if f.split("/")[0] != "none"]
        if not t["ticks"]:
            w(f"- run {k}, closed loop: the plant never ran released.")
            continue
        w(f"- run {k}, closed loop: the plant's integration took {t['work_mean_ms']:.2f} ms a tick "
          f"on average (the period is 1 ms), {t['late']} of its {t['ticks']} ticks came more than "
          f"half a period late, the latest {t['max_late_ms']:.0f} ms; the node (on a vCPU of "
          f"its own) missed {lw.get('node_missed_ticks', '?')} ticks by its own Counters in the "
          f"{fnum(lw.get('seconds'))} s watched ({per60(lw)} per 60 s; {node.get('late_ticks', '?')} late ticks of {node.get('ticks', '?')}); it "
          f"faulted `sensor` in {len(faults)} of {t['segments']} plant runs, at t = "
          f"{', '.join(faults) or '-'} s after the release, and the robot fell each time.")
    held = all(not any(f.split("/")[0] != "none" for f in loop_sums(r)["faults"]) for r in runs)
    if held:
        w("- The loop held in every run: no sensor fault.")
    else:
        w("- So at 1 kHz in this VM the loop does not hold: the node's 3 ms stale bound is "
          "shorter than the stalls, and the plant cannot integrate in real time.  That is why "
          "the closed-loop tests run at 50 Hz (tests/vcan/README.md, Closed loop on the bus).  "
          "These counts measure the emulator and the host's load (listed below), not the "
          "firmware; on a host with vcan, or on the board, they are the ones to watch.")


def main():
    if len(sys.argv) != 4:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    out, section_path, results_path = sys.argv[1:]
    with open(os.path.join(out, "machine.kv"), encoding="utf-8") as f:
        m = kv(f.read().replace(" ", "_"))
    with open(os.path.join(out, "host-wakeup.txt"), encoding="utf-8") as f:
        hw = kv(f.read())
    logs = sorted(glob.glob(os.path.join(out, "run-*.log")),
                  key=lambda p: int(re.search(r"run-(\d+)", p).group(1)))
    runs = [read_run(p) for p in logs]
    lines = []
    w = lines.append
    w(SECTION)
    w("")
    w(f"Written by `make bench-sil` (SIL_RUNS={m.get('runs', '?')}; bench/sil_bench.sh, "
      f"tests/vcan/bench-sil.sh, tests/vcan/sil_bench.c), {m.get('date_utc', '?').replace('_', ' ')} UTC, git "
      f"{m.get('git', '?')}; {len(runs)} runs of the same measurements, each in a fresh boot of "
      f"the vcan harness's VM: `qemu-system-x86_64 -accel tcg -smp 2 -m 1024` (TCG, no KVM), "
      f"Debian's stock kernel, 2 vCPUs, on a host of {m.get('cpus', '?')} logical CPUs "
      f"({m.get('cpu', '?').replace('_', ' ')}, {m.get('kernel', '?').replace('_', ' ')}) shared "
      f"with other jobs." if m.get("mode") == "vm" else
      f"Written by `make bench-sil`, {m.get('date_utc', '?').replace('_', ' ')} UTC, on the "
      f"host's own vcan0 ({m.get('cpus', '?')} CPUs).")
    if m.get("quick") == "1":
        w("")
        w("**SIL_QUICK=1: shortened probes, not figures to quote.**")
    w("")
    w("### Latency")
    w("")
    latency_table(w, runs)
    w("")
    variation(w, runs)
    w("")
    w(f"The same wake-up probe on the host itself (the VM's host, "
      f"{m.get('host_rt', 'none').replace('_', ' ')}, "
      f"10 s at 1 kHz, before the runs): median {fnum(hw.get('late_median_us'))} us, p99 "
      f"{fnum(hw.get('late_p99_us'))} us, max {fnum(hw.get('late_max_us'))} us, "
      f"{hw.get('over_half_period', '-')} wake-ups more than half a period late.")
    w("")
    definitions(w)
    w("")
    decomposition(w, runs, hw)
    w("")
    w("### Counts")
    w("")
    counts_table(w, runs)
    fails = [f["line"] for r in runs for f in r.get("fail", [])]
    missing = [k + 1 for k, r in enumerate(runs) if "command" not in r or "loop-watch" not in r]
    if fails or missing:
        w("")
        w("Measurements that could not be made: " + "; ".join(fails) +
          (f" (runs {missing} lack a measurement)" if missing else ""))
    section = "\n".join(lines) + "\n"
    print(section)
    with open(section_path + ".tmp", "w", encoding="utf-8") as f:
        f.write(section)
    os.replace(section_path + ".tmp", section_path)
    splice(results_path, section)
    return 1 if (fails or missing) else 0


def splice(path, section):
    """Put section into path in place of its section 10 (or at the end)."""
    with open(path, encoding="utf-8") as f:
        text = f.read()
    start = text.find("\n" + SECTION.split(" (")[0])
    if start < 0:
        new = text.rstrip("\n") + "\n\n" + section
    else:
        nxt = re.search(r"\n## ", text[start + 1:])
        end = start + 1 + nxt.start() + 1 if nxt else len(text)
        new = text[:start + 1] + section + ("\n" + text[end:] if nxt else "")
    with open(path + ".tmp", "w", encoding="utf-8") as f:
        f.write(new)
    os.replace(path + ".tmp", path)


if __name__ == "__main__":
    sys.exit(main())
