"""python/examples/ runs and agrees with the CLI it stands beside."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from conftest import cli_rows

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_best_strategy_by_mass_is_push_pull(cli: Path, tmp_path: Path) -> None:
    png = tmp_path / "best.png"
    p = subprocess.run([sys.executable, str(EXAMPLES / "best_strategy_by_mass.py"), str(png)],
                       capture_output=True, text=True, check=False,
                       env=dict(os.environ, MPLBACKEND="Agg"))
    assert p.returncode == 0, p.stderr
    assert png.stat().st_size > 0
    rows = cli_rows(cli, "push-pull", "--vary", "M=5:100:96")
    lines = p.stdout.splitlines()
    for j, name in enumerate(("push", "lift_push", "lift_pull")):
        won = [float(r["M"]) for r in rows if r["winner_index"] == str(j)]
        want = f"{name}: wins at {len(won)} masses" + (
            f", {min(won):g} to {max(won):g} kg" if won else "")
        assert lines[j] == want
    none = [float(r["M"]) for r in rows if r["winner_index"] == "-1"]
    assert lines[3] == (f"none accelerates the box from {min(none):g} kg" if none
                        else "some strategy accelerates the box at every mass")
