"""Overlapping contingencies: the warning, ``priority:`` and its compiled form (fix 7).

A harbor-like playbook has two contingencies that can fire together and demand different
regions: a low Battery sends the vessel to recharge at the Dock, a lost CommsLink sends it
to surface in OpenWater, two moves apart. Without priorities the synthesized controller
shuttles between them while both sensors stay failed, and ``check`` warns; with
priorities the lower contingency is masked and the vehicle goes to the winner's region
and stays. Everything runs on real synthesized controllers (explicit and symbolic).
"""

from __future__ import annotations

from dataclasses import replace

import jsonschema
import pytest
import yaml
from click.testing import CliRunner

from playcall.cli import main
from playcall.controller.symbolic import SymbolicController
from playcall.errors import Diagnostic, InputError
from playcall.ltl.printers import to_ascii
from playcall.pipeline import load_spec, synthesize
from playcall.playbook import parse_playbook, playbook_json_schema
from playcall.playbook.model import Playbook
from playcall.sim.discrete import simulate
from playcall.sim.scenario import parse_scenario
from playcall.spec.compiler import compile_playbook
from playcall.spec.model import GR1Spec
from playcall.verify.warnings import suspicious, suspicious_symbolic

from .conftest import ROOT

HARBOR = ROOT / "examples" / "harbor" / "playbook.yaml"

HEAD = """\
playbook: harbor-two
vehicles: [usv-1]
hub: Channel
start: Dock
regions:
  Dock: {}
  Channel: {}
  BerthA: {}
  OpenWater: {}
adjacency: star
behaviors:
  Patrol: {task: LineSearchTask}
  Recharge: {task: LoiterTask}
  Surface: {task: LoiterTask}
sensors:
  Battery: {kind: health}
  CommsLink: {kind: health}
plays:
  PatrolBerth: {behavior_1: Patrol, region_1: BerthA, health: [Battery, CommsLink]}
contingencies:
"""
LOW_BATTERY = (
    "  - {name: low-battery, health_false: [Battery], behavior: Recharge, region: Dock%s}\n"
)
LOST_COMMS = (
    "  - {name: lost-comms, health_false: [CommsLink], behavior: Surface, region: OpenWater%s}\n"
)


def harbor(battery: int | None = None, comms: int | None = None, extra: str = "") -> str:
    """The playbook with the given priorities (None: no ``priority:``)."""

    def prio(value: int | None) -> str:
        return "" if value is None else f", priority: {value}"

    return HEAD + LOW_BATTERY % prio(battery) + LOST_COMMS % prio(comms) + extra


BOTH_FAIL = """\
title: both sensors fail while patrolling
steps: 16
events:
  - {at: 0, call: PatrolBerth}
  - {at: 3, set: {Battery: false, CommsLink: false}}
"""


def controller(text: str) -> tuple[Playbook, SymbolicController]:
    playbook = parse_playbook(text, "harbor-two.yaml")
    result = synthesize(compile_playbook(playbook), explicit=True)
    assert result.realizable and result.controller is not None
    assert result.controller.explicit is not None
    return playbook, result.controller


def warnings_of(playbook: Playbook, ctrl: SymbolicController) -> list[Diagnostic]:
    """The overlap warnings; the explicit machine's and the symbolic ones must agree."""
    assert ctrl.explicit is not None
    explicit = [d for d in suspicious(ctrl.explicit, playbook) if d.code.startswith("overlap")]
    symbolic = [
        d
        for d in suspicious_symbolic(replace(ctrl, explicit=None), playbook)
        if d.code.startswith("overlap")
    ]
    assert explicit == symbolic
    return explicit


def regions_after_failure(ctrl: SymbolicController, kind: str) -> list[tuple[str, tuple[str, ...]]]:
    """(region, behaviors) of every step from the failure on, with the given executor."""
    run = ctrl if kind == "explicit" else replace(ctrl, explicit=None)
    commands = tuple(v.name for v in ctrl.spec.variables if v.role == "command")
    trace, _ = simulate(run, parse_scenario(BOTH_FAIL, "both.yaml", commands=commands))
    for step in trace.steps:
        assert "fallback" not in step.events, step
    return [(s.region, s.behaviors) for s in trace.steps[3:]]


def formula(spec: GR1Spec, label: str) -> str:
    for part in ("sys_safety", "sys_liveness"):
        for f in spec.part(part):
            if f.label == label:
                return to_ascii(f.formula)
    raise AssertionError(label)


# --- the problem and the warning -------------------------------------------------------


@pytest.mark.parametrize("kind", ["explicit", "symbolic"])
def test_without_priorities_the_vehicle_shuttles(kind: str) -> None:
    _, ctrl = controller(harbor())
    visits = regions_after_failure(ctrl, kind)
    after = [r for r, _ in visits[4:]]  # once it had time to reach either
    assert "Dock" in after and "OpenWater" in after, visits


def test_overlapping_contingencies_are_reported_with_both_names_sensors_and_demands() -> None:
    playbook, ctrl = controller(harbor())
    (warning,) = warnings_of(playbook, ctrl)
    assert warning.code == "overlapping-contingencies" and warning.severity == "warning"
    assert warning.location.file == "harbor-two.yaml"
    assert warning.location.line == 22  # the second contingency
    assert warning.location.field == "contingencies[1]"
    message = warning.message
    for text in (
        "contingency 'low-battery' (Battery failed → Recharge in Dock)",
        "contingency 'lost-comms' (CommsLink failed → Surface in OpenWater)",
        "Battery and CommsLink failed",
        "different regions (Dock and OpenWater)",
        "shuttling between Dock and OpenWater",
    ):
        assert text in message, message
    assert "priority: 2 on contingency 'low-battery'" in warning.fix
    assert "priority: 1 on contingency 'lost-comms'" in warning.fix


def test_half_given_priorities_still_warn_and_name_the_missing_one() -> None:
    playbook, ctrl = controller(harbor(battery=None, comms=1))
    (warning,) = warnings_of(playbook, ctrl)
    assert "give contingency 'low-battery' a priority too" in warning.fix
    assert "priority: 0 if contingency 'lost-comms' (priority 1) should win" in warning.fix


def test_assumptions_that_keep_the_triggers_apart_silence_the_warning() -> None:
    # the link never fails while the battery is low: the two can never fire together
    text = harbor(extra='assumptions: ["G (!X Battery -> X CommsLink)"]\n')
    playbook, ctrl = controller(text)
    assert warnings_of(playbook, ctrl) == []


def test_different_behaviors_in_one_region_warn_too() -> None:
    text = harbor().replace("region: OpenWater}", "region: Dock}")
    playbook, ctrl = controller(text)
    (warning,) = warnings_of(playbook, ctrl)
    assert "different behaviors (Recharge and Surface)" in warning.message
    assert "runs Recharge and Surface at once" in warning.message


def test_the_shipped_harbor_has_disjoint_contingencies_and_no_warning() -> None:
    loaded = load_spec(HARBOR)
    assert loaded.playbook is not None
    result = synthesize(loaded.spec)
    assert result.controller is not None
    found = suspicious_symbolic(result.controller, loaded.playbook)
    assert "overlapping-contingencies" not in {d.code for d in found}


def test_check_prints_the_warning_and_priorities_remove_it(tmp_path) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "harbor-two.yaml"
    path.write_text(harbor(), encoding="utf-8")
    result = CliRunner().invoke(main, ["check", str(path)])
    assert result.exit_code == 0, result.output
    assert "warning [contingencies[1]]" in result.output
    assert "can fire together" in result.output and "fix: give the one" in result.output
    path.write_text(harbor(battery=2, comms=1), encoding="utf-8")
    result = CliRunner().invoke(main, ["check", str(path)])
    assert result.exit_code == 0, result.output
    assert "REALIZABLE" in result.output and "can fire together" not in result.output


# --- priorities: compiled form and behaviour ------------------------------------------


def test_priority_masks_the_lower_contingency() -> None:
    spec = compile_playbook(parse_playbook(harbor(battery=2, comms=1)))
    assert formula(spec, "behavior:Recharge") == "Recharge <-> Dock & !Battery"
    assert formula(spec, "behavior:Surface") == "Surface <-> OpenWater & !CommsLink & Battery"
    assert formula(spec, "contingency:lost-comms:liveness") == "!CommsLink & Battery -> Surface"
    assert formula(spec, "contingency:low-battery:liveness") == "!Battery -> Recharge"
    lost = next(f for f in spec.sys_liveness if f.label == "contingency:lost-comms:liveness")
    assert "unless low-battery (priority 2) is triggered" in lost.provenance[0].detail


def test_no_priority_and_equal_ranks_compile_to_the_unmasked_templates() -> None:
    plain = compile_playbook(parse_playbook(harbor()))
    assert formula(plain, "behavior:Surface") == "Surface <-> OpenWater & !CommsLink"
    # one side ranked: unranked contingencies are never masked and mask nothing
    half = compile_playbook(parse_playbook(harbor(battery=5)))
    assert [f.formula for f in half.sys_safety] == [f.formula for f in plain.sys_safety]
    assert [f.formula for f in half.sys_liveness] == [f.formula for f in plain.sys_liveness]


def test_priorities_between_disjoint_triggers_leave_the_spec_unchanged() -> None:
    """The shipped harbor's contingencies can never fire together (storm needs the battery
    true): ranking them adds no (redundant) mask."""
    text = HARBOR.read_text(encoding="utf-8")
    ranked = text.replace("region: Dock}", "region: Dock, priority: 2}").replace(
        "region: BerthA}", "region: BerthA, priority: 1}"
    )
    assert ranked.count("priority:") == 2
    before = compile_playbook(parse_playbook(text))
    after = compile_playbook(parse_playbook(ranked))
    for part, formulas in before.parts():
        assert [f.formula for f in after.part(part)] == [f.formula for f in formulas], part


def test_three_levels_mask_by_every_higher_trigger() -> None:
    extra = (
        "  - {name: any-fault, health_false: [Battery, CommsLink], behavior: Patrol, "
        "region: BerthA, priority: 3}\n"
    )
    text = harbor(battery=2, comms=1).replace("contingencies:\n", "contingencies:\n" + extra)
    spec = compile_playbook(parse_playbook(text))
    assert formula(spec, "contingency:low-battery:liveness") == (
        "!Battery & !(!Battery & !CommsLink) -> Recharge"
    )
    assert formula(spec, "contingency:lost-comms:liveness") == (
        "!CommsLink & !(!Battery & !CommsLink) & Battery -> Surface"
    )


@pytest.mark.parametrize("kind", ["explicit", "symbolic"])
@pytest.mark.parametrize(
    ("battery", "comms", "winner", "behavior", "loser"),
    [(2, 1, "Dock", "Recharge", "Surface"), (1, 2, "OpenWater", "Surface", "Recharge")],
)
def test_with_priorities_the_vehicle_goes_to_the_winner_and_stays(
    kind: str, battery: int, comms: int, winner: str, behavior: str, loser: str
) -> None:
    playbook, ctrl = controller(harbor(battery=battery, comms=comms))
    assert warnings_of(playbook, ctrl) == []
    visits = regions_after_failure(ctrl, kind)
    arrived = next(i for i, (region, _) in enumerate(visits) if region == winner)
    assert arrived <= 2, visits  # the shortest way: Dock/BerthA -> Channel -> winner
    for region, behaviors in visits[arrived:]:
        assert region == winner, visits
        assert behavior in behaviors and loser not in behaviors, visits
    assert all(loser not in behaviors for _, behaviors in visits)


# --- the loader and the schema ----------------------------------------------------------


def errors(text: str) -> list[Diagnostic]:
    with pytest.raises(InputError) as info:
        parse_playbook(text, "harbor-two.yaml")
    return list(info.value.diagnostics)


@pytest.mark.parametrize(
    ("value", "shown", "fix"),
    [
        ('"2"', "the string '2'", "write it without quotes: priority: 2"),
        ("1.5", "the number 1.5", "write a whole number"),
        ("true", "the boolean true", "write a whole number"),
        ("[1]", "a list", "write a whole number"),
    ],
)
def test_a_priority_must_be_an_integer(value: str, shown: str, fix: str) -> None:
    text = harbor().replace("region: Dock}", f"region: Dock, priority: {value}}}")
    (error,) = errors(text)
    assert error.code == "wrong-type"
    assert error.location.line == 21 and error.location.field == "contingencies[0].priority"
    assert f"the priority of contingency 'low-battery' must be an integer, not {shown}" in (
        error.message
    )
    assert fix in error.fix


def test_priorities_are_read_null_is_absent_and_negatives_are_fine() -> None:
    playbook = parse_playbook(harbor(battery=-1, comms=-7))
    assert [c.priority for c in playbook.contingencies] == [-1, -7]
    text = harbor().replace("region: Dock}", "region: Dock, priority: ~}")
    assert [c.priority for c in parse_playbook(text).contingencies] == [None, None]


def test_equal_priorities_are_an_error_only_where_they_matter() -> None:
    (error,) = errors(harbor(battery=1, comms=1))
    assert error.code == "duplicate-priority"
    assert error.location.line == 22 and error.location.field == "contingencies[1].priority"
    assert "contingency 'lost-comms' has the same priority 1 as contingency 'low-battery'" in (
        error.message
    )
    assert "(line 21)" in error.message and "different regions (Dock and OpenWater)" in (
        error.message
    )
    assert "priority: 2 on contingency 'low-battery'" in error.fix
    # the same demands: the order cannot matter
    same = harbor(battery=1, comms=1).replace(
        "behavior: Surface, region: OpenWater", "behavior: Recharge, region: Dock"
    )
    assert [c.priority for c in parse_playbook(same).contingencies] == [1, 1]
    # triggers that cannot hold together (lost-comms needs the battery that low-battery lacks)
    apart = harbor(battery=1, comms=1).replace(
        "health_false: [CommsLink],", "health_false: [CommsLink], health_true: [Battery],"
    )
    assert [c.priority for c in parse_playbook(apart).contingencies] == [1, 1]


def test_the_schema_knows_priority() -> None:
    validator = jsonschema.Draft202012Validator(playbook_json_schema())
    good = yaml.safe_load(harbor(battery=2, comms=1))
    assert list(validator.iter_errors(good)) == []
    bad = yaml.safe_load(harbor().replace("region: Dock}", "region: Dock, priority: high}"))
    assert list(validator.iter_errors(bad))
