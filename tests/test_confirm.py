"""``confirm: k`` on a play and ``hold: k`` on a health sensor (docs/semantics.md, fix 8).

The filters are counters in the specification, not in the runtime: the synthesized
controller computes them and both verifiers (symbolic and explicit-state) check them like
every guarantee; a controller whose counter does not count fails verification. Without a
filter (or with k = 1) the specification is byte for byte the paper's. Bad values are
exit 2 naming the file, line and field.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from playcall.controller.symbolic import SymbolicController
from playcall.errors import InputError
from playcall.ltl.ast import Compare, Implies, IntConst, IntVar, Next, Var, conj
from playcall.pipeline import synthesize
from playcall.playbook import parse_playbook
from playcall.sim.discrete import simulate
from playcall.sim.scenario import parse_scenario
from playcall.spec.compiler import compile_playbook
from playcall.spec.model import SpecFormula
from playcall.spec.render import render_text
from playcall.verify.checker import verify_controller
from playcall.verify.symbolic import verify_symbolic

ROOT = Path(__file__).resolve().parent.parent
ISR = ROOT / "examples" / "isr" / "playbook.yaml"
ISR_TEXT = ISR.read_text(encoding="utf-8")
PLAYCALL = Path(sys.executable).with_name("playcall")


def _isr(confirm: int | None = None, hold: int | None = None) -> str:
    """The ISR playbook with ``confirm:`` on TrackTargetBC and ``hold:`` on Fuel."""
    text = ISR_TEXT
    if confirm is not None:
        text = text.replace(
            "    mission_sensor: Target\n", f"    mission_sensor: Target\n    confirm: {confirm}\n"
        )
    if hold is not None:
        text = text.replace(
            "  Fuel:    {kind: health, ", f"  Fuel:    {{kind: health, hold: {hold}, "
        )
    return text


@pytest.fixture(scope="module")
def filtered() -> SymbolicController:
    spec = compile_playbook(parse_playbook(_isr(confirm=2, hold=2), "isr-filtered.yaml"))
    result = synthesize(spec, explicit=True, verify_explicit=True)
    assert result.realizable and result.controller is not None
    return result.controller


def test_without_a_filter_or_with_k_1_the_spec_is_the_paper_s() -> None:
    plain = compile_playbook(parse_playbook(ISR_TEXT, "isr.yaml"))
    ones = compile_playbook(parse_playbook(_isr(confirm=1, hold=1), "isr.yaml"))
    assert ones.variables == plain.variables
    for (_part, formulas), (_, others) in zip(plain.parts(), ones.parts(), strict=True):
        assert [(f.formula, f.label) for f in formulas] == [(f.formula, f.label) for f in others]
    assert "confirm_" not in render_text(plain) and "hold_" not in render_text(plain)


def test_the_counters_are_system_variables_with_their_formulas() -> None:
    spec = compile_playbook(parse_playbook(_isr(confirm=3, hold=2), "isr.yaml"))
    counter = spec.variable("confirm_Target")
    assert (counter.owner, counter.kind, counter.low, counter.high) == ("sys", "int", 0, 3)
    assert spec.variable("hold_Fuel").high == 2
    labels = {f.label for f in spec.sys_safety} | {f.label for f in spec.sys_init}
    for part in ("init", "reset", "count", "saturate"):
        assert f"confirm:confirm_Target:{part}" in labels
        assert f"hold:hold_Fuel:{part}" in labels
    text = render_text(spec)
    assert (
        "TrackTarget ↔ TrackTargetBC ∧ hold_Fuel ≥ 2 ∧ Sensor ∧ R_BC ∧ confirm_Target ≥ 3" in text
    )
    assert "Refuel ↔ R_CS ∧ ¬(hold_Fuel ≥ 2)" in text
    # the other plays, which confirm nothing, read the raw DataOut
    assert "R_CS ∧ DataOut" in text


def test_the_compiled_counters_pass_both_verifiers(filtered: SymbolicController) -> None:
    assert verify_symbolic(filtered).ok
    machine = filtered.explicit
    assert machine is not None
    assert verify_controller(machine).ok


def test_a_controller_whose_counter_does_not_count_fails_verification(
    filtered: SymbolicController,
) -> None:
    """Not vacuous: the verifier reads the counter's formulas. Against a spec whose
    counter must stay 0 while Target holds, the synthesized controller is rejected."""
    spec = filtered.spec
    c, c_next = IntVar("confirm_Target"), IntVar("confirm_Target", primed=True)
    stuck = SpecFormula(
        Implies(
            conj([Next(Var("Target")), Compare("<", c, IntConst(2))]),
            Compare("=", c_next, IntConst(0)),
        ),
        label="confirm:confirm_Target:count",
    )
    mutated = replace(
        spec,
        sys_safety=tuple(
            stuck if f.label == "confirm:confirm_Target:count" else f for f in spec.sys_safety
        ),
    )
    result = verify_symbolic(replace(filtered, spec=mutated))
    assert not result.ok


def test_every_state_of_the_machine_counts_the_readings(filtered: SymbolicController) -> None:
    """On the explicit machine: TrackTarget only with the counter at 2, and along every
    transition the counter is the run of Target readings (saturated at 2)."""
    machine = filtered.explicit
    assert machine is not None
    for state in machine.states:
        values = machine.valuation(state.id)
        if values["TrackTarget"]:
            assert values["confirm_Target"] == 2
        if values["Refuel"]:
            assert values["hold_Fuel"] < 2
        for nxt in machine.successors[state.id]:
            after = machine.valuation(nxt)
            expected = min(values["confirm_Target"] + 1, 2) if after["Target"] else 0
            assert after["confirm_Target"] == expected
            held = min(values["hold_Fuel"] + 1, 2) if after["Fuel"] else 0
            assert after["hold_Fuel"] == held


def _run(text: str, events: str, steps: int = 14) -> list[tuple[str, ...]]:
    spec = compile_playbook(parse_playbook(text, "isr.yaml"))
    result = synthesize(spec)
    assert result.controller is not None
    scenario = parse_scenario(f"steps: {steps}\nevents:\n{events}")
    trace, _ = simulate(result.controller, scenario)
    return [s.behaviors for s in trace.steps]


TRACK = "  - {at: 0, call: TrackTargetBC}\n"


def test_confirm_2_ignores_a_one_step_blip_and_switches_one_step_later() -> None:
    blip = TRACK + "  - {at: 5, set: {Target: true}}\n  - {at: 6, set: {Target: false}}\n"
    plain = _run(ISR_TEXT, blip)
    confirmed = _run(_isr(confirm=2), blip)
    assert plain[5] == ("TrackTarget",)
    assert all("TrackTarget" not in b for b in confirmed)
    found = TRACK + "  - {at: 5, set: {Target: true}}\n"
    plain = _run(ISR_TEXT, found)
    confirmed = _run(_isr(confirm=2), found)
    first = [next(t for t, b in enumerate(run) if "TrackTarget" in b) for run in (plain, confirmed)]
    assert first == [5, 6]
    assert confirmed[5] == ("SearchArea",)


def test_hold_2_keeps_a_fuel_failure_for_two_steps() -> None:
    """Fuel false for one step, at step 2 (the vehicle searches R_BC): without hold the
    play resumes at step 3; with hold: 2 the failure counts at step 3 too, and the vehicle,
    now in R_CS, refuels before it flies back."""
    events = TRACK + "  - {at: 2, set: {Fuel: false}}\n  - {at: 3, set: {Fuel: true}}\n"
    plain = _run(ISR_TEXT, events, 7)
    held = _run(_isr(hold=2), events, 7)
    assert plain[2:4] == [(), ("SearchArea",)]
    assert held[2:6] == [(), ("Refuel",), (), ("SearchArea",)]


BAD = [
    ("confirm: 0", "plays.TrackTargetBC.confirm", "from 1 to 16"),
    ("confirm: 17", "plays.TrackTargetBC.confirm", "from 1 to 16"),
    ('confirm: "2"', "plays.TrackTargetBC.confirm", "without quotes"),
    ("confirm: true", "plays.TrackTargetBC.confirm", "whole number"),
    ("confirm: 1.5", "plays.TrackTargetBC.confirm", "whole number"),
]


@pytest.mark.parametrize(("line", "field", "words"), BAD)
def test_a_bad_confirm_names_the_line_and_field(line: str, field: str, words: str) -> None:
    text = ISR_TEXT.replace(
        "    mission_sensor: Target\n", f"    mission_sensor: Target\n    {line}\n"
    )
    number = next(n for n, t in enumerate(text.splitlines(), 1) if t.strip() == line)
    with pytest.raises(InputError) as caught:
        parse_playbook(text, "isr.yaml")
    [problem] = caught.value.diagnostics
    assert (problem.location.line, problem.location.field) == (number, field)
    assert words in problem.message + problem.fix


def test_confirm_without_a_mission_sensor_and_hold_on_a_mission_sensor() -> None:
    text = ISR_TEXT.replace("  Target:  {kind: mission, ", "  Target:  {kind: mission, hold: 2, ")
    with pytest.raises(InputError) as caught:
        parse_playbook(text, "isr.yaml")
    [problem] = caught.value.diagnostics
    assert problem.location.field == "sensors.Target.hold"
    assert "confirm: 2" in problem.fix
    minimal = (
        "playbook: p\nvehicles: [v]\nhub: A\nregions: {A: {}, B: {}}\n"
        "behaviors: {Go: {task: LoiterTask}}\nsensors: {}\n"
        "plays:\n  P: {behavior_1: Go, region_1: B, health: [], confirm: 2}\n"
    )
    with pytest.raises(InputError) as caught:
        parse_playbook(minimal, "p.yaml")
    [problem] = caught.value.diagnostics
    assert (problem.location.line, problem.location.field) == (8, "plays.P.confirm")
    assert "no mission_sensor" in problem.message


def test_a_name_that_a_counter_needs_is_a_duplicate() -> None:
    text = _isr(confirm=2).replace(
        "  Refuel:          {task: LoiterTask",
        "  confirm_Target:  {task: LoiterTask}\n  Refuel:          {task: LoiterTask",
    )
    with pytest.raises(InputError) as caught:
        parse_playbook(text, "isr.yaml")
    problems = [d for d in caught.value.diagnostics if d.code == "duplicate-name"]
    assert problems and "confirm_Target" in problems[0].message
    assert problems[0].location.field == "plays.TrackTargetBC.confirm"


def test_check_exits_2_with_file_line_and_field(tmp_path: Path) -> None:
    path = tmp_path / "isr.yaml"
    path.write_text(_isr(confirm=0), encoding="utf-8")
    number = next(n for n, t in enumerate(_isr(confirm=0).splitlines(), 1) if "confirm: 0" in t)
    done = subprocess.run(
        [str(PLAYCALL), "check", str(path)], capture_output=True, text=True, check=False
    )
    assert done.returncode == 2, done.stderr
    assert f"{path}:{number}:" in done.stderr and "plays.TrackTargetBC.confirm" in done.stderr
    assert "Traceback" not in done.stderr
