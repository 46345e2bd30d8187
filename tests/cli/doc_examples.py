#!/usr/bin/env python3
"""The documented sparky-dyn examples still run, and the README's numbers hold.

Usage: doc_examples.py [--readme FILE] [--man FILE] [--protocol FILE] BUILD/bin/sparky-dyn

Runs every `sparky-dyn ...` line of README.md's "sparky-dyn tour" block, the
README's inline `sparky-dyn ...` commands (SUBCOMMAND expanded to each
subcommand of `sparky-dyn --help`), the man page's examples (the .nf blocks of
every section named Examples; its python3 line with an interpreter that has
numpy, else skipped) and the host-only
`sparky-dyn can` commands of docs/protocol.md (decode on a log made of the
document's cansend frames).  Each runs from the source tree with its -o,
--output, --plot and --gnuplot files moved into a temporary folder; each must
exit 0 and write the files it names, and one whose comment (the man page:
the prose after it) does not say it shows violations must be a feasible case,
with nothing on stderr but expected notes; one that says so must report them.  Then the numbers the README's prose and
comments quote are checked against those runs, to the precision they are
printed with (the ramp profile's start, stop and distance, the decelerating
run's stop at -v0/a, who wins push-pull from which mass, ...).  The claims
are read from the documents, so editing a number there without the program
agreeing fails here.  Ends with `N passed, N failed`.
"""
import csv
import io
import os
import re
import shlex
import subprocess
import sys
import tempfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
OUT_OPTS = ("-o", "--output", "--plot", "--gnuplot")

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from tally import check, numpy_python, skip, summary  # noqa: E402


def rounds_to(value, text):
    """value, printed with as many decimals as text, reads as text."""
    decimals = len(text.split(".")[1]) if "." in text else 0
    return abs(value - float(text)) <= 0.5 * 10.0**-decimals * (1 + 1e-9)


# ---------------------------------------------------------------------------
# Extraction


def readme_tour(text):
    """(command, comment) of each `sparky-dyn` line of the tour's code block;
    a comment-only continuation line is added to the comment before it,
    after a "; " (so that the first line's comment is comment.split(";")[0])."""
    m = re.search(r"^## sparky-dyn tour\n(.*?)^## ", text, re.S | re.M)
    out = []
    for line in (m.group(1) if m else "").splitlines():
        if not line.startswith("    "):
            continue
        body = line.strip()
        if body.startswith("sparky-dyn "):
            cmd, _, comment = body.partition("#")
            out.append([cmd.strip(), comment.strip()])
        elif body.startswith("#") and out:
            out[-1][1] += "; " + body.lstrip("# ")
    return [tuple(x) for x in out]


def readme_inline(text):
    """Inline `sparky-dyn ...` or `build/bin/sparky-dyn ...` commands."""
    return re.findall(r"`((?:build/bin/)?sparky-dyn [^`]+)`", text)


def check_readme_python(readme, binary, tmp):
    """The README's Python example (its section's block that starts with
    `import`) runs with the venv of the build, where `make python` installs
    sparky (skipped, and said, when there is none), writes its plot and
    prints the count the prose quotes, which is sweep --stats's."""
    m = re.search(r"^## Python\n(.*?)^## ", readme, re.M | re.S)
    if not check(m is not None, "README: a Python section"):
        return
    blocks = re.findall(r"((?:^    .*\n)+)", m.group(1), re.M)
    code = [b for b in blocks if b.startswith("    import ")]
    if not check(len(code) == 1, "README: the Python section has one example starting with import"):
        return
    src = "".join(ln[4:] + "\n" for ln in code[0].splitlines())
    check(len(src.splitlines()) <= 10, "README: the Python example is at most ten lines")
    # the venv of the binary's build tree, else the default build's (the
    # sanitized pass has none of its own; the package is not what it checks)
    venvs = [os.path.join(os.path.dirname(os.path.abspath(binary)), "..", "venv"), os.path.join(ROOT, "build", "venv")]
    pys = [os.path.normpath(os.path.join(v, "bin", "python3")) for v in venvs]
    ok = [p for p in pys if os.path.exists(p) and subprocess.run([p, "-c", "import sparky"], capture_output=True).returncode == 0]
    if not ok:
        skip("README: the Python example (no sparky in %s: make python)" % " or ".join(pys))
        return
    py = ok[0]
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.run([py, "-c", src], cwd=tmp, capture_output=True, text=True, env=env)
    if not check(p.returncode == 0, "README: the Python example exits %d: %s" % (p.returncode, p.stderr.strip()[-300:])):
        return
    check(os.path.exists(os.path.join(tmp, "feasible.png")), "README: the Python example writes feasible.png")
    claim = re.search(r"It prints `([^`]+)`", m.group(1))
    if check(claim is not None, "README: the Python section quotes what the example prints"):
        check(p.stdout.strip() == claim.group(1), "README: the Python example prints %r, the README says %r"
              % (p.stdout.strip(), claim.group(1)))
    sweep = re.search(r"`sparky-dyn (sweep [^`]+--stats)`", m.group(1))
    got = re.search(r"feasible at (\d+) of (\d+) points", p.stdout)
    if check(sweep is not None and got is not None, "README: the Python section names the sweep it agrees with"):
        r = run_cmd(binary, "sparky-dyn " + sweep.group(1) + " -q", tmp)
        rows = list(csv.DictReader(io.StringIO(r.out))) if r.rc == 0 else []
        check(len(rows) == 1 and (rows[0]["feasible"], rows[0]["points"]) == got.groups(),
              "README: the Python example's count %s of %s is sweep --stats's (%s)" % (got.group(1), got.group(2), rows))


def man_text(line):
    """A man page line as it reads: escapes undone, font changes dropped."""
    line = re.sub(r"\\f[BIRP]", "", line)
    return line.replace("\\-", "-").replace("\\(aq", "'").replace("\\e", "\\").replace("\\&", "")


def man_examples(text):
    """(command, description) of every example of the man page: each line of
    a .nf/.fi block in a section named Examples (`.SS Examples` of each
    subcommand's section, or `.SH EXAMPLES`), with the prose that follows the
    block up to the next block or section, as it reads."""
    out = []
    section = None
    block = None
    for line in text.splitlines():
        m = re.match(r"^\.(SH|SS)\s+\"?(.*?)\"?\s*$", line)
        if m:
            section = m.group(2).lower()
            block = None
            continue
        if section != "examples":
            continue
        if line.startswith(".nf"):
            block = []
        elif line.startswith(".fi"):
            out.extend([ln, ""] for ln in block if ln.strip())
            block = None
        elif block is not None:
            block.append(man_text(line))
        elif out and not line.startswith("."):
            out[-1][1] = (out[-1][1] + " " + man_text(line)).strip()
        elif out and re.match(r"^\.(B|I|BR|BI|IR|RB|IB|RI)\s", line):
            words = shlex.split(line.split(None, 1)[1]) if len(line.split(None, 1)) > 1 else []
            out[-1][1] = (out[-1][1] + " " + man_text("".join(words))).strip()
    # the prose after a block describes each of its lines
    for i in range(len(out) - 2, -1, -1):
        if not out[i][1]:
            out[i][1] = out[i + 1][1]
    return [tuple(x) for x in out]


# What an example says of itself: it shows violations (a grid that maps the
# constraints, a profile that breaks them) or, when it does not say so, it is
# a feasible case, which prints nothing on stderr but these notes.
SHOWS_VIOLATIONS = re.compile(r"violat|\binfeasible\b")
EXPECTED_NOTES = [re.compile(p) for p in (
    r"^sparky-dyn: \S+: parameters from ",
    r"^sparky-dyn: \S+: note: eq6_inertia = -1",
    r"^sparky-dyn: sweep( --stats)?: \d+ evaluations in ",
    r"^sparky-dyn: simulate: t=\S+ s: event (start|stop|reverse) ",
    r"^sparky-dyn: simulate: \d+ samples, \d+ events, ",
    r"^sparky-dyn: simulate: wrote \S+ \(gnuplot script",
    r"^sparky-dyn: \S+: wrote \S+ \(gnuplot script",
    r"^sparky-dyn: simulate: the --(track-)?profile (starts|ends) ",
    r"^sparky-dyn: simulate: --duration \S+ s ends the run before the --(track-)?profile",
    r"^sparky-dyn: push-pull: .*: (push|lift-push|lift-pull) wins \(",
    # the optimisation grid crosses friction jams (no unique solution) at
    # some theta, phi: counted as infeasible grid points, not a result
    r"^sparky-dyn: push-pull: \d+ of \d+ theta x phi evaluations had no physical solution for some strategy "
    r"\(ill_posed\); they count as infeasible$",
)]
# Constraint names a comment may say are violated (not `torque`, also an
# ordinary word in these comments).
CONSTRAINT_NAMES = ("floor", "contact", "contact_dir", "tip_front", "tip_back", "slip", "stick")


# ---------------------------------------------------------------------------
# Running


class Run:
    def __init__(self, rc, out, err, files, data=None):
        self.rc, self.out, self.err, self.files, self.data = rc, out, err, files, data

    def rows(self):
        """The CSV rows, from the -o file if there is one, else stdout."""
        if self.data:
            with open(self.data) as f:
                return list(csv.DictReader(f))
        return list(csv.DictReader(io.StringIO(self.out)))


def run_cmd(binary, cmdline, tmp, cwd=ROOT):
    """Run a documented command line: its first word (sparky-dyn or
    build/bin/sparky-dyn) becomes binary, output files go into tmp.  Returns a
    Run with the output files it should have written."""
    argv = shlex.split(cmdline)
    argv[0] = binary
    files = []
    data = None
    i = 1
    while i < len(argv):
        a = argv[i]
        name = None
        if a in OUT_OPTS and i + 1 < len(argv):
            name = argv[i + 1] = os.path.join(tmp, os.path.basename(argv[i + 1]))
            opt = a
            i += 1
        elif a.startswith("--") and a.split("=", 1)[0] in OUT_OPTS and "=" in a:
            opt, val = a.split("=", 1)
            name = os.path.join(tmp, os.path.basename(val))
            argv[i] = opt + "=" + name
        if name is not None:
            files.append(name)
            if opt in ("-o", "--output"):
                data = name
            if opt == "--gnuplot" and not any(x in ("-o", "--output") or x.startswith("--output=") for x in argv):
                files.append(os.path.splitext(name)[0] + ".csv")  # the data beside the script
        i += 1
    env = dict(os.environ)
    env.pop("SPARKY_DYN_PARAMS", None)
    for f in files:
        if os.path.exists(f):
            os.unlink(f)
    try:
        p = subprocess.run(argv, cwd=cwd, env=env, capture_output=True, text=True, timeout=60)
    except subprocess.TimeoutExpired:
        return Run(-1, "", "(timed out)", files)
    return Run(p.returncode, p.stdout, p.stderr, files, data if p.returncode == 0 else None)


def run_documented(binary, cmdline, tmp, where, cwd=ROOT):
    r = run_cmd(binary, cmdline, tmp, cwd)
    ok = check(r.rc == 0, "%s: `%s` exits %d, not 0: %s" % (where, cmdline, r.rc, r.err.strip()[-300:]))
    if ok:
        for f in r.files:
            check(os.path.exists(f) and os.path.getsize(f) > 0,
                  "%s: `%s` did not write %s" % (where, cmdline, os.path.basename(f)))
    return r


def events(rows, kind):
    return [float(r["t"]) for r in rows if r["event"] == kind]


# ---------------------------------------------------------------------------
# Claims of the README


def check_ramp(r, comment, binary, cmdline, tmp):
    """starts at S s, stops at E s, x X m; (--on-violation stop would end it
    at t = T0: NAME is violated at rest until C s)."""
    m = re.search(r"starts at (\S+) s, stops at (\S+) s, x (\S+) m", comment)
    if not check(m is not None, "README: the ramp profile's comment has no 'starts at .. s, stops at .. s, x .. m'"):
        return
    rows = r.rows()
    start, stop = events(rows, "start"), events(rows, "stop")
    check(len(start) == 1 and rounds_to(start[0], m.group(1)),
          "README: ramp profile starts at %s s; the run's start events: %s" % (m.group(1), start))
    check(len(stop) == 1 and rounds_to(stop[0], m.group(2)),
          "README: ramp profile stops at %s s; the run's stop events: %s" % (m.group(2), stop))
    x_end = float(rows[-1]["x"]) if rows else float("nan")
    check(rounds_to(x_end, m.group(3)), "README: ramp profile ends at x %s m; the run: %r" % (m.group(3), x_end))
    m = re.search(r"--on-violation stop would end it at t = (\S+): (\w+) is violated at rest until (\S+) s", comment)
    if not check(m is not None, "README: the ramp's note on --on-violation stop is not in the expected words"):
        return
    t0, name, until = m.groups()
    first = [x for x in rows if x["event"] not in ("none",)][:1]
    check(bool(first) and first[0]["event"] == name and rounds_to(float(first[0]["t"]), t0),
          "README: the ramp's first event is %s at t = %s; the run: %s" %
          (name, t0, [(x["event"], x["t"]) for x in first]))
    cleared = events(rows, name + "_cleared")
    check(bool(cleared) and rounds_to(cleared[0], until),
          "README: %s is violated at rest until %s s; the run's %s_cleared: %s" % (name, until, name, cleared))
    s = run_cmd(binary, cmdline + " --on-violation stop", tmp)
    srows = s.rows() if s.rc == 0 else []
    check(s.rc == 0 and bool(srows) and all(rounds_to(float(x["t"]), t0) for x in srows),
          "README: with --on-violation stop the ramp run ends at t = %s (exit %d, times %s)" %
          (t0, s.rc, sorted({x["t"] for x in srows})))


def check_decelerate(r, comment):
    """stop event at -v0/a."""
    if "-v0/a" not in comment:
        return
    rows = r.rows()
    v0, a = float(rows[0]["v"]), float(rows[0]["a"])
    stop = events(rows, "stop")
    check(len(stop) == 1 and abs(stop[0] - (-v0 / a)) <= 1e-6 * abs(v0 / a),
          "README: the decelerating run stops at -v0/a = %.9g s; its stop events: %s" % (-v0 / a, stop))


def check_feasibility(r, cmdline, comment, where):
    """An example that does not say it shows violations is feasible: it
    prints nothing on stderr but the expected notes (no violated constraint,
    no point without a feasible torque or a physical solution, no
    saturation).  One that says so does report a violation, and each
    constraint its comment names (and each `NAME from A to B s`) is on
    stderr as that."""
    lines = [ln for ln in r.err.splitlines() if ln.strip()]
    if not SHOWS_VIOLATIONS.search(comment):
        odd = [ln for ln in lines if not any(p.search(ln) for p in EXPECTED_NOTES)]
        check(not odd, "%s: `%s` is a feasible example (its comment says no violation), but stderr says: %s"
              % (where, cmdline, " | ".join(odd)[:600]))
        return
    reported = [ln for ln in lines if re.search(r": \w+ (violated|excludes every torque)|no feasible torque", ln)]
    check(bool(reported), "%s: `%s`: its comment says it shows violations, but stderr reports none (%r)"
          % (where, cmdline, r.err.strip()[-300:]))
    for name in CONSTRAINT_NAMES:
        if re.search(r"(?<![\w-])%s(?![\w-])" % name, comment):
            check(any(re.search(r": %s (violated|excludes every torque)" % name, ln) for ln in lines),
                  "%s: `%s`: its comment names %s, which stderr does not report violated (%r)"
                  % (where, cmdline, name, r.err.strip()[-300:]))
    for name, lo, hi in re.findall(r"(\w+) from (\S+) to (\S+) s\b", comment):
        if name not in CONSTRAINT_NAMES:
            continue
        m = [re.search(r": %s violated from t = (\S+) to (\S+) s " % name, ln) for ln in lines]
        m = [x for x in m if x]
        check(bool(m) and rounds_to(float(m[0].group(1)), lo) and rounds_to(float(m[0].group(2)), hi),
              "%s: `%s`: %s violated from %s to %s s; stderr: %r" % (where, cmdline, name, lo, hi,
                                                                       [x.groups() for x in m]))


def first_value(r, name):
    """The value of column name in the run's output (table, CSV or JSON)."""
    text = r.out.lstrip()
    try:
        if text.startswith("{"):
            import json
            return float(json.loads(text)["rows"][0][name])
        if text.startswith("quantity "):
            for ln in text.splitlines():
                if ln.split()[:1] == [name]:
                    return float(ln.split()[1])
            return None
        return float(r.rows()[0][name])
    except (KeyError, ValueError, IndexError, TypeError):
        return None


def check_eval_a(r, cmdline, comment, where="README"):
    """# ... a = A m/s^2: eval's a, to the digits quoted."""
    for q in re.findall(r"\ba = (-?[0-9.]*[0-9]) m/s\^2", comment):
        a = first_value(r, "a")
        check(a is not None and rounds_to(a, q), "%s: `%s` gives a = %s m/s^2 (the run: %r)" % (where, cmdline, q, a))


def check_eval_table(r, comment):
    """# a, N_x..F_Oy, x_p, flags, margins: those rows are in the table."""
    names = [ln.split()[0] for ln in r.out.splitlines()[1:] if ln.split()]
    want = [w.strip() for w in re.split(r",|\.\.", comment.split(";")[0]) if w.strip()]
    for w in want:
        present = any(n.startswith("margin_") for n in names) if w == "margins" else w in names
        check(present, "README: eval's table has %s (its rows: %s)" % (w, " ".join(names)))


def check_stats(r, comment):
    """# summary row, evaluations/s"""
    lines = r.out.splitlines()
    check(len(lines) == 2, "README: sweep --stats writes one summary row (got %d lines)" % len(lines))
    if "evaluations/s" in comment:
        check("evaluations/s" in r.err, "README: sweep --stats --verbose notes evaluations/s on stderr")


def check_inverse_stats(r, comment, binary, cmdline, tmp):
    """# inverse: the feasible theta needing least torque -- the summary's best
    is the feasible point of least |torque| of the same grid written out."""
    if "least torque" not in comment:
        return
    st = r.rows()
    g = run_cmd(binary, cmdline.replace(" --stats", "") + " --format csv", tmp)
    rows = g.rows() if g.rc == 0 else []
    feas = [x for x in rows if x["feasible"] == "1"]
    best = min(feas, key=lambda x: abs(float(x["torque"]))) if feas else {}
    check(len(st) == 1 and bool(feas) and st[0].get("best_torque") == best.get("torque")
          and st[0].get("best_theta") == best.get("theta"),
          "README: sweep --accel --stats names the feasible theta of least torque (%r, grid %r)"
          % (st[:1], best))


def check_track_plan(r, comment):
    """# follows the planned v ... within E m/s; stops at S s, x X m."""
    m = re.search(r"within (\S+) m/s; stops at (\S+) s, x (\S+) m", comment)
    if not check(m is not None, "README: the planned motion's comment has no 'within .. m/s; stops at .. s, x .. m'"):
        return
    rows = r.rows()
    err = max((abs(float(x["v"]) - float(x["v_ref"])) for x in rows), default=float("inf"))
    check(err <= float(m.group(1)), "README: the plan is followed within %s m/s; the run: %.3g" % (m.group(1), err))
    stop = events(rows, "stop")
    check(len(stop) == 1 and rounds_to(stop[0], m.group(2)),
          "README: the planned motion stops at %s s; the run's stop events: %s" % (m.group(2), stop))
    x_end = float(rows[-1]["x"]) if rows else float("nan")
    check(rounds_to(x_end, m.group(3)), "README: the planned motion ends at x %s m; the run: %r" % (m.group(3), x_end))


def check_npy(r, comment, grid_csv):
    """numpy.load gives a record array (fields = the CSV columns but flags;
    NaN in a result = no physical solution, flag_bits says why)."""
    py = numpy_python()
    if py is None:
        skip("README: the npy record array (no numpy: make deps installs python3-numpy)")
        return
    npy = [f for f in r.files if f.endswith(".npy")][0]
    with open(grid_csv) as f:
        header = f.readline().strip().split(",")
    want = [c for c in header if c != "flags"] if "but flags" in comment else header
    prog = ("import numpy, sys; g = numpy.load(sys.argv[1]); print(','.join(g.dtype.names)); "
            "res = [n for n in g.dtype.names if n not in ('theta', 'torque', 'flag_bits', 'feasible')]; "
            "nan = numpy.zeros(g.shape, bool)\n"
            "for n in res: nan |= numpy.isnan(g[n])\n"
            "print(int(nan.sum()), int((nan != ((g['flag_bits'] & 0x1f00) != 0)).sum()))")
    p = subprocess.run([py, "-c", prog, npy], capture_output=True, text=True)
    if not check(p.returncode == 0, "README: numpy.load of the npy grid: " + p.stderr.strip()[-300:]):
        return
    names, counts = p.stdout.split("\n")[:2]
    check(names.split(",") == want, "README: npy fields %s, the CSV columns%s %s" %
          (names, " but flags" if "but flags" in comment else "", ",".join(want)))
    nan, mismatched = map(int, counts.split())
    check(mismatched == 0, "README: NaN results (%d points) exactly where flag_bits & 0x1f00 says there is no "
          "physical solution (%d points disagree)" % (nan, mismatched))


def pp_rows(r):
    return [(float(x[list(x)[0]]), x) for x in r.rows()]


def check_push_pull_default(r, text):
    """with the default parameters the corner grasp's lift-push does not beat
    the plain side push (mu_L = 0.5, the parameter file's value)."""
    if not check(re.search(r"lift-push does \*\*not\*\* beat the\s+plain side push", text) is not None,
                 "README: 'lift-push does **not** beat the plain side push' not found"):
        return
    rows = pp_rows(r)
    worse = [m for m, x in rows if float(x["gain_lift_push"]) >= float(x["gain_push"])]
    check(bool(rows) and not worse, "README: with the default parameters lift-push does not beat push "
          "(it does at M = %s)" % worse)
    m = re.search(r"\(`mu_L = (\S+)`\) already", text)
    if check(m is not None, "README: the default mu_L is quoted"):
        with open(os.path.join(ROOT, "data", "sparky.params")) as f:
            vals = dict(re.match(r"\s*(\S+)\s*=\s*(\S+)", ln).groups() for ln in f
                        if re.match(r"\s*[^#\s]\S*\s*=", ln))
        check(float(vals.get("mu_L", "nan")) == float(m.group(1)),
              "README: default mu_L = %s; data/sparky.params: %s" % (m.group(1), vals.get("mu_L")))


def gains(x):
    return {s: float(x["gain_" + s]) for s in ("push", "lift_push", "lift_pull")}


def check_winner_span(rows, lo, hi, winner, what, positive=True):
    """winner wins at every value in [lo, hi] (with a positive gain unless
    positive is false: the least bad of strategies that all brake), and
    [lo, hi] is the whole span: the run starts at lo or another strategy
    wins just below, and another wins (or none accelerates) just above."""
    inside = [(v, x) for v, x in rows if lo <= v <= hi]
    def ends(x):
        return x["winner"] != winner or (positive and gains(x)[winner.replace("-", "_")] <= 0)
    wrong = [(v, x["winner"]) for v, x in inside if ends(x)]
    below = [x for v, x in rows if v < lo]
    above = [x for v, x in rows if v > hi]
    check(bool(inside) and not wrong and (not below or ends(below[-1])) and (not above or ends(above[0])),
          "README: %s: %s wins from %g to %g (not there: %s; just below: %s; just above: %s)" %
          (what, winner, lo, hi, wrong[:5], below[-1:] and below[-1]["winner"], above[:1] and above[0]["winner"]))


def check_none_accelerates_from(rows, n, what):
    """From n up no strategy's best gain is positive; just below one is."""
    bad = [v for v, x in rows if v >= n and max(gains(x).values()) > 0]
    below = [x for v, x in rows if v < n]
    check(any(v >= n for v, _ in rows) and not bad and (not below or max(gains(below[-1]).values()) > 0),
          "README: %s: from %g no strategy accelerates the box (some does at %s; just below: %s)" %
          (what, n, bad[:5], below[-1:] and gains(below[-1])))


def check_study(text, runs, binary):
    """The README's account of the study, each number against the run of the
    command it quotes."""
    def run_of(pred, name):
        got = [(c, r) for c, r in runs.items() if pred(c)]
        if not check(len(got) == 1, "README: one inline push-pull command %s (found %d)" % (name, len(got))):
            return None, []
        return got[0][0], pp_rows(got[0][1])

    plain, rows = run_of(lambda c: "--vary M=" in c and "--set" not in c, "over M with the defaults")
    m = re.search(r"the plain side push wins at every mass\s+from (\d+) to (\d+) kg", text)
    if check(m is not None, "README: 'the plain side push wins at every mass from A to B kg' not found") and rows:
        check_winner_span(rows, float(m.group(1)), float(m.group(2)), "push", plain)
    m = re.search(r"and from (\d+) kg no strategy accelerates the box", text)
    if check(m is not None, "README: 'and from N kg no strategy accelerates the box' not found") and rows:
        check_none_accelerates_from(rows, float(m.group(1)), plain)
    default_rows = rows

    slippery, rows = run_of(lambda c: "--vary M=" in c and "--set mu_L=0.1" in c, "with --set mu_L=0.1")
    m = re.search(r"lift-push wins from (\d+) to (\d+) kg", text)
    if check(m is not None, "README: 'lift-push wins from A to B kg' not found") and rows:
        check_winner_span(rows, float(m.group(1)), float(m.group(2)), "lift-push", slippery)
    m = re.search(r"from (\d+) to (\d+) kg it is the only\s+strategy that still accelerates the box", text)
    if check(m is not None, "README: 'from A to B kg it is the only strategy that still accelerates' not found") and rows:
        lo, hi = float(m.group(1)), float(m.group(2))
        def only(x):
            g = gains(x)
            return g["lift_push"] > 0 and g["push"] <= 0 and g["lift_pull"] <= 0
        inside = [v for v, x in rows if lo <= v <= hi and not only(x)]
        below = [x for v, x in rows if v < lo]
        above = [x for v, x in rows if v > hi]
        check(any(lo <= v <= hi for v, _ in rows) and not inside and (not below or not only(below[-1]))
              and (not above or not only(above[0])),
              "README: `%s`: only lift-push accelerates the box from %g to %g kg (not at %s; just below %s, "
              "just above %s)" % (slippery, lo, hi, inside[:5], below[-1:] and gains(below[-1]),
                                  above[:1] and gains(above[0])))
    by_friction = re.findall(r"from\s+(\d+)\s+kg\s+at\s+mu_L\s+=\s+([0-9.]+)", text)
    if check(len(by_friction) >= 3 and slippery is not None,
             "README: the masses from which lift-push wins at other mu_L are quoted (found %d)" % len(by_friction)):
        for n, mu in by_friction:
            cmd = slippery.replace("--set mu_L=0.1", "--set mu_L=" + mu).replace(" --verbose", "") + " --format csv"
            with tempfile.TemporaryDirectory(prefix="sparky-doc-") as tmp:
                r = run_cmd(binary, cmd, tmp)
            rr = pp_rows(r) if r.rc == 0 else []
            up_to = re.search(r"each up to (\d+) kg, where\s+no strategy can accelerate the box", text)
            if check(bool(rr) and up_to is not None, "README: `%s` runs (exit %d), 'each up to N kg' quoted"
                     % (cmd, r.rc)):
                check_winner_span(rr, float(n), float(up_to.group(1)), "lift-push", cmd)
    m = re.search(r"accelerates the box, and from (\d+) kg none does", text)
    if check(m is not None, "README: 'and from N kg none does' not found") and rows:
        check_none_accelerates_from(rows, float(m.group(1)), slippery)
    if re.search(r"Lift-pull wins at\s+no mass in either", text):
        for cmd, rr in ((plain, default_rows), (slippery, rows)):
            won = [v for v, x in rr if x["winner"] == "lift-pull"]
            check(bool(rr) and not won, "README: `%s`: lift-pull wins at no mass (it does at %s)" % (cmd, won[:5]))
    else:
        check(False, "README: 'Lift-pull wins at no mass in either' not found")

    friction, rows = run_of(lambda c: "--vary mu3=" in c, "over mu3")
    m = re.search(r"the side push\s+wins from mu3 = (\S+) to (\S+), and at (\S+) no strategy accelerates the box", text)
    if check(m is not None, "README: 'the side push wins from mu3 = A to B, and at C no strategy accelerates' "
             "not found") and rows:
        check_winner_span(rows, float(m.group(1)), float(m.group(2)), "push", friction)
        at = [x for v, x in rows if v == float(m.group(3))]
        check(bool(at) and max(gains(at[0]).values()) <= 0,
              "README: `%s`: no strategy accelerates the box at mu3 = %s (%s)" %
              (friction, m.group(3), at and gains(at[0])))

    printed, rows = run_of(lambda c: "--vary M=" in c and "--set eq6_inertia=-1" in c, "with the printed sign")
    m = re.search(r"there lift-pull wins from (\d+) to (\d+) kg", text)
    if check(m is not None, "README: 'there lift-pull wins from A to B kg' not found") and rows:
        check_winner_span(rows, float(m.group(1)), float(m.group(2)), "lift-pull", printed)


def check_heaviest(text, binary):
    """The heaviest boxes the README quotes are push-pull --heaviest's, to
    the two decimals quoted."""
    m = re.search(r"push and lift-push ([0-9.]+) kg, lift-pull ([0-9.]+) kg\s+\(`build/bin/sparky-dyn push-pull "
                  r"--heaviest`; with `--set mu_L=0.1` push only\s+([0-9.]+) kg\)", text)
    if not check(m is not None, "README: the heaviest boxes of push-pull --heaviest are quoted"):
        return
    def heaviest(extra):
        with tempfile.TemporaryDirectory(prefix="sparky-doc-") as tmp:
            r = run_cmd(binary, "sparky-dyn push-pull --heaviest --format csv" + extra, tmp)
        return {row["strategy"]: float(row["M_max"]) for row in csv.DictReader(io.StringIO(r.out))} if r.rc == 0 else {}
    got, slippery = heaviest(""), heaviest(" --set mu_L=0.1")
    want = [("push", got, m.group(1)), ("lift-push", got, m.group(1)), ("lift-pull", got, m.group(2)),
            ("push", slippery, m.group(3))]
    check(all(name in g and "%.2f" % g[name] == q for name, g, q in want),
          "README: push-pull --heaviest gives %r (README %r)" % ((got, slippery), m.groups()))


def check_full_validity(text, binary):
    """Where the source's mode holds after a step from rest (the full
    model's validity map, at one point): no transient, the closed form's
    acceleration but for the wheels' inertia; at a harder torque the mode
    is left at once."""
    m = re.search(r"`(sparky-dyn simulate --model full --compare [^`]+)`\s+stays in the source's mode for "
                  r"the whole (\S+) s, its largest pitch rate (\S+) rad/s\s+\(to rounding\), its acceleration "
                  r"(\S+) % off the closed form's \((\S+) % with\s+`--wheel-inertia 0`\)\. With `--torque "
                  r"(\S+)` it leaves the source's mode at\s+t = (\S+) s \(the box tips\), and the hand slides "
                  r"up the face from (\S+) s\.", text)
    if not check(m is not None, "README: the full model's validity claim is in the expected words"):
        return
    cmd, dur, rate_q, rel_q, rel0_q, hard, t_left_q, t_slide_q = m.groups()

    def run(c):
        with tempfile.TemporaryDirectory(prefix="sparky-doc-") as tmp:
            r = run_cmd(binary, c + " --format csv -q", tmp)
        return r.rc, (list(csv.DictReader(io.StringIO(r.out))) if r.rc in (0, 4, 5) else [])

    def source(x):
        return (x["wheels"], x["hand"], x["box"]) == ("roll", "stick", "flat")

    def measures(rows):
        left = next((float(x["t"]) for x in rows if not source(x)), None)
        rate = max((abs(float(x["phi_dot"])) for x in rows), default=float("nan"))
        rel = max((abs(float(x["x_dd"]) - float(x["a_qs"])) / abs(float(x["a_qs"])) for x in rows
                   if x["event"] == "none" and x["a_qs"] != "" and abs(float(x["a_qs"])) > 1e-9), default=None)
        return left, rate, rel

    rc, rows = run(cmd)
    left, rate, rel = measures(rows)
    check(rc == 0 and bool(rows) and left is None and rounds_to(float(rows[-1]["t"]), dur),
          "README: `%s` stays in the source's mode for %s s (exit %d, left at %s)" % (cmd, dur, rc, left))
    check(rate <= 1e-9 and rounds_to(rate, rate_q), "README: `%s`: largest pitch rate %s rad/s, to rounding; "
          "the run: %r" % (cmd, rate_q, rate))
    check(rel is not None and rounds_to(100 * rel, rel_q),
          "README: `%s`: acceleration %s %% off the closed form's; the run: %r" % (cmd, rel_q, rel and 100 * rel))
    rc, rows = run(cmd + " --wheel-inertia 0")
    _, _, rel0 = measures(rows)
    check(rc == 0 and rel0 is not None and rel0 <= 1e-9 and rounds_to(100 * rel0, rel0_q),
          "README: with --wheel-inertia 0 the acceleration is the closed form's (%s %%); the run: %r (exit %d)"
          % (rel0_q, rel0, rc))
    rc, rows = run(re.sub(r"--torque \S+", "--torque " + hard, cmd))
    left, _, _ = measures(rows)
    tips = [float(x["t"]) for x in rows if x["box"] == "tip_front"][:1]
    slide = [float(x["t"]) for x in rows if x["hand"] == "slide_up"][:1]
    check(left is not None and rounds_to(left, t_left_q) and tips and rounds_to(tips[0], t_left_q),
          "README: with --torque %s the source's mode is left at t = %s s, the box tipping; the run: %s, tips %s"
          % (hard, t_left_q, left, tips))
    check(bool(slide) and rounds_to(slide[0], t_slide_q),
          "README: with --torque %s the hand slides up the face from %s s; the run: %s" % (hard, t_slide_q, slide))


def check_keys(text):
    """Keys: m1 m2 ... in the README = the keys of data/sparky.params."""
    m = re.search(r"Keys: `([^`]+)`", text)
    if not check(m is not None, "README: the parameter keys are listed"):
        return
    with open(os.path.join(ROOT, "data", "sparky.params")) as f:
        keys = [re.match(r"\s*(\S+)\s*=", ln).group(1) for ln in f if re.match(r"\s*[^#\s]\S*\s*=", ln)]
    check(m.group(1).split() == keys, "README: keys %s; data/sparky.params: %s" % (m.group(1), " ".join(keys)))


def check_make_run(text):
    """`make run` leaves build/out/simulate.csv, push-pull.csv, envelope.csv
    and their PNG plots: the names of cli/cli.mk's run-main recipe."""
    m = re.search(r"`make run` leaves `build/out/([^`]+)`((?:, `[^`]+`)*) and\s+their PNG plots", text)
    if not check(m is not None, "README: the files `make run` leaves are listed"):
        return
    csvs = [m.group(1)] + re.findall(r"`([^`]+)`", m.group(2))
    with open(os.path.join(ROOT, "cli", "cli.mk")) as f:
        mk = f.read()
    recipe = re.search(r"^run-main:.*?\n((?:\t.*\n|[ ].*\n)+)", mk, re.M)
    body = recipe.group(1) if recipe else ""
    made = re.findall(r"--(?:output|plot) \$\(RUN_OUT\)/(\S+)", body)
    want = csvs + [os.path.splitext(c)[0] + ".png" for c in csvs]
    check(sorted(made) == sorted(want), "README: make run leaves %s; run-main writes %s" % (want, made))
    check(re.search(r"^RUN_OUT\s*:?=\s*\$\(BUILD\)/out\s*$", mk, re.M) is not None,
          "README: make run writes into build/out (RUN_OUT in cli/cli.mk)")


def check_exit_statuses(binary, tmp):
    """Exit status 0 ok, 1 runtime failure, 2 usage error or bad input, 3
    (simulate --on-violation fail) a violation ended the run, 4 (simulate)
    the motion jammed, the rows up to there written."""
    r = run_cmd(binary, "sparky-dyn eval --no-such-option", tmp)
    check(r.rc == 2, "README: a usage error exits 2 (got %d)" % r.rc)
    r = run_cmd(binary, "sparky-dyn eval --theta nan", tmp)
    check(r.rc == 2, "README: bad input exits 2 (got %d)" % r.rc)
    r = run_cmd(binary, "sparky-dyn simulate --profile data/profiles/ramp.csv --duration 6 --max-events 2", tmp)
    check(r.rc == 1 and r.out == "", "README: a runtime failure (too many events) exits 1 (got %d)" % r.rc)
    # decelerating forward, the box stops where it would slide backward, a
    # jammed direction (tests/cli/check_cli.c sim_jam_at_stop; found with the
    # source's printed Eq. 6)
    r = run_cmd(binary, "sparky-dyn simulate --set m1=1.5 --set m2=41 --set M=10 --set r1=0.1 --set r2=0.48 "
                "--set l2=0.37 --set mu3=0.88 --set eq6_inertia=-1 --theta 0.59 --phi -0.28 --torque -9 --v0 0.5 "
                "--format csv", tmp)
    rows = r.out.strip().split("\n")
    check(r.rc == 4 and len(rows) > 90 and rows[-1].endswith(",backward,jam") and "jam at t = " in r.err,
          "README: a jammed motion exits 4 with the rows up to the jam (got %d, %d rows)" % (r.rc, len(rows)))
    r = run_cmd(binary, "sparky-dyn simulate --theta 1.4 --torque 35 --duration 1 --on-violation fail --format csv",
                tmp)
    rows = r.out.strip().split("\n")
    check(r.rc == 3 and rows[-1].endswith(",torque") and "--on-violation fail" in r.err,
          "README: --on-violation fail exits 3 with the rows up to the violation (got %d, %r)" % (r.rc, rows[-1:]))


# ---------------------------------------------------------------------------
# docs/protocol.md: the host-only can commands


def check_protocol(binary, text, tmp):
    frames = re.findall(r"^    cansend vcan0 ([0-9A-F]{3})#([0-9A-F]*)\s+# (.*)$", text, re.M)
    if not check(len(frames) >= 2, "protocol.md: the cansend examples are found"):
        return
    log = os.path.join(tmp, "bus.log")
    good = [(i, d, c) for i, d, c in frames if "bad frame" not in c]
    with open(log, "w") as f:
        for k, (i, d, _) in enumerate(good):
            f.write("(1700000000.%06d) vcan0 %s#%s\n" % (k, i, d))
    for m in re.finditer(r"^    (sparky-dyn can decode [^#\n]*)", text, re.M):
        cmd = m.group(1).strip()
        r = run_documented(binary, cmd, tmp, "protocol.md", cwd=tmp)
        lines = r.out.splitlines()
        for (i, d, comment), line in zip(good, lines):
            msg = re.match(r"(\w+)", comment).group(1)
            check(" %s " % msg in line + " " or line.endswith(" " + msg),
                  "protocol.md: %s#%s is a %s; decoded: %s" % (i, d, msg, line))
            for pat, sig in ((r"(\w+) \(id \d+\)", "ParamId"), (r"token (\d+)", "Token"), (r"seq (\d+)", "Seq")):
                v = re.search(pat, comment)
                if v:
                    check("%s=%s" % (sig, v.group(1)) in line.split(),
                          "protocol.md: %s#%s has %s=%s; decoded: %s" % (i, d, sig, v.group(1), line))
        check(len(lines) == len(good), "protocol.md: `%s` decodes %d frames (got %d lines)" %
              (cmd, len(good), len(lines)))
    bad = [(i, d, c) for i, d, c in frames if "bad frame" in c]
    for i, d, comment in bad:
        with open(log, "w") as f:
            f.write("(1700000000.000000) vcan0 %s#%s\n" % (i, d))
        r = run_cmd(binary, "sparky-dyn can decode --input bus.log --strict", tmp, cwd=tmp)
        check(r.rc == 1 and "wrong length" in r.out, "protocol.md: %s#%s (%s) does not decode cleanly: %s %s" %
              (i, d, comment, r.rc, r.out.strip()))
    for cmd in readme_inline(text):
        if cmd.split()[1:] in (["can", "--help"], ["can", "param", "list"]):
            run_documented(binary, cmd, tmp, "protocol.md")


# ---------------------------------------------------------------------------


def main():
    args = sys.argv[1:]
    paths = {"--readme": "README.md", "--man": os.path.join("cli", "sparky-dyn.1"),
             "--protocol": os.path.join("docs", "protocol.md")}
    while len(args) > 1 and args[0] in paths:
        paths[args[0]] = args[1]
        args = args[2:]
    if len(args) != 1:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    binary = os.path.abspath(args[0])
    docs = {}
    for k, p in paths.items():
        with open(p if os.path.isabs(p) else os.path.join(ROOT, p), encoding="utf-8") as f:
            docs[k] = f.read()
    readme = docs["--readme"]

    with tempfile.TemporaryDirectory(prefix="sparky-doc-") as tmp:
        tour = readme_tour(readme)
        check(len(tour) >= 10, "README: the tour block has its examples (found %d)" % len(tour))
        grid_csv = None
        for cmd, comment in tour:
            r = run_documented(binary, cmd, tmp, "README tour")
            if r.rc != 0:
                continue
            check_feasibility(r, cmd, comment, "README tour")
            if cmd.startswith("sparky-dyn eval"):
                check_eval_a(r, cmd, comment)
            if "--profile data/profiles/ramp.csv" in cmd:
                check_ramp(r, comment, binary, cmd, tmp)
            elif cmd.startswith("sparky-dyn simulate --torque"):
                check_decelerate(r, comment)
            elif cmd.startswith("sparky-dyn eval") and "--format table" in cmd:
                check_eval_table(r, comment)
            elif "--track-profile" in cmd:
                check_track_plan(r, comment)
            elif "--stats" in cmd:
                check_stats(r, comment)
                check_inverse_stats(r, comment, binary, cmd, tmp)
            elif "--format npy" in cmd and grid_csv:
                check_npy(r, comment, grid_csv)
            elif cmd.startswith("sparky-dyn push-pull") and "--set" not in cmd:
                check_push_pull_default(r, readme)
            if cmd.startswith("sparky-dyn sweep") and "-o grid.csv" in cmd:
                grid_csv = os.path.join(tmp, "grid.csv")

        subs = []
        h = run_cmd(binary, "sparky-dyn --help", tmp)
        m = re.search(r"^Subcommands:\n((?:  \S.*\n)+)", h.out, re.M)
        if check(h.rc == 0 and m is not None, "sparky-dyn --help lists the subcommands"):
            subs = [ln.split()[0] for ln in m.group(1).splitlines()]
        study_runs = {}
        for cmd in readme_inline(readme):
            cmds = [cmd.replace("SUBCOMMAND", s) for s in subs] if "SUBCOMMAND" in cmd else [cmd]
            for c in cmds:
                r = run_documented(binary, c, tmp, "README")
                if r.rc == 0 and "--help" in c:
                    check(r.out.lower().startswith("usage: "), "README: `%s` prints a usage" % c)
                if r.rc == 0 and "push-pull" in c:
                    study_runs[c] = r

        py = numpy_python()
        examples = man_examples(docs["--man"])
        check(len(examples) >= 10, "man page: the Examples of its sections are found (found %d)" % len(examples))
        for line, text in examples:
            if line.startswith("sparky-dyn "):
                r = run_documented(binary, line, tmp, "man page EXAMPLES")
                if r.rc == 0:
                    check_feasibility(r, line, text, "man page EXAMPLES")
                    if line.startswith("sparky-dyn eval"):
                        check_eval_a(r, line, text, "man page EXAMPLES")
            elif line.startswith("python3 "):
                if py is None:
                    skip("man page EXAMPLES: `%s` (no numpy)" % line)
                    continue
                argv = shlex.split(line)
                p = subprocess.run([py] + argv[1:], cwd=tmp, capture_output=True, text=True)
                ok = p.returncode == 0 and re.fullmatch(r"[-+0-9.e]+", p.stdout.strip()) is not None
                check(ok, "man page EXAMPLES: `%s` exits %d: %s" % (line, p.returncode, p.stderr.strip()[-300:]))
            else:
                check(False, "man page EXAMPLES: a line neither sparky-dyn nor python3: " + line)

        check_study(readme, study_runs, binary)
        check_readme_python(readme, binary, tmp)
        check_heaviest(readme, binary)
        check_full_validity(readme, binary)
        check_keys(readme)
        check_make_run(readme)
        check_exit_statuses(binary, tmp)
        check_protocol(binary, docs["--protocol"], tmp)

    return summary()


if __name__ == "__main__":
    sys.exit(main())
