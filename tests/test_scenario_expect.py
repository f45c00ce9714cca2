"""Scenario files as tests of a playbook: `playbook:`, diagnostics, `expect:`, `playcall test`,
and `explain --scenario` (docs/testing.md).

Everything runs the real pipeline: the ISR playbook's controller is synthesized (or read
from the test session's controller cache), the simulator steps it, and the expectations
are checked on its trace.
"""

from __future__ import annotations

import json
import shutil
import xml.etree.ElementTree as ET
from dataclasses import replace
from functools import cache
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from playcall.cli import main
from playcall.controller.symbolic import SymbolicController
from playcall.errors import InputError
from playcall.pipeline import load_spec, synthesized_controller
from playcall.sim.discrete import simulate
from playcall.sim.expect import MODES, Condition, Expectation, Vocabulary, check_expectations
from playcall.sim.replay import counterplay_scenario, counterplay_trace
from playcall.sim.scenario import (
    Scenario,
    ScenarioEvent,
    dump_scenario,
    load_scenario,
    parse_scenario,
    scenario_playbook,
)
from playcall.sim.suite import discover, run_suite
from playcall.verify.explain import explain

from .conftest import ISR, ROOT, SCENARIOS

UNREALIZABLE = ROOT / "tests" / "playbooks" / "unrealizable"
PATROL = ROOT / "docs" / "tutorial" / "patrol.yaml"
PATROL_FIXED = ROOT / "docs" / "tutorial" / "patrol-fixed.yaml"


@cache
def isr() -> SymbolicController:
    return synthesized_controller(load_spec(ISR).spec)


def vocabulary() -> Vocabulary:
    return Vocabulary.of(isr().spec)


def errors(text: str, source: str = "s.yaml") -> list[tuple[int, str, str, str, str]]:
    """(line, field, code, message, fix) of every diagnostic of the scenario ``text``."""
    with pytest.raises(InputError) as caught:
        parse_scenario(text, source, vocabulary=vocabulary())
    return [
        (d.location.line, d.location.field, d.code, d.message, d.fix)
        for d in caught.value.diagnostics
    ]


def run(text: str) -> tuple[Scenario, list[tuple[bool, int | None, str]]]:
    """Parse ``text`` against the ISR playbook, simulate it, check its expectations."""
    scenario = parse_scenario(text, "s.yaml", vocabulary=vocabulary())
    trace, _ = simulate(isr(), scenario)
    outcomes = check_expectations(trace, scenario.expect, isr().spec)
    return scenario, [(o.passed, o.step, o.observed) for o in outcomes]


FIG4_EVENTS = """\
steps: 22
events:
  - {at: 0, call: TrackTargetBC}
  - {at: 4, set: {Target: true}}
  - {at: 7, set: {Fuel: false}}
  - {at: 10, set: {Target: false}}
  - {at: 14, set: {Fuel: true}}
"""


# --- diagnostics ---------------------------------------------------------------------------


def test_typos_of_keys_plays_and_sensors_get_a_did_you_mean_with_their_line() -> None:
    found = errors(
        "stpes: 3\n"
        "steps: 6\n"
        "events:\n"
        "  - {at: 0, call: TrackTargetB}\n"
        "  - {at: 1, set: {Targt: true}}\n"
        "  - {att: 2, call: SearchForest}\n"
    )
    by_field = {field: (line, code, message, fix) for line, field, code, message, fix in found}
    assert by_field["stpes"][:2] == (1, "scenario-unknown-key")
    assert "did you mean 'steps'?" in by_field["stpes"][2]
    assert by_field["events[0].call"][:2] == (4, "scenario-unknown-play")
    assert "did you mean 'TrackTargetBC'?" in by_field["events[0].call"][2]
    assert by_field["events[0].call"][3].startswith("write 'TrackTargetBC'")
    assert by_field["events[1].set.Targt"][:2] == (5, "scenario-unknown-sensor")
    assert "did you mean 'Target'?" in by_field["events[1].set.Targt"][2]
    assert by_field["events[2].att"][:2] == (6, "scenario-unknown-key")
    assert "did you mean 'at'?" in by_field["events[2].att"][2]


def test_a_negative_step_gets_a_fix_that_makes_sense() -> None:
    [(line, field, code, message, fix)] = errors("steps: 5\nevents:\n  - {at: -2, call: null}\n")
    assert (line, field, code) == (3, "events[0].at", "scenario-range")
    assert "before the first step" in message
    assert "at: 0" in fix and "at: 5" not in fix


def test_two_calls_at_one_step_warn_and_the_later_one_wins() -> None:
    text = (
        "steps: 3\nevents:\n"
        "  - {at: 1, call: TrackTargetBC}\n"
        "  - {at: 1, call: SearchForest}\n"
        "  - {at: 2, set: {Target: true}}\n"
    )
    scenario = parse_scenario(text, "s.yaml", vocabulary=vocabulary())
    [warning] = scenario.warnings
    assert warning.code == "scenario-two-calls" and warning.location.line == 4
    assert warning.severity == "warning" and ": warning" in warning.render()
    assert "lines 3, 4" in warning.message and "call: SearchForest" in warning.message
    trace, _ = simulate(isr(), scenario)
    assert [s.play for s in trace.steps] == [None, "SearchForest", "SearchForest"]


def test_expectations_are_validated_as_strictly_as_events() -> None:
    found = errors(
        "steps: 10\nevents: []\nexpect:\n"
        "  - {by: 12, region: R_C}\n"  # 4: past the end, unknown region
        "  - {at: 5, behaviors: [TrackTarge]}\n"  # 5
        "  - {never: fallbak}\n"  # 6
        "  - {nevr: fallback}\n"  # 7
        "  - {by: 3}\n"  # 8
        "  - {at: 3, by: 4, region: R_o}\n"  # 9
        "  - {after: 5, by: 3, goal: TrackTargetBx}\n"  # 10
        "  - {always: {not_regoin: R_F}}\n"  # 11
    )
    codes = {(line, field): (code, message) for line, field, code, message, _ in found}
    assert codes[(4, "expect[0].by")][0] == "scenario-range"
    assert codes[(4, "expect[0].region")] == (
        "scenario-unknown-region",
        "unknown region 'R_C'; did you mean 'R_CS'? (the playbook's regions: R_o, R_CS, R_BC, R_F)",
    )
    assert "did you mean 'TrackTarget'?" in codes[(5, "expect[1].behaviors[0]")][1]
    assert codes[(6, "expect[2].never")][0] == "scenario-unknown-kind"
    assert "did you mean 'fallback'?" in codes[(6, "expect[2].never")][1]
    assert "did you mean 'never'?" in codes[(7, "expect[3].nevr")][1]
    assert codes[(8, "expect[4]")][0] == "scenario-expect-shape"
    assert "one mode, not at and by" in codes[(9, "expect[5]")][1]
    assert "did you mean 'TrackTargetBC'?" in codes[(10, "expect[6].goal")][1]
    assert codes[(10, "expect[6].after")][0] == "scenario-range"
    assert "did you mean 'not_region'?" in codes[(11, "expect[7].always.not_regoin")][1]


def test_a_bad_playbook_key_is_reported_at_its_line_with_the_resolved_path(tmp_path: Path) -> None:
    folder = tmp_path / "scenarios"
    folder.mkdir()
    shutil.copy(ISR, tmp_path / "playbook.yaml")
    scenario = folder / "a.yaml"
    scenario.write_text("title: a\nplaybook: ../playbok.yaml\nsteps: 2\nevents: []\n")
    with pytest.raises(InputError) as caught:
        scenario_playbook(load_scenario(scenario))
    [diagnostic] = caught.value.diagnostics
    assert (diagnostic.location.line, diagnostic.location.field) == (2, "playbook")
    assert diagnostic.code == "scenario-playbook"
    assert str(tmp_path / "playbok.yaml") in diagnostic.message
    assert "did you mean '../playbook.yaml'?" in diagnostic.message
    result = CliRunner().invoke(main, ["simulate", str(scenario)])
    assert result.exit_code == 2
    assert f"{scenario}:2:11: error [playbook]" in result.output
    assert "fix: write `playbook: ../playbook.yaml`" in result.output
    assert "Traceback" not in result.output


# --- dump_scenario -------------------------------------------------------------------------


@pytest.mark.parametrize("path", sorted(SCENARIOS.glob("*.yaml")), ids=lambda p: p.stem)
def test_dump_scenario_reads_back_as_the_same_scenario(path: Path) -> None:
    scenario = load_scenario(path, vocabulary=vocabulary())
    again = parse_scenario(dump_scenario(scenario), str(path), vocabulary=vocabulary())
    assert again.title == scenario.title and again.steps == scenario.steps
    assert again.playbook == scenario.playbook
    assert [replace(e, location=None) for e in again.events] == [
        replace(e, location=None) for e in scenario.events
    ]
    assert [replace(e, location=None) for e in again.expect] == [
        replace(e, location=None) for e in scenario.expect
    ]
    assert again.expect, "the examples carry expectations"


def test_dump_scenario_quotes_what_yaml_would_misread() -> None:
    text = (
        'title: "Fig: \\"quoted\\""\nsteps: 3\nevents:\n'
        '  - {at: 0, call: "yes"}\n  - {at: 1, set: {"on": false, "null": true}}\n'
        "  - {at: 2, call: null}\n"
    )
    scenario = parse_scenario(text)
    dumped = dump_scenario(scenario)
    again = parse_scenario(dumped)
    assert again.title == 'Fig: "quoted"'
    assert [(e.at, e.call, e.has_call, e.set) for e in again.events] == [
        (0, "yes", True, ()),
        (1, None, False, (("on", False), ("null", True))),
        (2, None, True, ()),
    ]


# --- checking ------------------------------------------------------------------------------


def test_by_at_always_never_on_figure_4() -> None:
    _, outcomes = run(
        FIG4_EVENTS + "expect:\n"
        "  - {at: 4, behaviors: [TrackTarget]}\n"  # contains
        "  - {at: 4, only_behaviors: [TrackTarget]}\n"  # exactly
        "  - {after: 7, by: 9, region: R_CS, behaviors: [Refuel]}\n"
        "  - {by: 7, region: R_CS}\n"  # too early: the vehicle is at R_o at step 7
        "  - {always: {not_region: R_F}}\n"
        "  - {after: 8, until: 13, always: {region: R_CS}}\n"
        "  - {always: {region: R_BC}}\n"  # broken first at step 7 (R_o)
        "  - {never: {behaviors: [Refuel]}}\n"  # broken first at step 8
        "  - {never: fallback}\n"
        "  - {at: 7, only_behaviors: []}\n"
        "  - {at: 3, play: TrackTargetBC}\n"
        "  - {at: 3, play: null}\n"
    )
    assert outcomes == [
        (True, 4, ""),
        (True, 4, ""),
        (True, 8, ""),
        (False, 7, "not met in steps 0-7; observed regions R_BC → R_o"),
        (True, None, ""),
        (True, None, ""),
        (False, 7, "region R_o"),
        (False, 8, "behaviors Refuel"),
        (True, None, ""),
        (True, 7, ""),
        (True, 3, ""),
        (False, 3, "play TrackTargetBC"),
    ]


def test_goal_is_the_compiled_liveness_formula() -> None:
    # refuel's goal (¬Fuel → Refuel) is false from the step the fuel fails until the
    # vehicle refuels at R_CS; TrackTargetBC's (called ∧ healthy → SearchArea ∨ TrackTarget)
    # is false in transit
    _, outcomes = run(
        FIG4_EVENTS + "expect:\n"
        "  - {at: 7, goal: refuel}\n"
        "  - {at: 8, goal: refuel}\n"
        "  - {after: 7, by: 9, goal: refuel}\n"
        "  - {after: 14, always: {goal: TrackTargetBC}}\n"
    )
    assert outcomes[0] == (False, 7, "region R_o; behaviors none; goal refuel not met")
    assert outcomes[1:3] == [(True, 8, ""), (True, 8, "")]
    assert outcomes[3] == (False, 14, "region R_o; behaviors none; goal TrackTargetBC not met")


def test_a_fallback_is_an_event_an_expectation_sees() -> None:
    _, outcomes = run(
        "steps: 8\nevents:\n"
        "  - {at: 0, call: TrackTargetBC}\n"
        "  - {at: 3, set: {SearchForest: true}}\n"  # two plays at once: breaks (5)
        "  - {at: 5, set: {SearchForest: false}}\n"
        "expect:\n"
        "  - {never: fallback}\n"
        "  - {at: 3, event: [assumption-violation, fallback]}\n"
        "  - {after: 4, by: 7, event: resynchronized}\n"
    )
    assert outcomes[0] == (False, 3, "events assumption-violation, fallback")
    assert outcomes[1][0] and outcomes[2][0]


# --- the CLI -------------------------------------------------------------------------------


def write_scenario(folder: Path, name: str, body: str, playbook: str = "../playbook.yaml") -> Path:
    path = folder / name
    path.write_text(f"playbook: {playbook}\n" + body, encoding="utf-8")
    return path


@pytest.fixture()
def project(tmp_path: Path) -> Path:
    """A playbook with scenarios/ beside it: one passing scenario, one failing."""
    shutil.copy(ISR, tmp_path / "playbook.yaml")
    folder = tmp_path / "scenarios"
    folder.mkdir()
    write_scenario(folder, "good.yaml", FIG4_EVENTS + "expect:\n  - {by: 2, region: R_BC}\n")
    write_scenario(
        folder,
        "bad.yaml",
        FIG4_EVENTS + "expect:\n  - {never: fallback}\n  - {by: 7, region: R_CS}\n",
    )
    return tmp_path


def test_simulate_takes_the_playbook_from_the_scenario() -> None:
    scenario = SCENARIOS / "fig4-track-then-refuel.yaml"
    one = CliRunner().invoke(main, ["simulate", str(scenario)])
    two = CliRunner().invoke(main, ["simulate", str(ISR), str(scenario)])
    assert one.exit_code == 0 and two.exit_code == 0, one.output + two.output
    assert one.stdout == two.stdout
    assert "expectations: 7 of 7 passed" in one.stdout
    assert "note:" not in two.stderr  # the same playbook


def test_the_command_line_playbook_wins_with_a_note(tmp_path: Path) -> None:
    other = tmp_path / "isr-copy.yaml"
    shutil.copy(ISR, other)
    scenario = SCENARIOS / "fig2-track-no-target.yaml"
    result = CliRunner().invoke(main, ["simulate", str(other), str(scenario)])
    assert result.exit_code == 0, result.output
    assert f"note: {scenario}:2:11: the scenario names playbook ../playbook.yaml" in result.stderr
    assert f"running {other}, given on the command line, instead" in result.stderr


def test_simulate_names_the_first_failed_expectation_and_exits_1(project: Path) -> None:
    bad = project / "scenarios" / "bad.yaml"
    result = CliRunner().invoke(main, ["simulate", str(bad)])
    assert result.exit_code == 1, result.output
    assert result.stderr.splitlines()[-1] == (
        f"FAIL {bad}:11:5: expect {{by: 7, region: R_CS}} failed at step 7: not met in steps "
        "0-7; observed regions R_BC → R_o"
    )
    assert "expectations: 1 of 2 passed" in result.stdout
    data = json.loads(CliRunner().invoke(main, ["simulate", str(bad), "--format", "json"]).stdout)
    assert data["passed"] is False and len(data["steps"]) == 22
    assert data["expectations"] == [
        {
            "expectation": "{never: fallback}",
            "file": str(bad),
            "line": 10,
            "passed": True,
            "step": None,
            "observed": None,
        },
        {
            "expectation": "{by: 7, region: R_CS}",
            "file": str(bad),
            "line": 11,
            "passed": False,
            "step": 7,
            "observed": "not met in steps 0-7; observed regions R_BC → R_o",
        },
    ]


def test_playcall_test_passes_on_the_examples() -> None:
    result = CliRunner().invoke(main, ["test", str(ROOT / "examples" / "isr")])
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    assert [line.split()[0] for line in lines[:4]] == ["PASS"] * 4
    assert lines[-1].startswith("4 passed in ")


def test_playcall_test_reports_failures_and_writes_junit_xml(project: Path) -> None:
    junit = project / "out" / "junit.xml"
    result = CliRunner().invoke(main, ["test", str(project), "--junit-xml", str(junit)])
    assert result.exit_code == 1, result.output
    out = result.stdout.splitlines()
    bad, good = project / "scenarios" / "bad.yaml", project / "scenarios" / "good.yaml"
    assert out[0].split()[:2] == ["FAIL", str(bad)] and out[1].split()[:2] == ["PASS", str(good)]
    assert f"--- {bad} (fail) ---" in out
    assert f"{bad}:11:5: expect {{by: 7, region: R_CS}} failed at step 7" in result.stdout
    assert "    step 7: play TrackTargetBC, region R_o, behaviors none" in out
    assert out[-1].startswith("1 passed, 1 failed in ")
    root = ET.parse(junit).getroot()
    suite = root.find("testsuite")
    assert suite is not None
    assert (suite.get("tests"), suite.get("failures"), suite.get("errors")) == ("2", "1", "0")
    cases = {c.get("name"): c for c in suite.iter("testcase")}
    assert set(cases) == {"bad", "good"}
    failure = cases["bad"].find("failure")
    assert failure is not None and cases["good"].find("failure") is None
    assert failure.get("message", "").startswith(f"{bad}:11:5: expect {{by: 7, region: R_CS}}")
    assert cases["bad"].get("file") == str(bad)


def test_playcall_test_exits_2_on_an_invalid_scenario(project: Path) -> None:
    write_scenario(project / "scenarios", "typo.yaml", "steps: 3\nevents:\n  - {at: 0, cal: X}\n")
    suite = run_suite(discover(project))
    assert [r.status for r in suite.runs] == ["fail", "pass", "error"]
    assert suite.exit_code == 2
    result = CliRunner().invoke(main, ["test", str(project)])
    assert result.exit_code == 2
    assert "ERROR" in result.stdout and "did you mean 'call'?" in result.stdout
    assert result.stdout.splitlines()[-1].startswith("1 passed, 1 failed, 1 error in ")


def test_discovery_finds_scenarios_beside_playbooks_and_skips_hidden_folders(
    tmp_path: Path,
) -> None:
    for folder in ("a/scenarios", "b/scenarios/deep", ".hidden/scenarios", "c"):
        (tmp_path / folder).mkdir(parents=True)
        (tmp_path / folder / "s.yaml").write_text("steps: 1\n")
    assert discover(tmp_path) == (tmp_path / "a" / "scenarios" / "s.yaml",)
    # no playbook key: the playbook.yaml beside scenarios/
    shutil.copy(ISR, tmp_path / "a" / "playbook.yaml")
    scenario = load_scenario(tmp_path / "a" / "scenarios" / "s.yaml")
    assert scenario_playbook(scenario) == tmp_path / "a" / "playbook.yaml"


# --- explain --scenario ----------------------------------------------------------------------


@pytest.mark.parametrize(
    "path", [UNREALIZABLE / "far-mission-sensor.yaml", PATROL], ids=lambda p: p.stem
)
def test_the_replay_of_a_counterplay_fails_on_it_where_the_goal_is_lost(
    path: Path, tmp_path: Path
) -> None:
    loaded = load_spec(path)
    result = explain(loaded.spec, loaded.playbook)
    assert result.counterplay is not None and result.counterplay.reason == "liveness"
    target = tmp_path / "replay.yaml"
    scenario = counterplay_scenario(result.counterplay, loaded.spec, path, target)
    target.write_text(dump_scenario(scenario))
    again = load_scenario(target, vocabulary=Vocabulary.of(loaded.spec))
    assert scenario_playbook(again).resolve() == path.resolve()
    [expectation] = again.expect
    goal = "WatchPass" if path.stem == "patrol" else "Patrol"
    assert expectation.flow() == f"{{by: {again.steps - 1}, goal: {goal}}}"
    # the replay's inputs are the counter-play's: step t answers its state t + 1
    trace = counterplay_trace(result.counterplay, loaded.spec, again)
    cp = result.counterplay.steps
    for step in trace.steps[: len(cp) - 1]:
        assert step.play == cp[step.step + 1].view.play
        assert step.sensors == cp[step.step + 1].view.sensors
    [outcome] = check_expectations(trace, again.expect, loaded.spec)
    assert not outcome.passed and outcome.step == again.steps - 1


def test_explain_writes_a_replay_that_the_fixed_playbook_passes(tmp_path: Path) -> None:
    replay = tmp_path / "replay.yaml"
    result = CliRunner().invoke(main, ["explain", str(PATROL), "--scenario", str(replay)])
    assert result.exit_code == 1, result.output
    assert f"wrote {replay}: the counter-play as a scenario (24 steps" in result.stderr
    assert "on the counter-play it fails at step 23: not met in steps 0-23" in result.stderr
    # the playbook is still unrealizable: nothing to simulate
    unfixed = CliRunner().invoke(main, ["simulate", str(replay)])
    assert unfixed.exit_code == 1 and "UNREALIZABLE" in unfixed.stderr
    fixed = CliRunner().invoke(main, ["simulate", str(PATROL_FIXED), str(replay)])
    assert fixed.exit_code == 0, fixed.output
    assert "expectations: 1 of 1 passed" in fixed.stdout


def test_explain_replays_a_deadlock_with_never_fallback(tmp_path: Path) -> None:
    playbook = tmp_path / "deadlock.yaml"
    playbook.write_text(
        "playbook: deadlock\nvehicles: [v1]\nregions: {A: {}, B: {}, C: {}}\n"
        "adjacency: {A: [B], B: [A, C], C: [B]}\nstart: A\n"
        "behaviors: {Search: {task: AreaSearchTask}}\nsensors: {Alarm: {kind: mission}}\n"
        "plays: {Patrol: {behavior_1: Search, region_1: A, health: []}}\n"
        'guarantees: ["G (X Alarm -> X C)"]\n'
    )
    replay = tmp_path / "scenarios" / "replay.yaml"
    result = CliRunner().invoke(main, ["explain", str(playbook), "--scenario", str(replay)])
    assert result.exit_code == 1, result.output
    scenario = load_scenario(replay)
    assert scenario.playbook_ref == "../deadlock.yaml"
    assert [(e.at, e.set) for e in scenario.events] == [(0, (("Alarm", True),))]
    assert [e.flow() for e in scenario.expect] == ["{never: fallback}"]
    assert "on the counter-play it fails at step 0: events fallback" in result.stderr


def test_explain_scenario_on_a_realizable_playbook_writes_nothing(tmp_path: Path) -> None:
    replay = tmp_path / "replay.yaml"
    result = CliRunner().invoke(main, ["explain", str(ISR), "--scenario", str(replay)])
    assert result.exit_code == 0
    assert "not written" in result.stderr and not replay.exists()


# --- dump_scenario, any scenario ------------------------------------------------------------

NAMES = st.sampled_from(["TrackTargetBC", "SearchForest", "yes", "null", "on", "a b", "x:y"])
REGIONS = st.lists(st.sampled_from(["R_o", "R_CS", "R_BC", "R_F", "no"]), min_size=1, max_size=3)
BEHAVIORS = st.lists(st.sampled_from(["SearchArea", "Refuel", "off"]), max_size=3)


@st.composite
def conditions(draw: st.DrawFn) -> Condition:
    condition = Condition(
        region=tuple(draw(st.one_of(st.just([]), REGIONS))),
        not_region=tuple(draw(st.one_of(st.just([]), REGIONS))),
        behaviors=tuple(draw(BEHAVIORS)),
        only_behaviors=draw(st.one_of(st.none(), BEHAVIORS.map(tuple))),
        event=tuple(draw(st.lists(st.sampled_from(["fallback", "resynchronized"]), max_size=2))),
    )
    if draw(st.booleans()):
        condition = replace(condition, play=draw(st.one_of(st.none(), NAMES)), has_play=True)
    if condition.empty:
        condition = replace(condition, goal=(draw(NAMES),))
    return condition


@st.composite
def scenarios(draw: st.DrawFn) -> Scenario:
    steps = draw(st.integers(1, 30))
    at = st.integers(0, steps - 1)
    events = []
    for _ in range(draw(st.integers(0, 5))):
        settings = tuple(draw(st.dictionaries(NAMES, st.booleans(), max_size=2)).items())
        has_call = draw(st.booleans()) or not settings
        call = draw(st.one_of(st.none(), NAMES)) if has_call else None
        events.append(ScenarioEvent(draw(at), call, has_call, settings))
    expect = []
    for _ in range(draw(st.integers(0, 4))):
        mode = draw(st.sampled_from(MODES))
        step = draw(at) if mode in ("at", "by") else None
        after = draw(st.integers(0, step)) if mode == "by" and step is not None else 0
        until = draw(st.one_of(st.none(), at)) if mode in ("always", "never") else None
        if until is not None:
            after = draw(st.integers(0, until))
        elif mode in ("always", "never"):
            after = draw(at)
        expect.append(Expectation(mode, draw(conditions()), step, after, until))
    title = draw(st.text(max_size=20).filter(lambda t: "\x00" not in t))
    return Scenario(
        title.strip(), steps, tuple(sorted(events, key=lambda e: e.at)), expect=tuple(expect)
    )


@settings(max_examples=150, deadline=None)
@given(scenarios())
def test_any_scenario_reads_back_after_dump(scenario: Scenario) -> None:
    again = parse_scenario(dump_scenario(scenario))
    assert (again.title, again.steps) == (scenario.title, scenario.steps)
    assert [replace(e, location=None) for e in again.events] == list(scenario.events)
    assert [replace(e, location=None) for e in again.expect] == list(scenario.expect)
