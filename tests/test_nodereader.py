"""One NodeReader for every file: the same bad YAML gets the same diagnostic (code, line,
field, and the same fix) in a playbook and in a fleet file."""

from __future__ import annotations

import re
from collections.abc import Callable

import pytest

from playcall.errors import Diagnostic, InputError
from playcall.fleet.loader import parse_fleet
from playcall.playbook import parse_playbook
from tests.test_fleet_helpers import ISR_PLAYBOOK, KEY
from tests.test_playbook_loader import BASE

PLAYBOOK = BASE  # a small valid playbook; its last section is the contingencies list
FLEET_HEAD = f"""\
fleet: test
key: "{KEY}"
vehicles:
  uav-1: {{playbook: {ISR_PLAYBOOK}, start: [5, 6]}}
"""
# the fleet file padded with comments to the playbook's length: what is appended to both
# starts on the same line
FLEET = FLEET_HEAD + "#\n" * (PLAYBOOK.count("\n") - FLEET_HEAD.count("\n"))
END = PLAYBOOK.count("\n")  # the last line of both


def playbook_errors(extra: str) -> tuple[Diagnostic, ...]:
    with pytest.raises(InputError) as info:
        parse_playbook(PLAYBOOK + extra, "p.yaml")
    return info.value.diagnostics


def fleet_errors(extra: str) -> tuple[Diagnostic, ...]:
    with pytest.raises(InputError) as info:
        parse_fleet(FLEET + extra, "f.yaml")
    return info.value.diagnostics


def first(diagnostics: tuple[Diagnostic, ...], code: str) -> Diagnostic:
    found = [d for d in diagnostics if d.code == code]
    assert found, "\n".join(d.render() for d in diagnostics)
    return found[0]


def neutral(text: str) -> str:
    """``text`` without the name of the file kind."""
    for name in ("a playbook", "the playbook", "a fleet file", "the fleet file"):
        text = text.replace(name, "FILE")
    return text


def test_the_bases_load() -> None:
    assert parse_playbook(PLAYBOOK).name == "demo"
    assert parse_fleet(FLEET).name == "test"


# the same text appended to both files: the same code, line, field, message and fix
SAME = [
    ("duplicate-key", "description: a\ndescription: b\n", 2, "description"),
    ("wrong-type", "description: [a, b]\n", 1, "description"),
    ("wrong-type", "description: yes\n", 1, "description"),
    ("wrong-type", "description: 1.5\n", 1, "description"),
    ("wrong-type", "description: {a: b}\n", 1, "description"),
    ("yaml-merge-key", "<<: {description: x}\n", 1, ""),
    ("wrong-type", "? [a, b]\n: x\n", 1, ""),
    ("yaml-recursive-alias", "description: &a [*a]\n", 1, "description[0]"),
]


@pytest.mark.parametrize(("code", "extra", "line", "field"), SAME)
def test_the_same_yaml_gets_the_same_diagnostic(
    code: str, extra: str, line: int, field: str
) -> None:
    in_playbook = first(playbook_errors(extra), code)
    in_fleet = first(fleet_errors(extra), code)
    for d in (in_playbook, in_fleet):
        assert (d.location.line, d.location.field) == (END + line, field), d.render()
    assert in_playbook.location.column == in_fleet.location.column
    # a playbook's and a fleet file's messages differ only in the name of the file kind
    assert neutral(in_playbook.message) == neutral(in_fleet.message)
    if code != "wrong-type" or "must be a string" in in_playbook.message:
        assert in_playbook.fix.replace('"..."', "...") == in_fleet.fix.replace('"..."', "...")


def test_a_boolean_where_a_string_belongs_is_quoted_in_both() -> None:
    for d in (
        first(playbook_errors("description: yes\n"), "wrong-type"),
        first(fleet_errors("description: yes\n"), "wrong-type"),
    ):
        assert "YAML reads yes/no/on/off/true/false as booleans" in d.message
        assert d.fix == 'quote it: description: "yes"'


@pytest.mark.parametrize(
    "extra",
    ["description: !foo bar\n", "description: !!binary aGVsbG8=\n", "description: !Target\n"],
)
def test_tags_are_refused_in_both(extra: str) -> None:
    in_playbook = first(playbook_errors(extra), "yaml-tag")
    in_fleet = first(fleet_errors(extra), "yaml-tag")
    for d in (in_playbook, in_fleet):
        assert (d.location.line, d.location.field) == (END + 1, "description"), d.render()
    assert neutral(in_playbook.fix) == neutral(in_fleet.fix)


# different fields of the two formats, of the same kind: the same code and line, the same
# form of fix
KINDRED = [
    # a boolean written in quotes
    (
        'options: {exclusive_behaviors: "true"}\n',
        'zenoh: {gossip: "true"}\n',
        ("options.exclusive_behaviors", "zenoh.gossip"),
        "write true or false without quotes: ",
    ),
    # a number written in quotes
    (
        'options: {adjacency_tolerance: "0.5"}\n',
        'security: {window_s: "0.5"}\n',
        ("options.adjacency_tolerance", "security.window_s"),
        "write it without quotes: ",
    ),
    # YAML 1.1 reads 1e-3 as a string
    (
        "options: {adjacency_tolerance: 1e-3}\n",
        "security: {window_s: 1e-3}\n",
        ("options.adjacency_tolerance", "security.window_s"),
        "1.0e-3",
    ),
    # an integer written in quotes
    (
        '  - {health_false: [Fuel], behavior: Refuel, priority: "7"}\n',
        'world: {seed: "7"}\n',
        ("contingencies[1].priority", "world.seed"),
        "write it without quotes: ",
    ),
    # a scalar where a list belongs
    (
        "assumptions: G F R_o\n",
        "operators: alice\n",
        ("assumptions", "operators"),
        "write it as a list: ",
    ),
    # null where a mapping belongs (a contingency, an operator)
    (
        "#\n  - null\n",
        "operators:\n  - null\n",
        ("contingencies[1]", "operators[0]"),
        "for example ",
    ),
    # a list where a boolean belongs
    (
        "options: {merge_behaviors: [true]}\n",
        "zenoh: {gossip: [true]}\n",
        ("options.merge_behaviors", "zenoh.gossip"),
        "for example ",
    ),
]


@pytest.mark.parametrize(("in_playbook", "in_fleet", "fields", "fix"), KINDRED)
def test_the_same_mistake_gets_the_same_kind_of_diagnostic(
    in_playbook: str, in_fleet: str, fields: tuple[str, str], fix: str
) -> None:
    line = END + in_playbook.count("\n")
    assert line == END + in_fleet.count("\n")
    found = (
        first(playbook_errors(in_playbook), "wrong-type"),
        first(fleet_errors(in_fleet), "wrong-type"),
    )
    for d, field in zip(found, fields, strict=True):
        assert (d.location.line, d.location.field) == (line, field), d.render()
        assert fix in d.fix, d.render()


def test_null_and_timestamps_read_the_same_in_both() -> None:
    """An empty description is an empty string, a date is its text, in both files."""
    for extra, expected in (("description:\n", ""), ("description: 2024-01-01\n", "2024-01-01")):
        assert parse_playbook(PLAYBOOK + extra).description == expected
        assert parse_fleet(FLEET + extra).description == expected


def test_null_is_empty_only_where_empty_is_allowed() -> None:
    """An optional section may be empty (null); a vehicle, a point or a list of
    endpoints may not, as a play may not in a playbook."""
    assert parse_fleet(FLEET + "world:\nteams:\nconstraints:\n").teams == ()
    for extra, field in (
        ("  uav-2:\n", "vehicles.uav-2"),
        ("zenoh: {listen: }\n", "zenoh.listen"),
    ):
        text = FLEET_HEAD + extra
        with pytest.raises(InputError) as info:
            parse_fleet(text, "f.yaml")
        d = first(info.value.diagnostics, "wrong-type")
        assert d.location.field == field and "not nothing (null)" in d.message


# --- the other files read through NodeReader: scenarios, classifiers, vehicle models -----

SCENARIO = "steps: 4\nevents:\n  - {at: 0, call: TrackTargetBC}\n"
CLASSIFIER = "sensors:\n  Target: {false_positive: 0.05}\n"


def scenario_errors(text: str) -> tuple[Diagnostic, ...]:
    from playcall.sim.scenario import parse_scenario

    with pytest.raises(InputError) as info:
        parse_scenario(text, "s.yaml")
    return info.value.diagnostics


def classifier_errors(text: str) -> tuple[Diagnostic, ...]:
    from playcall.sim.classifier import parse_classifier

    with pytest.raises(InputError) as info:
        parse_classifier(text, "c.yaml")
    return info.value.diagnostics


@pytest.mark.parametrize(
    ("errors", "base", "prefix"),
    [(scenario_errors, SCENARIO, "scenario"), (classifier_errors, CLASSIFIER, "classifier")],
)
def test_a_format_keeps_its_codes_and_gets_the_readers_messages(
    errors: Callable[[str], tuple[Diagnostic, ...]], base: str, prefix: str
) -> None:
    """A scenario and a classifier file report a duplicate key, a merge key and an unknown
    key as a playbook does, each with its own stable code."""
    in_playbook = first(playbook_errors("description: a\ndescription: b\n"), "duplicate-key")
    duplicate = first(errors(base + "seed: 1\nseed: 2\n"), f"{prefix}-duplicate-key")

    def same(message: str) -> str:
        return re.sub(r"in (a|the) \w+ \(first at line \d+\)", "in FILE", message)

    assert same(duplicate.message) == same(in_playbook.message).replace("description", "seed")
    assert duplicate.fix == in_playbook.fix.replace("description", "seed")
    merge = first(errors(base + "<<: {a: 1}\n"), f"{prefix}-unknown-key")
    assert merge.message.startswith("YAML merge keys (<<) are not supported in a")
    unknown = first(errors(base + "sede: 1\n"), f"{prefix}-unknown-key")
    assert unknown.message.startswith("unknown key 'sede' in ")


def test_the_classifiers_numbers_are_read_as_every_number() -> None:
    quoted = first(
        classifier_errors('sensors:\n  Target: {false_positive: "0.5"}\n'), "classifier-type"
    )
    assert quoted.fix == "write it without quotes: false_positive: 0.5"
    exponent = first(
        classifier_errors("sensors:\n  Target: {false_positive: 1e-3}\n"), "classifier-type"
    )
    assert exponent.fix == "write false_positive: 1.0e-3"
    infinite = first(classifier_errors("period: .inf\nsensors: {}\n"), "classifier-range")
    assert infinite.message == "period must be a finite number"


def test_a_vehicle_models_exponent_gets_the_fix_that_works() -> None:
    d = first(playbook_errors("vehicle: {speed: 1e-3}\n"), "wrong-type")
    assert d.location.field == "vehicle.speed" and d.fix == "write speed: 1.0e-3"
