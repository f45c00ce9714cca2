"""The fleet commands: exit codes, refusals, and `playcall fleet --embedded` end to end."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest
from click.testing import CliRunner

from playcall.cli import command, main
from playcall.controller.jsonio import save_controller
from playcall.fleet.missionlog import read_records
from tests.test_fleet_helpers import free_port, isr_controller, write_fleet


def test_the_fleet_commands_are_in_the_one_command_group() -> None:
    result = CliRunner().invoke(main, ["--help"])
    assert result.exit_code == 0
    for name in ("vehicle", "call", "status", "fleet", "replay"):
        assert f"  {name} " in result.output
        assert command(name).name == name
        assert command(name).callback.__module__ == "playcall.cli.fleet"


def test_fleet_embedded_runs_the_script_and_writes_a_replayable_log(tmp_path: Path) -> None:
    script = (
        "script:\n"
        "  - {at: 0.2, call: TrackTargetBC, team: bc-team}\n"
        "  - {at: 0.4, call: SearchForest, vehicle: uav-3}\n"
    )
    fleet = write_fleet(tmp_path, extra=script)
    log = tmp_path / "mission.db"
    runner = CliRunner()
    result = runner.invoke(
        main,
        [
            *("fleet", str(fleet), "--embedded", "--duration", "2"),
            *("--log", str(log), "--status-every", "1"),
        ],
    )
    assert result.exit_code == 0, result.output
    assert "fleet test: 3 vehicles (embedded)" in result.output
    assert "call TrackTargetBC -> team bc-team" in result.output
    final = result.output.split("final\n", 1)[1].splitlines()
    rows = {line.split()[0]: line.split() for line in final[1:4]}
    assert rows["uav-1"][2] == "TrackTargetBC" and rows["uav-3"][2] == "SearchForest"
    replayed = runner.invoke(main, ["replay", str(log)])
    assert replayed.exit_code == 0, replayed.output
    kinds = {r.kind for r in read_records([log])}
    assert {"call-sent", "call", "transition", "task"} <= kinds


def test_vehicle_refuses_a_controller_for_other_vehicles(tmp_path: Path) -> None:
    other = tmp_path / "other.json"
    save_controller(replace(isr_controller(), vehicles=("ugv-9",)), other)
    fleet = write_fleet(tmp_path)
    result = CliRunner().invoke(
        main, ["vehicle", "--id", "uav-1", "--fleet", str(fleet), "--controller", str(other)]
    )
    assert result.exit_code == 2
    assert "is not for vehicle uav-1: it lists ugv-9" in result.output


def test_vehicle_unknown_id_and_invalid_fleet(tmp_path: Path) -> None:
    fleet = write_fleet(tmp_path)
    runner = CliRunner()
    unknown = runner.invoke(main, ["vehicle", "--id", "uav-9", "--fleet", str(fleet)])
    assert unknown.exit_code == 2 and "vehicle 'uav-9' is not in fleet 'test'" in unknown.output
    bad = tmp_path / "bad.yaml"
    bad.write_text("fleet: x\nvehicles: []\n", encoding="utf-8")
    invalid = runner.invoke(main, ["vehicle", "--id", "uav-1", "--fleet", str(bad)])
    assert invalid.exit_code == 2 and "1 error" in invalid.output


def test_call_usage_errors(tmp_path: Path) -> None:
    fleet = str(write_fleet(tmp_path))
    runner = CliRunner()
    both = runner.invoke(
        main, ["call", "P", "--fleet", fleet, "--vehicle", "uav-1", "--team", "all"]
    )
    assert both.exit_code == 2
    neither = runner.invoke(main, ["call", "--fleet", fleet, "--vehicle", "uav-1"])
    assert neither.exit_code == 2
    unknown = runner.invoke(main, ["call", "Nope", "--fleet", fleet, "--team", "bc-team"])
    assert unknown.exit_code == 2 and "has no play Nope" in unknown.output
    team = runner.invoke(main, ["call", "SearchForest", "--fleet", fleet, "--team", "ghosts"])
    assert team.exit_code == 2 and "team 'ghosts' is not in fleet" in team.output


def test_tools_without_an_operator_fail_clearly(tmp_path: Path) -> None:
    pytest.importorskip("zenoh")
    fleet = str(write_fleet(tmp_path, port=free_port()))
    result = CliRunner().invoke(main, ["status", "--fleet", fleet, "--format", "json"])
    assert result.exit_code == 2
    assert "cannot open a Zenoh session" in result.output
    assert "is the operator" in result.output


def test_replay_json_output(tmp_path: Path) -> None:
    fleet = write_fleet(tmp_path)
    log = tmp_path / "m.db"
    runner = CliRunner()
    assert (
        runner.invoke(main, ["fleet", str(fleet), "--duration", "0.3", "--log", str(log)]).exit_code
        == 0
    )
    result = runner.invoke(main, ["replay", str(log), "--format", "json"])
    data = json.loads(result.output)
    assert data["ok"] is True and data["boots"] == 3 and data["divergence"] is None


def test_an_agent_whose_parent_is_gone_before_it_starts_stops(tmp_path: Path) -> None:
    """The fleet runner passes its pid: an agent started by a runner that died meanwhile
    (here: a pid that is not its parent) stops at once instead of running as an orphan,
    whoever adopted it."""
    import subprocess
    import sys

    fleet = write_fleet(tmp_path)
    done = subprocess.run(
        [
            *(sys.executable, "-m", "playcall.cli.vehicle", "--id", "uav-1"),
            *("--fleet", str(fleet), "--simulate", "--exit-with-parent"),
            *("--parent-pid", str(2**22 + 12345)),
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    assert "up (boot" not in done.stderr  # it never came up on the bus
