"""Every error path: bad parameters (files, mappings, the library's rules),
bad inputs, bad options.  Each raises with a message that says what."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import sparky

LIB_RULES = [
    # override, the library's message (sparky_error_name), the key named
    ({"M": 2e6}, "range", "M"),
    ({"M": 1e-4}, "range", "M"),
    ({"m1": -1.0}, "mass", "m1"),
    ({"r1": 0.0}, "length", "r1"),
    ({"e_x": -0.4}, "length", "e_x"),
    ({"g": -9.81}, "gravity", "g"),
    ({"mu3": -0.1}, "friction", "mu3"),
    ({"T_max": -1.0}, "limit", "T_max"),
    ({"l_L": 0.3}, "contact height", "l_L"),
    ({"eq6_inertia": 0.0}, "eq6_inertia", "eq6_inertia"),
]


@pytest.mark.parametrize("override,words,key", LIB_RULES)
def test_library_rejects_params(override: dict[str, float], words: str, key: str) -> None:
    with pytest.raises(ValueError) as e:
        sparky.Params(**override)
    msg = str(e.value)
    assert "invalid parameters for libsparky" in msg
    assert words in msg
    assert f"{key} = " in msg


def test_every_library_error_has_a_name() -> None:
    names = {sparky._core.error_name(c) for c in range(3, 11)}
    assert len(names) == 8 and "unknown error" not in names


@pytest.mark.parametrize("bad,words", [
    ({"M": float("nan")}, "not a finite number"),
    ({"M": float("inf")}, "not a finite number"),
    ({"M": "heavy"}, "not a number"),
    ({"Mass": 1.0}, "unknown key 'Mass'"),
])
def test_bad_override(bad: dict[str, Any], words: str) -> None:
    with pytest.raises(ValueError, match=words):
        sparky.Params(**bad)


def test_mapping_must_be_complete() -> None:
    d = sparky.Params().as_dict()
    assert sparky.Params(d) == sparky.Params()
    del d["mu_L"]
    with pytest.raises(ValueError, match="key 'mu_L' is missing"):
        sparky.Params(d)
    with pytest.raises(TypeError):
        sparky.Params(42)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        sparky.forward(1.3, 0.1, 8.0, params=42)  # type: ignore[arg-type]


FILE_ERRORS = [
    ("m1 = 1\n[section]\n", ":2: sections"),
    ("base = default\nMass = 3\n", ":2: unknown key 'Mass'"),
    ("base = default\nM = 3\nM = 4\n", ":3: key 'M': duplicate (first given on line 2)"),
    ("base = default\nM = heavy\n", ":2: key 'M': value 'heavy' is not a finite number"),
    ("base = default\nM = nan\n", ":2: key 'M': value 'nan' is not a finite number"),
    ("base = default\nM = inf\n", ":2: key 'M': value 'inf' is not a finite number"),
    ("base = default\nM =\n", ":2: key 'M': value '' is missing"),
    ("base = default\nM : 3\n", ":2: key 'M': expected 'key = value'"),
    ("base = default\nM = 3 ; kg\n", ":2: key 'M': ';' is not a comment"),
    ("M = 3\nbase = default\n", ":2: 'base' must come before the keys"),
    ("base = default\nbase = default\n", ":2: 'base' given twice"),
    ("base =\n", ":1: 'base' needs 'default'"),
    ("M = 3\n", "key 'm1' is missing"),
    ("base = default\nM = " + "1" * 200 + "\n", ":2: line too long"),
    ("base = default\nM = -3\n", "invalid parameters for libsparky: mass must be positive"),
]


@pytest.mark.parametrize("text,words", FILE_ERRORS)
def test_file_errors(tmp_path: Path, text: str, words: str) -> None:
    f = tmp_path / "p.params"
    f.write_text(text)
    with pytest.raises(ValueError) as e:
        sparky.Params(f)
    assert words in str(e.value)
    assert str(f) in str(e.value)


def test_file_bases(tmp_path: Path) -> None:
    (tmp_path / "a.params").write_text("base = default\nM = 40  # kg\n")
    (tmp_path / "b.params").write_text("base = a.params\nmu3 = 0.3\n")
    p = sparky.Params(tmp_path / "b.params")
    assert p["M"] == 40.0 and p["mu3"] == 0.3 and p["g"] == 9.81
    (tmp_path / "c.params").write_text("base = d.params\n")
    (tmp_path / "d.params").write_text("base = c.params\n")
    with pytest.raises(ValueError, match="cycle"):
        sparky.Params(tmp_path / "c.params")
    for i in range(10):
        (tmp_path / f"n{i}.params").write_text(f"base = n{i + 1}.params\n")
    (tmp_path / "n10.params").write_text("base = default\n")
    with pytest.raises(ValueError, match="too deep"):
        sparky.Params(tmp_path / "n0.params")
    with pytest.raises(ValueError, match="cannot read"):
        sparky.Params(tmp_path / "missing.params")
    (tmp_path / "nul.params").write_bytes(b"base = default\nM = 1\0 5\n")
    with pytest.raises(ValueError, match="NUL"):
        sparky.Params(tmp_path / "nul.params")
    (tmp_path / "full.params").write_text(sparky.Params(M=33).to_text())
    assert sparky.Params(tmp_path / "full.params") == sparky.Params(M=33)


BAD_INPUTS = [
    (np.nan, 0.1, 8.0, "theta=nan"),
    (1.3, np.inf, 8.0, "phi=inf"),
    (1.3, 0.1, 2e6, "torque=2000000"),
    (5000.0, 0.1, 8.0, "theta=5000"),
    (1.3, 0.1, -np.inf, "torque=-inf"),
]


@pytest.mark.parametrize("theta,phi,torque,words", BAD_INPUTS)
def test_bad_inputs_raise_whatever_on_invalid(theta: float, phi: float, torque: float,
                                              words: str) -> None:
    for on_invalid in ("raise", "nan"):
        with pytest.raises(ValueError) as e:
            sparky.forward(theta, phi, torque, on_invalid=on_invalid)
        assert words in str(e.value)
        assert "input: an input beyond the model's domain" in str(e.value)


def test_bad_input_in_an_array_names_its_index() -> None:
    torque = np.zeros((3, 4))
    torque[2, 1] = np.nan
    torque[0, 3] = 1e7
    with pytest.raises(ValueError, match=r"torque=10000000 \(at index \(0, 3\)\).*2 of 12"):
        sparky.forward(1.3, 0.1, torque)
    with pytest.raises(ValueError, match="accel=nan"):
        sparky.inverse(1.3, 0.1, np.nan)
    for fn in (sparky.torque_range, sparky.envelope, sparky.push_pull):
        with pytest.raises(ValueError, match="theta=nan"):
            fn(np.nan, 0.1)


def test_no_physical_solution() -> None:
    with pytest.raises(ValueError, match=r"theta=0 .*no physical solution \(geometry\)"):
        sparky.forward(0.0, 0.1, 8.0)
    s = sparky.forward([0.0, 1.3], 0.1, 8.0, on_invalid="nan")
    assert np.isnan(s.a[0]) and not np.isnan(s.a[1])
    assert s.flag_bits[0] == sparky.FLAGS["geometry"] and not s.feasible[0]
    for name in s.dtype.names or ():
        if s.dtype[name].kind == "f":
            assert np.isnan(s[name][0]), name
    for fn in (sparky.torque_range, sparky.envelope, sparky.push_pull):
        with pytest.raises(ValueError, match="geometry"):
            fn(0.0, 0.1)
    r = sparky.torque_range(0.0, 0.1, on_invalid="nan")
    assert np.isnan(r.torque_lo) and not r.feasible


def test_inverse_without_a_torque() -> None:
    with pytest.raises(ValueError, match="direction 'rest'"):
        sparky.inverse(1.3, 0.1, 0.5, "rest")
    with pytest.raises(ValueError, match="accel=10000000"):
        sparky.inverse(1.3, 0.1, [0.5, 1e7], on_invalid="nan")


@pytest.mark.parametrize("kw,words", [
    ({"direction": "up"}, "direction must be one of forward, backward, rest"),
    ({"mode": "shove"}, "mode must be one of push, lift-push, lift-pull"),
    ({"dtype": np.int32}, "dtype must be float64"),
    ({"dtype": np.float16}, "dtype must be float64"),
    ({"on_invalid": "ignore"}, "on_invalid must be 'raise' or 'nan'"),
])
def test_bad_options(kw: dict[str, Any], words: str) -> None:
    with pytest.raises(ValueError, match=words):
        sparky.forward(1.3, 0.1, 8.0, **kw)


def test_bad_array_inputs() -> None:
    with pytest.raises(ValueError, match=r"do not broadcast together: theta \(3,\), phi \(\), "
                                         r"torque \(4,\)"):
        sparky.forward(np.ones(3), 0.1, np.ones(4))
    with pytest.raises(TypeError, match="real numbers"):
        sparky.forward("1.3", 0.1, 8.0)
    with pytest.raises(TypeError, match="real numbers"):
        sparky.forward(1.3 + 1j, 0.1, 8.0)


def test_residuals_refuse_what_would_be_nan() -> None:
    s = sparky.forward(1.3, 0.1, 8.0)
    state = {f: float(s[f]) for f in sparky._api.STATE_FIELDS}
    with pytest.raises(ValueError, match="theta=5000"):
        sparky.residuals(5000.0, 0.1, 8.0, state)
    with pytest.raises(ValueError, match="F_Ox=nan"):
        sparky.residuals(1.3, 0.1, 8.0, dict(state, F_Ox=np.nan))
    with pytest.raises(ValueError, match="torque=inf"):
        sparky.residuals(1.3, 0.1, np.inf, state)
    with pytest.raises(ValueError, match="state must have the fields"):
        sparky.residuals(1.3, 0.1, 8.0, {"a": 1.0})


def test_private_module_checks_its_arguments() -> None:
    m = sparky.Params().model()
    out = np.empty(3, dtype=sparky.forward(1.3, 0.1, 8.0).dtype)
    x = np.ones(3)
    K = sparky._core.KIND_STATE
    run = sparky._core.run
    with pytest.raises(TypeError, match="model"):
        run(K, None, (x, x, x), 1, 0, out)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="float64"):
        run(K, m, (x.astype(np.float32), x, x), 1, 0, out)
    with pytest.raises(TypeError, match="aligned"):
        unaligned = np.frombuffer(np.zeros(25, np.uint8).data, np.float64, 3, offset=1)
        run(K, m, (unaligned, x, x), 1, 0, out)
    with pytest.raises(ValueError, match="broadcast"):
        run(K, m, (x, np.ones(4), x), 1, 0, out)
    with pytest.raises(ValueError):  # out smaller than the broadcast of the inputs
        run(K, m, (np.ones(6), x[:1], x[:1]), 1, 0, out)
    with pytest.raises(TypeError, match="out must be"):
        run(K, m, (x, x, x), 1, 0, np.empty(3))
    with pytest.raises(ValueError, match="takes 3 inputs"):
        run(K, m, (x, x), 1, 0, out)
    with pytest.raises(ValueError, match="no loop"):
        run(sparky._core.KIND_RESIDUALS, m, (x, x, x), 1, 0, out)
    with pytest.raises(TypeError, match="not the row"):
        sparky._core.point(K, m, (1.0, 0.1, 8.0), 1, 0, np.dtype(np.float64))
    assert sparky._core.point(K, m, (1.0, 0.1, "8"), 1, 0, out.dtype) is None
    assert sparky._core.point(K, m, (1.0, 0.1, 2**70), 1, 0, out.dtype) is None
    with pytest.raises(ValueError):
        sparky._core.Model([1.0] * 14, False)
