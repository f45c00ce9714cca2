"""`playcall explain` on six hand-made unrealizable playbooks, one cause each."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from playcall.cli import main
from playcall.pipeline import load_spec
from playcall.synthesis import SolverOptions, solve
from playcall.verify.explain import explain, restrict

from .conftest import ISR, ROOT

CASES = ROOT / "tests" / "playbooks" / "unrealizable"

# playbook -> (elements that must be in the core, suggestion code)
EXPECTED = {
    "far-mission-sensor": ({("play", "Patrol"), ("map", "A"), ("map", "D")}, "far-mission-sensor"),
    "shared-behavior-unmerged": (
        {("play", "SearchBC"), ("play", "SearchF")},
        "contradictory-shared-behavior",
    ),
    "unreachable-play-region": (
        {("play", "SurveyIsland"), ("initial", "sys")},
        "unreachable-play-region",
    ),
    "unreachable-contingency-region": (
        {("contingency", "refuel"), ("initial", "sys")},
        "unreachable-contingency-region",
    ),
    "guarantee-conflict": ({("play", "SearchBC"), ("guarantee", "1")}, "guarantee-conflict"),
    "initial-conflict": ({("guarantee", "1"), ("initial", "sys")}, "initial-conflict"),
}


def _realizable(spec) -> bool:  # type: ignore[no-untyped-def]
    return solve(spec, options=SolverOptions(realizability_only=True)).realizable


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_explain_names_the_cause_with_a_minimal_core(name: str) -> None:
    loaded = load_spec(CASES / f"{name}.yaml")
    assert not _realizable(loaded.spec)
    result = explain(loaded.spec, loaded.playbook)
    assert not result.realizable
    keys = {e.key for e in result.core}
    must, code = EXPECTED[name]
    assert must <= keys, keys
    assert code in {s.code for s in result.suggestions}
    # the core itself is unrealizable, and removing any one element makes it realizable
    assert not _realizable(restrict(loaded.spec, keys))
    for key in keys:
        assert _realizable(restrict(loaded.spec, keys - {key})), key
    assert result.minimal
    # every core element points into the playbook file
    assert all(
        e.location is not None and e.location.line > 0 for e in result.core if e.kind != "mutex"
    )
    # the counter-play is a concrete run in playbook terms
    assert result.counterplay is not None
    if result.counterplay.reason != "initial":
        assert result.counterplay.steps


def test_far_mission_sensor_counterplay_flips_the_sensor() -> None:
    loaded = load_spec(CASES / "far-mission-sensor.yaml")
    play = explain(loaded.spec, loaded.playbook).counterplay
    assert play is not None and play.reason == "liveness" and play.loop_start is not None
    loop = play.steps[play.loop_start :]
    alarms = {dict(s.view.sensors)["Alarm"] for s in loop}
    assert alarms == {True, False}  # the environment flips Alarm inside the loop
    assert {s.view.region for s in loop} >= {"B", "C"}  # the vehicle does try to move


def test_suggested_assumption_makes_far_mission_sensor_realizable(tmp_path: Path) -> None:
    text = (CASES / "far-mission-sensor.yaml").read_text()
    loaded = load_spec(CASES / "far-mission-sensor.yaml")
    suggestion = next(
        s
        for s in explain(loaded.spec, loaded.playbook).suggestions
        if s.code == "far-mission-sensor"
    )
    assert "holds_until: Respond" in suggestion.fix
    fixed = text.replace("Alarm: {kind: mission}", "Alarm: {kind: mission, holds_until: Respond}")
    assert fixed != text
    path = tmp_path / "fixed.yaml"
    path.write_text(fixed)
    result = CliRunner().invoke(main, ["check", str(path)])
    assert result.exit_code == 0, result.output
    assert "REALIZABLE" in result.output


def test_cli_explain_text_and_json() -> None:
    runner = CliRunner()
    path = CASES / "guarantee-conflict.yaml"
    text = runner.invoke(main, ["explain", str(path)])
    assert text.exit_code == 1
    assert "guarantee 1: G !R_BC" in text.output
    assert "guarantee-conflict.yaml:17" in text.output
    data = runner.invoke(main, ["explain", str(path), "--format", "json"])
    assert data.exit_code == 1
    parsed = json.loads(data.output)
    assert parsed["realizable"] is False and parsed["minimal"] is True
    assert {c["kind"] for c in parsed["core"]} == {"play", "guarantee"}
    assert parsed["counterplay"]["steps"]


def test_check_summarises_the_core_and_exits_1() -> None:
    result = CliRunner().invoke(main, ["check", str(CASES / "initial-conflict.yaml")])
    assert result.exit_code == 1
    assert "UNREALIZABLE" in result.output and "unrealizable core" in result.output


def test_explain_realizable_playbook_exits_0() -> None:
    result = CliRunner().invoke(main, ["explain", str(ISR)])
    assert result.exit_code == 0
    assert "REALIZABLE" in result.output
