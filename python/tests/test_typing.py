"""mypy --strict over the package, its tests and examples (python/pyproject.toml)."""

from __future__ import annotations

import os
from pathlib import Path

from mypy import api


def test_mypy_strict() -> None:
    root = Path(__file__).resolve().parents[1]
    cache = os.environ.get("MYPY_CACHE_DIR", str(root.parent / "build" / "python" / "mypy-cache"))
    cwd = os.getcwd()
    os.chdir(root)
    try:
        out, err, status = api.run(["--cache-dir", cache, "--config-file", "pyproject.toml"])
    finally:
        os.chdir(cwd)
    assert status == 0, out + err
