"""`simulate` names every broken assumption: label, formula and provenance.

With both executors: the explicit machine's (a table lookup) and the symbolic one (BDDs),
through the library (`simulate`, `make_executor`) and through the CLI (controller files
with and without the explicit machine).
"""

from __future__ import annotations

import json
from dataclasses import replace
from functools import cache
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner

from playcall.cli import main
from playcall.controller.jsonio import save_controller
from playcall.controller.symbolic import SymbolicController
from playcall.pipeline import load_spec, synthesize
from playcall.runtime.executor import AssumptionBroken, Executor
from playcall.runtime.symbolic import SymbolicExecutor, make_executor
from playcall.sim.discrete import simulate
from playcall.sim.scenario import load_scenario

from .conftest import ISR

KINDS = ("explicit", "symbolic")

# TrackTargetBC is called; at step 3 SearchForest is set on as well (breaks (5)); at step
# 5 it is set off again and the executor re-enters the controller.
TWO_PLAYS = """\
title: two plays at once
steps: 8
events:
  - {at: 0, call: TrackTargetBC}
  - {at: 3, set: {SearchForest: true}}
  - {at: 5, set: {SearchForest: false}}
"""
# SearchForest; the storage fills at step 3 (the vehicle turns back from R_F) and is
# empty again at step 4 without DeliverData: breaks the playbook's assumption 1.
STORAGE_CLEARED = """\
title: storage cleared before delivery
steps: 7
events:
  - {at: 0, call: SearchForest}
  - {at: 3, set: {DataOut: true}}
  - {at: 4, set: {DataOut: false}}
"""
MUTEX = {
    "mutex:TrackTargetBC": "G (X TrackTargetBC -> !X SearchForest & !X SearchForestPerimeter)",
    "mutex:SearchForest": "G (X SearchForest -> !X TrackTargetBC & !X SearchForestPerimeter)",
}
USER = ("assumption:1:safety", "G (DataOut & !DeliverData -> X DataOut)")


@cache
def controllers() -> dict[str, SymbolicController]:
    result = synthesize(load_spec(ISR).spec, explicit=True)
    assert result.controller is not None and result.explicit is not None
    assert result.controller.explicit is not None
    return {"explicit": result.controller, "symbolic": replace(result.controller, explicit=None)}


def provenance(text: str, at: str | None = None) -> str:
    """``line:column`` in the example of ``at`` (default ``text``) on the first line that
    contains ``text``: where the loader locates the formula's source."""
    for number, line in enumerate(ISR.read_text(encoding="utf-8").splitlines(), start=1):
        if text in line:
            return f"{number}:{line.index(at or text) + 1}"
    raise AssertionError(text)


@pytest.fixture(scope="module")
def scenarios(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("scenarios")
    out = {}
    for name, text in (("two-plays", TWO_PLAYS), ("storage", STORAGE_CLEARED)):
        out[name] = folder / f"{name}.yaml"
        out[name].write_text(text, encoding="utf-8")
    return out


@pytest.fixture(scope="module")
def controller_files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("controllers")
    return {k: save_controller(c, folder / f"{k}.json") for k, c in controllers().items()}


def test_make_executor_picks_each_kind() -> None:
    both = controllers()
    assert type(make_executor(both["explicit"])) is Executor
    assert type(make_executor(both["symbolic"])) is SymbolicExecutor


@pytest.mark.parametrize("kind", KINDS)
def test_two_plays_at_once_name_both_mutex_formulas(kind: str, scenarios: dict[str, Path]) -> None:
    controller = controllers()[kind]
    commands = tuple(v.name for v in controller.spec.variables if v.role == "command")
    trace, _ = simulate(controller, load_scenario(scenarios["two-plays"], commands=commands))
    step = trace.steps[3]
    assert step.events == ("assumption-violation", "fallback")
    assert step.state is None and step.goal is None
    violation, fallback = step.details
    assert violation.labels == tuple(MUTEX)
    assert violation.formulas == tuple(MUTEX.values())
    assert violation.descriptions == (
        f"mutex TrackTargetBC (5) @ {ISR}:{provenance('TrackTargetBC:')}",
        f"mutex SearchForest (5) @ {ISR}:{provenance('SearchForest:')}",
    )
    assert fallback.reason and fallback.kind == "fallback"
    assert trace.steps[5].events == ("resynchronized",)
    assert trace.steps[5].goal is not None


@pytest.mark.parametrize("kind", KINDS)
def test_initial_inputs_outside_theta_e_name_the_initial_condition(kind: str) -> None:
    executor = make_executor(controllers()[kind])
    base = {v.name: 0 for v in executor.spec.variables if v.owner == "env"}
    result = executor.reset({**base, "Fuel": 1, "Sensor": 1, "TrackTargetBC": 1})
    violation = next(e for e in result.events if isinstance(e, AssumptionBroken))
    assert violation.labels == ("init:env",)
    assert violation.descriptions == (f"initial R_o (6) @ {ISR}:{provenance('start: ', 'R_o')}",)
    assert [f.label for f in violation.formulas] == ["init:env"]


def run_cli(controller: Path, scenario: Path, *extra: str) -> str:
    result = CliRunner().invoke(main, ["simulate", str(controller), str(scenario), *extra])
    assert result.exit_code == 0, result.output
    return result.output


def step_block(output: str, number: int) -> list[str]:
    """The line of step ``number`` and the event lines under it."""
    lines = output.splitlines()
    start = next(k for k, line in enumerate(lines) if line.startswith(f"{number:>4}  "))
    block = [lines[start]]
    for line in lines[start + 1 :]:
        if not line.startswith("      "):
            break
        block.append(line)
    return block


@pytest.mark.parametrize("kind", KINDS)
def test_cli_table_names_the_mutex_formulas_and_their_provenance(
    kind: str, scenarios: dict[str, Path], controller_files: dict[str, Path]
) -> None:
    block = step_block(run_cli(controller_files[kind], scenarios["two-plays"]), 3)
    assert block[0].endswith("[assumption-violation, fallback]")
    assert block[1:] == [
        f"      assumption broken: mutex:TrackTargetBC  {MUTEX['mutex:TrackTargetBC']}",
        f"        ← mutex TrackTargetBC (5) @ {ISR}:{provenance('TrackTargetBC:')}",
        f"      assumption broken: mutex:SearchForest  {MUTEX['mutex:SearchForest']}",
        f"        ← mutex SearchForest (5) @ {ISR}:{provenance('SearchForest:')}",
        "      fallback: holding position, behaviors off where allowed",
    ]


@pytest.mark.parametrize("kind", KINDS)
def test_cli_table_names_the_broken_user_assumption(
    kind: str, scenarios: dict[str, Path], controller_files: dict[str, Path]
) -> None:
    output = run_cli(controller_files[kind], scenarios["storage"])
    block = step_block(output, 4)
    assert block[0].endswith("[assumption-violation, fallback]")
    where = provenance('"G ((DataOut & !DeliverData) -> X DataOut)"')
    assert block[1:3] == [
        f"      assumption broken: {USER[0]}  {USER[1]}",
        f"        ← assumption 1 @ {ISR}:{where}",
    ]
    assert step_block(output, 3) == [step_block(output, 3)[0]]  # no event, no extra line


@pytest.mark.parametrize("kind", KINDS)
def test_cli_json_carries_goal_and_event_details(
    kind: str, scenarios: dict[str, Path], controller_files: dict[str, Path]
) -> None:
    document = json.loads(run_cli(controller_files[kind], scenarios["storage"], "--format", "json"))
    assert document["expectations"] == [] and document["passed"] is True
    steps: list[dict[str, Any]] = document["steps"]
    keys = {"step", "play", "sensors", "region", "behaviors", "state", "goal", "events"}
    for step in steps:
        assert keys | {"event_details"} == set(step)
        assert [d["kind"] for d in step["event_details"]] == step["events"]
    assert steps[0]["goal"] is not None and steps[0]["event_details"] == []
    fallback = steps[4]
    assert fallback["goal"] is None and fallback["state"] is None
    assert fallback["events"] == ["assumption-violation", "fallback"]
    violation, reason = fallback["event_details"]
    where = provenance('"G ((DataOut & !DeliverData) -> X DataOut)"')
    assert violation == {
        "kind": "assumption-violation",
        "message": f"inputs break the environment assumptions: assumption 1 @ {ISR}:{where}",
        "labels": [USER[0]],
        "descriptions": [f"assumption 1 @ {ISR}:{where}"],
        "formulas": [USER[1]],
        "reason": None,
    }
    assert reason["kind"] == "fallback" and reason["reason"] == (
        "holding position, behaviors off where allowed"
    )
    assert steps[5]["events"] == ["resynchronized"] and steps[5]["goal"] is not None


def test_scenario_set_names_plays_and_rejects_unknown_names(tmp_path: Path) -> None:
    from playcall.errors import InputError

    bad = tmp_path / "bad.yaml"
    bad.write_text("steps: 3\nevents:\n  - {at: 1, set: {SearchFrost: true}}\n")
    with pytest.raises(InputError) as error:
        load_scenario(bad, commands=("SearchForest",), sensors=("Fuel",))
    message = str(error.value)
    assert "unknown sensor 'SearchFrost'" in message
    assert "sensors are: Fuel; plays are: SearchForest" in message
