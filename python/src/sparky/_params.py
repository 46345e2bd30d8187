"""Parameter sets: the default Sparky, parameter files and mappings."""

from __future__ import annotations

import math
import os
from collections.abc import Iterator, Mapping
from importlib import resources
from pathlib import Path
from typing import Union

from . import _core

#: Parameter keys in the library's field order (sparky_params), as in
#: data/sparky.params.
KEYS: tuple[str, ...] = (
    "m1", "m2", "M", "r1", "r2", "l2", "mu3", "g", "e_x", "e_y",
    "l_L", "mu_w", "mu_L", "T_max", "eq6_inertia",
)

#: SI unit of each key ("" for coefficients and eq6_inertia).
UNITS: dict[str, str] = {
    "m1": "kg", "m2": "kg", "M": "kg", "r1": "m", "r2": "m", "l2": "m", "mu3": "",
    "g": "m/s^2", "e_x": "m", "e_y": "m", "l_L": "m", "mu_w": "", "mu_L": "",
    "T_max": "N*m", "eq6_inertia": "",
}

#: Most files in one chain of bases, the largest file and the longest line
#: (before a '#' comment): the CLI's limits (cli/paramfile.h).
MAX_FILES = 8
MAX_BYTES = 1 << 20
MAX_LINE = 197

PathLike = Union[str, "os.PathLike[str]"]
_KEYLIST = " ".join(KEYS)


def default_path() -> Path:
    """The default parameter file shipped with the package (data/sparky.params)."""
    return Path(str(resources.files("sparky.data").joinpath("sparky.params")))


def _number(text: str) -> float | None:
    """A finite number in the file's syntax, or None."""
    try:
        v = float(text)
    except ValueError:
        return None
    if not math.isfinite(v) or text.strip().lower().lstrip("+-") in ("nan", "inf", "infinity"):
        return None
    return v


def _read_text(path: Path) -> str:
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_BYTES + 1)
    except OSError as e:
        raise ValueError(f"{path}: cannot read the parameter file: {e.strerror}") from None
    if len(data) > MAX_BYTES:
        raise ValueError(f"{path}: larger than {MAX_BYTES} bytes: not a parameter file")
    if b"\0" in data:
        raise ValueError(f"{path}: a NUL byte: not a parameter file")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not UTF-8 text") from None


def _parse_one(path: Path) -> tuple[str | None, dict[str, float]]:
    """One file's `base` directive (or None) and its keys, checked strictly."""
    base: str | None = None
    values: dict[str, float] = {}
    lines_of: dict[str, int] = {}
    for lineno, raw in enumerate(_read_text(path).splitlines(), start=1):
        line = raw.split("#", 1)[0]
        if len(line) > MAX_LINE:
            raise ValueError(f"{path}:{lineno}: line too long (at most {MAX_LINE} characters "
                             "before a '#' comment)")
        text = line.strip()
        if not text:
            continue
        key = text.split("=", 1)[0].strip() if "=" in text else text.split()[0]
        if text.startswith("["):
            raise ValueError(f"{path}:{lineno}: sections ('{text}') are not allowed")
        if ";" in text:
            raise ValueError(f"{path}:{lineno}: key '{key}': ';' is not a comment character "
                             "(comments start with '#')")
        if "=" not in text:
            raise ValueError(f"{path}:{lineno}: key '{key}': expected 'key = value' "
                             "(':' is not a delimiter)")
        name, value = (s.strip() for s in text.split("=", 1))
        if name == "base":
            if base is not None:
                raise ValueError(f"{path}:{lineno}: 'base' given twice")
            if values:
                raise ValueError(f"{path}:{lineno}: 'base' must come before the keys "
                                 "(they override the set it names)")
            if not value:
                raise ValueError(f"{path}:{lineno}: 'base' needs 'default' or a parameter "
                                 "file's name")
            base = value
            continue
        if name not in UNITS:
            raise ValueError(f"{path}:{lineno}: unknown key '{name}' (keys: {_KEYLIST})")
        if name in values:
            raise ValueError(f"{path}:{lineno}: key '{name}': duplicate (first given on line "
                             f"{lines_of[name]})")
        v = _number(value)
        if v is None:
            what = "is missing" if not value else "is not a finite number"
            raise ValueError(f"{path}:{lineno}: key '{name}': value '{value}' {what}")
        values[name] = v
        lines_of[name] = lineno
    return base, values


def load_file(path: PathLike) -> dict[str, float]:
    """Every key of a parameter file, its bases resolved (the CLI's format).

    Raises
    ------
    ValueError
        With the file, the line and the key, for every kind of error.
    """
    chain: list[dict[str, float]] = []
    seen: list[Path] = []
    current = Path(path)
    while True:
        resolved = current.resolve()
        if resolved in seen:
            raise ValueError(f"{current}: is in the chain already: the bases form a cycle")
        if len(seen) == MAX_FILES:
            raise ValueError(f"{current}: too deep (at most {MAX_FILES} files in a chain of bases)")
        seen.append(resolved)
        base, values = _parse_one(current)
        chain.append(values)
        if base is None:
            missing = [k for k in KEYS if k not in values]
            if missing:
                raise ValueError(f"{current}: key '{missing[0]}' is missing (every key must be "
                                 "given, or a first line 'base = default' overlays the default "
                                 "set)")
            break
        current = default_path() if base == "default" else current.parent / base
    merged: dict[str, float] = {}
    for values in reversed(chain):
        merged.update(values)
    return merged


class Params(Mapping[str, float]):
    """A checked parameter set of robot, object and contacts (SI units).

    Parameters
    ----------
    source : None, str, os.PathLike or Mapping, optional
        None: the default Sparky (data/sparky.params, shipped with the
        package).  A path: a parameter file in the CLI's format (``key =
        value``, ``#`` comments, ``base = default`` or ``base = FILE``).  A
        mapping: every key of :data:`KEYS`, each a finite number.
    **overrides : float
        Keys set over the source, as the CLI's ``--set KEY=VALUE``.

    Raises
    ------
    ValueError
        A file error (file, line and key named), an unknown or missing key,
        a value that is not a finite number, or a set the library rejects
        (``sparky_params_validate``; the message is ``sparky_error_name``'s,
        with the keys that break the rule).

    Notes
    -----
    A Params is immutable and maps each key to its value; :meth:`replace`
    gives a changed copy.  The float32 build checks the set again when it
    is first used with ``dtype=np.float32`` (the thresholds are then
    compared in float).

    Examples
    --------
    >>> import sparky
    >>> p = sparky.Params(M=40)
    >>> p["M"]
    40.0
    """

    __slots__ = ("_values", "_models", "_origin")

    def __init__(self, source: None | PathLike | Mapping[str, float] = None, /,
                 **overrides: float) -> None:
        if source is None:
            values = load_file(default_path())
            origin = "params"
        elif isinstance(source, Mapping):
            values = self._from_mapping(source)
            origin = "params"
        elif isinstance(source, (str, os.PathLike)):
            values = load_file(source)
            origin = os.fspath(source)
        else:
            raise TypeError("Params(source): None, a file name or a mapping of keys to numbers")
        for key, value in overrides.items():
            values[key] = self._checked_value(key, value)
        self._values: dict[str, float] = values
        self._origin = origin
        self._models: dict[bool, _core.Model] = {}
        self.model(single=False)

    @staticmethod
    def _checked_value(key: str, value: object) -> float:
        if key not in UNITS:
            raise ValueError(f"unknown key '{key}' (keys: {_KEYLIST})")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            try:
                v = float(value)  # type: ignore[arg-type]
            except (TypeError, ValueError):
                raise ValueError(f"key '{key}': value {value!r} is not a number") from None
        else:
            v = float(value)
        if not math.isfinite(v):
            raise ValueError(f"key '{key}': value {value!r} is not a finite number")
        return v

    @classmethod
    def _from_mapping(cls, m: Mapping[str, float]) -> dict[str, float]:
        values = {k: cls._checked_value(k, v) for k, v in m.items()}
        missing = [k for k in KEYS if k not in values]
        if missing:
            raise ValueError(f"key '{missing[0]}' is missing (a mapping gives every key: "
                             f"{_KEYLIST}; or use Params(**overrides) over the default set)")
        return values

    @staticmethod
    def valid(values: Mapping[str, float], single: bool = False) -> bool:
        """True when the library accepts the complete set `values`
        (sparky_params_check() of libsparky, or libsparky_f32 for single)."""
        return _core.Model([float(values[k]) for k in KEYS], single).check_bits == 0

    @classmethod
    def from_file(cls, path: PathLike) -> Params:
        """The parameter set of a file (as ``Params(path)``)."""
        return cls(path)

    def replace(self, **overrides: float) -> Params:
        """A copy with some keys changed, checked again."""
        return Params(self._values, **overrides)

    def as_dict(self) -> dict[str, float]:
        """The keys and values, in the library's order."""
        return {k: self._values[k] for k in KEYS}

    def to_text(self) -> str:
        """The set as a complete parameter file (every key, with its unit)."""
        lines = ["# sparky parameters (SI units)"]
        for k in KEYS:
            unit = f"  # {UNITS[k]}" if UNITS[k] else ""
            lines.append(f"{k} = {self._values[k]!r}{unit}")
        return "\n".join(lines) + "\n"

    def model(self, single: bool = False) -> _core.Model:
        """The library's checked model of this set (``sparky_model_init``).

        Raises
        ------
        ValueError
            When the library (double, or float for ``single``) rejects the set.
        """
        m = self._models.get(single)
        if m is None:
            m = _core.Model([self._values[k] for k in KEYS], single)
            if m.check_bits != 0:
                raise ValueError(self._message(m, single))
            self._models[single] = m
        return m

    def _message(self, m: _core.Model, single: bool) -> str:
        """The library's message for a rejected set, with the keys at fault."""
        name = _core.error_name(m.first_error, single)
        reference = load_file(default_path())
        culprits = []
        for k in KEYS:
            trial = dict(reference, **{k: self._values[k]})
            if k in ("l_L", "e_y"):
                trial["l_L"], trial["e_y"] = self._values["l_L"], self._values["e_y"]
            if _core.Model([trial[j] for j in KEYS], single).check_bits != 0:
                culprits.append(f"{k} = {self._values[k]!r}")
        build = "libsparky_f32" if single else "libsparky"
        where = f" ({', '.join(culprits)})" if culprits else ""
        return f"{self._origin}: invalid parameters for {build}: {name}{where}"

    def __getitem__(self, key: str) -> float:
        return self._values[key]

    def __iter__(self) -> Iterator[str]:
        return iter(KEYS)

    def __len__(self) -> int:
        return len(KEYS)

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Params):
            return self.as_dict() == other.as_dict()
        return NotImplemented

    def __hash__(self) -> int:
        return hash(tuple(self._values[k] for k in KEYS))

    def __repr__(self) -> str:
        inner = ", ".join(f"{k}={self._values[k]!r}" for k in KEYS)
        return f"Params({inner})"
