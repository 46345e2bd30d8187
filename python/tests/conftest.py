"""Shared fixtures: the CLI the package is held to, and a runner for it."""

from __future__ import annotations

import csv
import io
import os
import subprocess
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
ROOT = Path(os.environ.get("SPARKY_SOURCE_ROOT", HERE.parent.parent)).resolve()


def cli_path() -> Path:
    """build/bin/sparky-dyn (or $SPARKY_DYN): the reference for every number."""
    return Path(os.environ.get("SPARKY_DYN", ROOT / "build" / "bin" / "sparky-dyn"))


@pytest.fixture(scope="session")
def cli() -> Path:
    path = cli_path()
    if not path.is_file():
        pytest.fail(f"{path} is missing: run make (the tests compare with the CLI)")
    return path


def run_cli(cli: Path, *args: str) -> str:
    """Run the CLI (exit 0 required); its stdout."""
    proc = subprocess.run([str(cli), *args], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, f"sparky-dyn {' '.join(args)}: exit {proc.returncode}: {proc.stderr}"
    return proc.stdout


def cli_rows(cli: Path, *args: str) -> list[dict[str, str]]:
    """The CLI's CSV output as rows of column -> text."""
    return list(csv.DictReader(io.StringIO(run_cli(cli, *args, "--format", "csv", "-q"))))
