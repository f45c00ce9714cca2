"""Vacuous realizability is an error (issue 12, item 2): assumptions that can never hold.

A playbook is vacuous when the vehicle wins without its goals (the game with every goal
replaced by false is realizable): `check` and `synth` then exit 1 with the headline "the
assumptions can never hold: ..." and a minimal set of the conflicting assumptions, and
`--allow-vacuous` restores the old answer.
"""

from __future__ import annotations

import glob
import json
from dataclasses import replace
from pathlib import Path

import pytest
from click.testing import CliRunner

from playcall.cli import main
from playcall.errors import VacuousSpecification
from playcall.ltl.ast import Const
from playcall.pipeline import load_spec, synthesize, synthesized_controller
from playcall.playbook import parse_playbook
from playcall.spec.compiler import compile_playbook
from playcall.spec.model import GR1Spec, SpecFormula
from playcall.synthesis import SolverOptions, solve
from playcall.verify.explain import explain
from playcall.verify.vacuity import find_vacuity, is_vacuous

from .conftest import ROOT

BASE = """\
playbook: comms
vehicles: [v1]
hub: Base
regions: {Base: {}, Field: {}}
adjacency: star
behaviors: {Survey: {task: AreaSearchTask}, Upload: {task: LoiterTask}}
sensors:
  CommsLink: {kind: mission}
  Power: {kind: health}
plays:
  SurveyField:
    behavior_1: Survey
    region_1: Field
    mission_sensor: CommsLink
    behavior_2: Upload
    region_2: Base
    health: [Power]
"""

# assumptions -> (kind, the assumption-side parts of the core)
CASES = {
    "contradictory-liveness": (
        '["G !CommsLink", "GF CommsLink"]',
        "unsatisfiable",
        {("assumption", "1"), ("assumption", "2")},
    ),
    "stops-the-world": ('["G (X Power & X !Power)"]', "unsatisfiable", {("assumption", "1")}),
    "no-initial-input": (
        '["CommsLink"]',
        "no-initial-input",
        {("assumption", "1"), ("initial", "env")},
    ),
    # the environment's initial condition is in this core: without it some initial input
    # (a play called with its sensors set) meets the vehicle's initial state with no output
    "forced": (
        '["G (Field -> X !Power)", "GF Power"]',
        "forced",
        {("assumption", "1"), ("assumption", "2"), ("initial", "env")},
    ),
}


def _spec(assumptions: str) -> GR1Spec:
    return compile_playbook(parse_playbook(BASE + f"assumptions: {assumptions}\n", "comms.yaml"))


def _write(tmp_path: Path, assumptions: str) -> Path:
    path = tmp_path / "comms.yaml"
    path.write_text(BASE + f"assumptions: {assumptions}\n", encoding="utf-8")
    return path


def _without_goals(spec: GR1Spec) -> GR1Spec:
    return replace(spec, sys_liveness=(SpecFormula(Const(False), (), "false"),))


def _realizable(spec: GR1Spec, semantics: str = "slugs") -> bool:
    options = SolverOptions(realizability_only=True)
    return solve(spec, semantics=semantics, options=options).realizable  # type: ignore[arg-type]


@pytest.mark.parametrize("name", sorted(CASES))
def test_find_vacuity_names_the_reason_and_a_minimal_core(name: str) -> None:
    assumptions, kind, core = CASES[name]
    spec = _spec(assumptions)
    assert _realizable(spec)
    assert _realizable(_without_goals(spec))  # the definition: the goals do not matter
    vacuity = find_vacuity(spec)
    assert vacuity is not None
    assert vacuity.kind == kind
    assert {e.key for e in vacuity.core} == core
    assert vacuity.minimal
    assert vacuity.headline.startswith("the assumptions can never hold: ")
    assert all(e.location is not None and e.location.line > 0 for e in vacuity.core)


def test_realizable_examples_are_not_vacuous() -> None:
    paths = sorted(
        {
            *glob.glob(str(ROOT / "examples" / "**" / "*.yaml"), recursive=True),
            *glob.glob(str(ROOT / "tests" / "playbooks" / "*.yaml")),
            *glob.glob(str(ROOT / "docs" / "tutorial" / "*.yaml")),
        }
    )
    checked = 0
    for path in paths:
        try:
            loaded = load_spec(path)
        except Exception:  # fleets, scenarios, invalid playbooks
            continue
        solution = solve(loaded.spec, options=SolverOptions(realizability_only=True))
        if solution.realizable:
            checked += 1
            assert not is_vacuous(solution), path
    assert checked >= 5


def test_is_vacuous_agrees_with_the_goal_free_game() -> None:
    """is_vacuous (a fixpoint on the solver's relation) decides exactly whether the game
    with every goal replaced by false is realizable, under both semantics."""
    variants = [
        "[]",
        '["GF CommsLink"]',
        '["G (CommsLink -> X CommsLink)"]',
        '["G (Field -> X !Power)"]',
        '["G (Field -> X !Power)", "GF Power"]',
        '["G (Upload -> X !CommsLink)", "GF CommsLink"]',
        '["G !CommsLink", "GF CommsLink"]',
        '["G (Survey -> X Power)", "GF !Power"]',
        '["G (X CommsLink -> X Power)", "GF !Power", "GF CommsLink"]',
    ]
    for assumptions in variants:
        spec = _spec(assumptions)
        for semantics in ("slugs", "robotics"):
            solution = solve(spec, semantics=semantics)  # type: ignore[arg-type]
            if not solution.realizable:
                continue
            expected = _realizable(_without_goals(spec), semantics)
            assert is_vacuous(solution) == expected, (assumptions, semantics)


def test_synthesize_raises_a_typed_error_unless_allowed() -> None:
    spec = _spec('["G !CommsLink", "GF CommsLink"]')
    with pytest.raises(VacuousSpecification) as info:
        synthesize(spec)
    assert info.value.vacuity.kind == "unsatisfiable"
    assert "the assumptions can never hold" in str(info.value)
    result = synthesize(spec, allow_vacuous=True)
    assert result.realizable and result.vacuous and result.controller is not None
    assert not synthesize(compile_playbook(parse_playbook(BASE, "ok.yaml"))).vacuous
    with pytest.raises(VacuousSpecification):
        synthesized_controller(spec, cache=True)


def test_check_exits_1_with_the_headline_and_the_core(tmp_path: Path) -> None:
    path = _write(tmp_path, '["G !CommsLink", "GF CommsLink"]')
    runner = CliRunner()
    for extra in ([], ["--realizability-only"]):
        result = runner.invoke(main, ["check", str(path), *extra])
        assert result.exit_code == 1, result.output
        assert "VACUOUS: the assumptions can never hold: " in result.output
        assert "REALIZABLE" not in result.output
        assert "assumption 1: G !CommsLink (" in result.output
        assert "assumption 2: GF CommsLink (" in result.output
        assert "comms.yaml:" in result.output
    allowed = runner.invoke(main, ["check", str(path), "--allow-vacuous"])
    assert allowed.exit_code == 0, allowed.output
    assert "REALIZABLE" in allowed.output and "VACUOUS" not in allowed.output


def test_synth_writes_no_file_unless_allowed(tmp_path: Path) -> None:
    path = _write(tmp_path, '["G !CommsLink", "GF CommsLink"]')
    out = tmp_path / "out" / "c.json"
    runner = CliRunner()
    result = runner.invoke(main, ["synth", str(path), "-o", str(out)])
    assert result.exit_code == 1
    assert "the assumptions can never hold" in result.output
    assert "no controller written" in result.output
    assert not out.exists()
    allowed = runner.invoke(main, ["synth", str(path), "-o", str(out), "--allow-vacuous"])
    assert allowed.exit_code == 0, allowed.output
    assert out.exists()


def test_explain_shows_the_vacuity(tmp_path: Path) -> None:
    path = _write(tmp_path, '["G (Field -> X !Power)", "GF Power"]')
    runner = CliRunner()
    text = runner.invoke(main, ["explain", str(path)])
    assert text.exit_code == 1
    assert "the assumptions can never hold: the vehicle" in text.output
    data = runner.invoke(main, ["explain", str(path), "--format", "json"])
    assert data.exit_code == 1
    parsed = json.loads(data.output)
    assert parsed["realizable"] is True and parsed["vacuity"]["kind"] == "forced"
    assert {(c["kind"], c["name"]) for c in parsed["vacuity"]["core"]} == {
        ("assumption", "1"),
        ("assumption", "2"),
        ("initial", "env"),
    }
    loaded = load_spec(path)
    assert explain(loaded.spec, loaded.playbook).vacuity is not None


def test_a_realizable_playbook_is_still_realizable(tmp_path: Path) -> None:
    path = tmp_path / "ok.yaml"
    path.write_text(BASE + 'assumptions: ["GF CommsLink"]\n', encoding="utf-8")
    result = CliRunner().invoke(main, ["check", str(path)])
    assert result.exit_code == 0 and "REALIZABLE" in result.output, result.output


def test_robotics_semantics_with_no_initial_state_is_vacuous() -> None:
    """Under "robotics" every initial state must be winning: with none at all the
    specification is realizable for nothing (the slugs semantics calls it unrealizable)."""
    loaded = load_spec(ROOT / "tests" / "playbooks" / "unrealizable" / "initial-conflict.yaml")
    assert not _realizable(loaded.spec)
    assert _realizable(loaded.spec, "robotics")
    vacuity = find_vacuity(loaded.spec, "robotics")
    assert vacuity is not None and vacuity.kind == "no-initial-state"
    assert {e.key for e in vacuity.core} == {("initial", "sys"), ("guarantee", "1")}
    assert vacuity.headline.startswith("the initial conditions can never hold together")
    result = CliRunner().invoke(
        main,
        ["check", str(ROOT / "tests/playbooks/unrealizable/initial-conflict.yaml"),
         "--semantics", "robotics"],
    )
    assert result.exit_code == 1 and "VACUOUS" in result.output, result.output
