"""A playbook far beyond any explicit machine (a 10×10 grid of regions, 32 plays: 49 input
and 56 output bits) goes through every command from its symbolic controller: check,
synth, simulate (from the playbook and from the file) and codegen in BDD mode."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from playcall.cli import main
from playcall.controller.jsonio import load_controller
from playcall.controller.symbolic import SymbolicController

from .conftest import ROOT

if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks.generators import grid_playbook_yaml

SCENARIO = """
title: "grid: P1, then P2 with a target, then fuel runs low"
steps: 40
events:
  - {at: 0, call: P1}
  - {at: 14, call: P2}
  - {at: 24, set: {Target_2: true}}
  - {at: 30, set: {Fuel: false}}
"""


@pytest.fixture(scope="module")
def grid(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("grid")
    path = folder / "grid.yaml"
    path.write_text(grid_playbook_yaml(10, 10, 32, seed=0))
    return path


def test_check_synth_simulate_on_a_10x10_grid_with_32_plays(grid: Path) -> None:
    runner = CliRunner()
    result = runner.invoke(main, ["check", str(grid)])
    assert result.exit_code == 0, result.output
    assert "REALIZABLE" in result.output and "verified symbolically" in result.output
    assert "49 inputs (49 bits), 50 outputs (56 bits)" in result.output
    out = grid.parent / "grid.json"
    result = runner.invoke(main, ["synth", str(grid), "-o", str(out)])
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert data["version"] == 2 and data["explicit"] is None
    loaded = load_controller(out)
    assert isinstance(loaded, SymbolicController) and loaded.goal_count == 34
    scenario = grid.parent / "scenario.yaml"
    scenario.write_text(SCENARIO)
    for source in (str(grid), str(out)):
        result = runner.invoke(main, ["simulate", source, str(scenario), "--format", "json"])
        assert result.exit_code == 0, result.output
        steps = json.loads(result.output)["steps"]
        assert len(steps) == 40 and not any(s["events"] for s in steps)
        regions = [s["region"] for s in steps]
        play_1 = next(p for p in ("R_9_4",) if p in regions)  # P1's region, reached
        assert regions.index(play_1) < 14
        assert "Search_1" in steps[regions.index(play_1)]["behaviors"]
        assert "R_3_5" in regions[14:30]  # then P2's
        assert any("Track_2" in s["behaviors"] for s in steps[24:30])
    code = grid.parent / "c"
    result = runner.invoke(
        main, ["codegen", str(out), "--lang", "c", "--mode", "bdd", "-o", str(code)]
    )
    assert result.exit_code == 0, result.output
    if shutil.which("gcc"):
        done = subprocess.run(
            ["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-c",
             str(code / "playcall.c"), "-o", str(code / "playcall.o")],
            capture_output=True, text=True, check=False,
        )
        assert done.returncode == 0, done.stderr
    result = runner.invoke(main, ["check", str(grid), "--explicit", "--max-states", "30"])
    assert result.exit_code == 2 and "more than the limit of" in result.output
    assert "Traceback" not in result.output
