"""forward, inverse, torque_range, envelope, push_pull and residuals
against the CLI on the same inputs, and against the library's promises."""

from __future__ import annotations

import math
import os
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

import sparky
from conftest import cli_rows, run_cli

CASES = [
    # theta, phi, torque, direction, mode, --set
    (1.3, 0.1, 8.0, "forward", "push", {}),
    (1.5, -0.5, -18.0, "backward", "lift-pull", {"M": 40.0}),
    (1.2, 0.3, 12.0, "forward", "lift-push", {}),
    (0.4, 0.0, 40.0, "forward", "push", {}),          # violates constraints: a result
    (1.0, 0.2, 3.0, "rest", "push", {"mu3": 0.7}),
    (1.3, 0.1, 8.0, "forward", "push", {"eq6_inertia": -1.0}),
]

STATE_COLS = [n for n in sparky.forward(1.3, 0.1, 8.0).dtype.names or () if n != "feasible"]


def _set_args(sets: dict[str, float]) -> list[str]:
    out: list[str] = []
    for k, v in sets.items():
        out += ["--set", f"{k}={v!r}"]
    return out


@pytest.mark.parametrize("theta,phi,torque,direction,mode,sets", CASES)
def test_forward_is_eval(cli: Path, theta: float, phi: float, torque: float, direction: str,
                         mode: str, sets: dict[str, float]) -> None:
    row = cli_rows(cli, "eval", "--theta", repr(theta), "--phi", repr(phi), "--torque",
                   repr(torque), "--direction", direction, "--mode", mode, *_set_args(sets))[0]
    s = sparky.forward(theta, phi, torque, direction, mode,  # type: ignore[arg-type]
                       sparky.Params(**sets))
    for col in STATE_COLS:
        assert float(s[col]) == float(row[col]), col  # the same library, bit for bit
    assert bool(s.feasible) == (row["feasible"] == "1")
    assert "|".join(sparky.flag_names(int(s.flag_bits))) == (
        row["flags"] if row["flags"] != "none" else "")


@pytest.mark.parametrize("theta,accel,direction,mode", [
    (1.2, 0.5, "forward", "push"), (1.4, -0.3, "backward", "lift-pull"),
    (1.1, 1.5, "forward", "lift-push")])
def test_inverse_is_eval_accel(cli: Path, theta: float, accel: float, direction: str,
                               mode: str) -> None:
    row = cli_rows(cli, "eval", "--theta", repr(theta), "--phi", "0", "--accel", repr(accel), "--direction",
                   direction, "--mode", mode)[0]
    r = sparky.inverse(theta, 0.0, accel, direction, mode)  # type: ignore[arg-type]
    assert float(r.torque) == float(row["torque"])
    for col in STATE_COLS:
        assert float(r[col]) == float(row[col]), col
    assert math.isclose(float(r.a), accel, rel_tol=1e-12, abs_tol=1e-12)


def test_forward_is_sweep_npy(cli: Path, tmp_path: Path) -> None:
    """The grid of `sweep --format npy --all-columns`, field by field."""
    out = tmp_path / "grid.npy"
    run_cli(cli, "sweep", "--vary", "theta=0.2:1.4:37", "--vary", "torque=-30:40:29",
            "--phi", "0.15", "--all-columns", "--format", "npy", "-o", str(out), "-q")
    ref = np.load(out)
    s = sparky.forward(ref["theta"], 0.15, ref["torque"], on_invalid="nan")
    assert s.shape == ref.shape
    for col in STATE_COLS:
        np.testing.assert_array_equal(s[col], ref[col], err_msg=col)
    np.testing.assert_array_equal(s.feasible, ref["feasible"].astype(bool))
    assert not s.feasible.all() and s.feasible.any()  # the grid shows both


def test_sweep_invalid_points_are_nan_like_npy(cli: Path, tmp_path: Path) -> None:
    out = tmp_path / "grid.npy"
    # mu_L = 0 with a large friction: ill-posed points on the grid
    run_cli(cli, "sweep", "--vary", "theta=0.05:3.1:25", "--vary", "phi=-1.5:1.5:13",
            "--torque", "5", "--set", "mu3=2", "--all-columns", "--format", "npy",
            "-o", str(out), "-q")
    ref = np.load(out)
    s = sparky.forward(ref["theta"], ref["phi"], 5.0, params=sparky.Params(mu3=2.0),
                       on_invalid="nan")
    # with theta and phi varying the CLI evaluates each point with
    # sparky_model_forward, equal to sparky_forward up to rounding (sparky.h)
    invalid = (s.flag_bits & sparky.FLAGS_INVALID) != 0
    np.testing.assert_array_equal(invalid, (ref["flag_bits"] & sparky.FLAGS_INVALID) != 0)
    for col in STATE_COLS:
        if col == "flag_bits":
            continue
        scale = float(np.nanmax(np.abs(ref[col]))) + 1.0
        np.testing.assert_allclose(s[col], ref[col], rtol=0, atol=1e-12 * scale, err_msg=col)
    assert invalid.any()
    assert np.isnan(s.a[invalid]).all() and not np.isnan(s.a[~invalid]).any()
    with pytest.raises(ValueError, match="no physical solution"):
        sparky.forward(ref["theta"], ref["phi"], 5.0, params=sparky.Params(mu3=2.0))


def test_envelope_is_cli(cli: Path) -> None:
    for mode, direction in (("push", "forward"), ("lift-push", "forward"),
                            ("lift-pull", "backward")):
        rows = cli_rows(cli, "envelope", "--mode", mode, "--theta-grid", "0.3:1.5:7",
                        "--phi-grid", "-0.4:0.4:5")
        th = np.array([float(r["theta"]) for r in rows])
        ph = np.array([float(r["phi"]) for r in rows])
        e = sparky.envelope(th, ph, direction, mode)  # type: ignore[arg-type]
        for col in ("a_best", "torque", "torque_lo", "torque_hi", "limit_bits"):
            np.testing.assert_array_equal(e[col], [float(r[col]) for r in rows], err_msg=col)
        np.testing.assert_array_equal(e.feasible, [r["feasible"] == "1" for r in rows])


def test_push_pull_best_over_grid_is_cli(cli: Path) -> None:
    """The CLI's push-pull is the maximum of push_pull's gains over its grid."""
    grid = cli_rows(cli, "envelope", "--theta-grid", "0.5:1.5:11", "--phi-grid", "-0.3:0.3:7")
    th = np.array([float(r["theta"]) for r in grid])
    ph = np.array([float(r["phi"]) for r in grid])
    rows = cli_rows(cli, "push-pull", "--vary", "M=10:90:3", "--theta-grid", "0.5:1.5:11",
                    "--phi-grid", "-0.3:0.3:7")
    for row in rows:
        c = sparky.push_pull(th, ph, params=sparky.Params(M=float(row["M"])))
        gains = []
        for s in sparky.STRATEGIES:
            feas = c[f"feasible_{s}"]
            assert bool(feas.any()) == (row[f"feasible_{s}"] == "1")
            best = float(np.max(np.where(feas, c[f"gain_{s}"], -np.inf)))
            gains.append(best if feas.any() else 0.0)
            if feas.any():
                assert best == float(row[f"gain_{s}"]), s
        winner = int(np.argmax(gains)) if max(gains) > 0 else -1
        assert winner == int(row["winner_index"])


def test_push_pull_winner_rule() -> None:
    c = sparky.push_pull(np.linspace(0.3, 1.5, 13), 0.2)
    lb = c.least_bad_index
    gains = np.stack([c[f"gain_{s}"] for s in sparky.STRATEGIES], axis=-1)
    ok = lb >= 0
    np.testing.assert_array_equal(
        c.winner_index[ok], np.where(gains[ok, lb[ok]] > 0, lb[ok], -1))


def test_torque_range_ends_are_feasible() -> None:
    th, ph = np.meshgrid(np.linspace(0.3, 1.5, 25), np.linspace(-0.5, 0.5, 11), indexing="ij")
    for mode in sparky.MODES:
        direction = "backward" if mode == "lift-pull" else "forward"
        r = sparky.torque_range(th, ph, direction, mode)  # type: ignore[arg-type]
        f = r.feasible
        assert f.any()
        lo = sparky.forward(th[f], ph[f], r.torque_lo[f], direction, mode)  # type: ignore[arg-type]
        hi = sparky.forward(th[f], ph[f], r.torque_hi[f], direction, mode)  # type: ignore[arg-type]
        assert lo.feasible.all() and hi.feasible.all()
        assert (r.torque_lo[~f] == 0).all() and (r.flag_bits[~f] & sparky.FLAG_INFEASIBLE).all()


def test_residuals_of_solutions_vanish() -> None:
    th = np.linspace(0.3, 1.5, 9)[:, None]
    tq = np.linspace(-20, 20, 5)[None, :]
    for direction in sparky.DIRECTIONS:
        s = sparky.forward(th, 0.1, tq, direction)  # type: ignore[arg-type]
        r = sparky.residuals(th, 0.1, tq, s, direction)  # type: ignore[arg-type]
        assert r.shape == (9, 5)
        worst = max(float(np.max(np.abs(r[f]) / r.force_scale)) for f in
                    [f"eq{i}" for i in range(1, 10)] + ["friction"])
        assert worst < 1e-12
    # and a wrong state does not
    s = sparky.forward(1.2, 0.1, 8.0)
    bad = {f: float(s[f]) for f in sparky._api.STATE_FIELDS}
    bad["F_Lx"] += 1.0
    assert abs(float(sparky.residuals(1.2, 0.1, 8.0, bad).eq4)) == pytest.approx(1.0)


def test_flag_names_are_the_library_names() -> None:
    assert list(sparky.FLAGS)[:3] == ["floor", "contact", "contact_dir"]
    assert sparky.flag_names(0) == []
    assert sparky.flag_names(sparky.FLAGS["slip"] | sparky.FLAGS["torque"]) == ["slip", "torque"]


def test_params_file_is_the_cli_default(cli: Path) -> None:
    assert sparky.Params() == sparky.Params(sparky.default_path())
    text = (Path(sparky.default_path())).read_text()
    assert text == (Path(__file__).resolve().parents[2] / "data" / "sparky.params").read_text()


F32_PROGRAM = r"""
#include <stdio.h>
#include <sparky/sparky.h>
#include <sparky_params_default.h>
int main(void) {
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  float th, ph, tq; int dir, mode;
  while (scanf("%a %a %a %d %d", &th, &ph, &tq, &dir, &mode) == 5) {
    sparky_input in = {th, ph, tq};
    sparky_state s;
    sparky_forward(&p, &in, (sparky_direction)dir, (sparky_mode)mode, &s);
    printf("%a %a %a %a %a %a %a %a %a %a %a %u\n", (double)s.a_mps2, (double)s.N_x_N,
           (double)s.N_y_N, (double)s.F_Wx_N, (double)s.F_Wy_N, (double)s.F_Lx_N,
           (double)s.F_Ly_N, (double)s.F_Ox_N, (double)s.F_Oy_N, (double)s.x_p_m,
           (double)s.h_L_m, s.flags);
  }
  return 0;
}
"""


def test_float32_is_libsparky_f32() -> None:
    """dtype=float32 gives what a C program linked with libsparky_f32 computes."""
    root = Path(__file__).resolve().parents[2]
    lib = Path(os.environ.get("SPARKY_LIBDIR", root / "build" / "lib")) / "libsparky_f32.a"
    if not lib.is_file():
        pytest.fail(f"{lib} is missing: run make")
    rng = np.random.default_rng(7)
    n = 400
    th = rng.uniform(0.2, 1.6, n).astype(np.float32)
    ph = rng.uniform(-0.6, 0.6, n).astype(np.float32)
    tq = rng.uniform(-30, 30, n).astype(np.float32)
    with tempfile.TemporaryDirectory() as d:
        exe = Path(d) / "f32"
        subprocess.run(["cc", "-std=c11", "-DSPARKY_SINGLE", f"-I{root}/lib/include",
                        f"-I{root}/firmware/params", "-x", "c", "-", "-x", "none", str(lib), "-o", str(exe)],
                       input=F32_PROGRAM, text=True, check=True)
        for dname, dval in sparky.DIRECTIONS.items():
            for mname, mval in sparky.MODES.items():
                lines = "".join(f"{float(a).hex()} {float(b).hex()} {float(c).hex()} {dval} "
                                f"{mval}\n" for a, b, c in zip(th, ph, tq))
                out = subprocess.run([str(exe)], input=lines, capture_output=True, text=True,
                                     check=True).stdout.split("\n")
                s = sparky.forward(th, ph, tq, dname, mname,  # type: ignore[arg-type]
                                   dtype=np.float32, on_invalid="nan")
                assert s.a.dtype == np.float32
                for k in range(n):
                    vals = out[k].split()
                    ref = [float.fromhex(v) for v in vals[:11]]
                    flags = int(vals[11])
                    if flags & sparky.FLAGS_INVALID:
                        assert s.flag_bits[k] == flags & sparky.FLAGS_INVALID
                        continue
                    got = [float(s[f][k]) for f in STATE_COLS[:11]]
                    assert got == ref, (dname, mname, k)
                    assert int(s.flag_bits[k]) == flags
    d64 = sparky.forward(th, ph, tq)
    assert not np.array_equal(d64.a, s.a.astype(np.float64))  # really the float build


def test_float32_results_match_double_to_float_accuracy() -> None:
    s32 = sparky.forward(1.3, 0.1, 8.0, dtype=np.float32)
    s64 = sparky.forward(np.float32(1.3), np.float32(0.1), 8.0)
    assert s32.F_Oy.dtype == np.float32
    assert float(s32.a) == pytest.approx(float(s64.a), rel=1e-5)
