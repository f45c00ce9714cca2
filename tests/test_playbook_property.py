"""Property tests: whatever the input, the loader returns a Playbook or raises an
InputError (never another exception), and what it accepts the JSON Schema accepts."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import jsonschema
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from playcall.errors import InputError
from playcall.playbook import Playbook, parse_playbook, playbook_json_schema

ISR_TEXT = (Path(__file__).parent / "playbooks" / "isr.yaml").read_text(encoding="utf-8")
ISR: dict[str, Any] = yaml.safe_load(ISR_TEXT)
VALIDATOR = jsonschema.Draft202012Validator(playbook_json_schema())

SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# Names: mostly valid and colliding (so references sometimes resolve), some invalid.
GOOD_NAMES = ["R_o", "R_CS", "R_BC", "A", "B", "Search", "Refuel", "Fuel", "Target", "Go"]
BAD_NAMES = ["region", "G", "true", "R-1", "1x", "", " ", "X", "one", "a.b", "!Target"]
names = st.sampled_from(GOOD_NAMES) | st.sampled_from(BAD_NAMES) | st.text(max_size=6)

scalars = (
    st.none()
    | st.booleans()
    | st.integers(-3, 3)
    | st.floats(allow_nan=True, allow_infinity=True)
    | names
)
values = st.recursive(
    scalars,
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(names, inner, max_size=3),
    max_leaves=8,
)
formulas = st.sampled_from(
    [
        "G F Fuel",
        "G (Fuel -> X Fuel)",
        "Target",
        "G (R_CS -> F Go)",
        "F G A",
        "G (",
        "x = 1",
        "G (Target -> X R_CS)",
        "GF (Refuel -> Fuel)",
        "X X Fuel",
        "!Target & !Fuel",
    ]
) | st.text(max_size=12)


def name_list(min_size: int = 0) -> st.SearchStrategy[list[Any]]:
    return st.lists(names | scalars, min_size=min_size, max_size=4)


regions = st.dictionaries(
    names,
    st.none()
    | st.fixed_dictionaries(
        {},
        optional={
            "polygon": st.lists(
                st.lists(st.integers(-2, 4), min_size=2, max_size=2) | scalars, max_size=5
            ),
            "description": st.text(max_size=5),
        },
    ),
    max_size=4,
)
behaviors = st.dictionaries(
    names,
    names
    | st.fixed_dictionaries(
        {"task": st.sampled_from(["AreaSearchTask", "LoiterTask", "Bogus"]) | scalars},
        optional={"parameters": values, "description": values},
    ),
    max_size=4,
)
sensors = st.dictionaries(
    names,
    st.sampled_from(["mission", "health", "other"])
    | st.fixed_dictionaries(
        {"kind": st.sampled_from(["mission", "health"]) | scalars},
        optional={"holds_until": names, "restored_by": names},
    ),
    max_size=4,
)
plays = st.dictionaries(
    names,
    st.fixed_dictionaries(
        {},
        optional={
            "behavior_1": names,
            "region_1": names,
            "mission_sensor": names,
            "behavior_2": names,
            "region_2": names,
            "health": name_list() | scalars,
            "description": values,
        },
    ),
    max_size=3,
)
contingencies = st.lists(
    st.fixed_dictionaries(
        {},
        optional={
            "health_false": name_list(),
            "health_true": name_list(),
            "behavior": names,
            "region": names,
            "name": names,
            "priority": scalars,
        },
    )
    | values,
    max_size=2,
)
options = st.fixed_dictionaries(
    {},
    optional={
        "contingency": st.sampled_from(["triggered", "paper", "bogus"]),
        "exclusive_behaviors": st.booleans() | scalars,
        "idle_behavior": names,
        "merge_behaviors": st.booleans(),
        "adjacency_tolerance": st.floats(allow_nan=True) | scalars,
    },
)
adjacency = (
    st.sampled_from(["star", "geometry", "bogus"])
    | st.dictionaries(names, name_list(), max_size=4)
    | scalars
)
playbooks = st.fixed_dictionaries(
    {},
    optional={
        "playbook": names,
        "vehicles": name_list() | scalars,
        "hub": names,
        "regions": regions | values,
        "adjacency": adjacency,
        "start": names,
        "behaviors": behaviors | values,
        "sensors": sensors | values,
        "plays": plays | values,
        "contingencies": contingencies,
        "assumptions": st.lists(formulas, max_size=3) | values,
        "guarantees": st.lists(formulas, max_size=3) | values,
        "options": options | values,
        "extra": values,
    },
)


IDENTIFIERS = st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,4}", fullmatch=True)


@st.composite
def coherent_playbooks(draw: st.DrawFn) -> dict[str, Any]:
    """Playbooks built from declared names, each reference right with high probability:
    many are valid, the others have a few realistic mistakes."""
    pool = draw(st.lists(IDENTIFIERS, min_size=4, max_size=12, unique=True))
    cuts = sorted(draw(st.lists(st.integers(1, len(pool) - 1), min_size=3, max_size=3)))
    region_names = pool[: cuts[0]]
    behavior_names = pool[cuts[0] : cuts[1]] or ["B_x"]
    sensor_names = pool[cuts[1] : cuts[2]]
    command_names = pool[cuts[2] :]
    kinds = {n: draw(st.sampled_from(["mission", "health"])) for n in sensor_names}
    mission = [n for n, k in kinds.items() if k == "mission"]
    health = [n for n, k in kinds.items() if k == "health"]

    def ref(candidates: list[str]) -> Any:
        if candidates and draw(st.integers(0, 19)) < 19:  # the simplest draw is right
            return draw(st.sampled_from(candidates))
        return draw(names | scalars)

    def some(candidates: list[str]) -> list[Any]:
        return [ref(candidates) for _ in range(draw(st.integers(0, min(2, len(candidates)))))]

    regions: dict[str, Any] = {}
    for i, name in enumerate(region_names):
        body: dict[str, Any] = {}
        if draw(st.booleans()):
            x = 3 * i + draw(st.sampled_from([0, 0, 0, 2]))  # sometimes touching/overlapping
            body["polygon"] = [[x, 0], [x + 2, 0], [x + 2, 2], [x, 2]]
        regions[name] = body
    data: dict[str, Any] = {
        "playbook": draw(st.sampled_from(["p", "demo-1"])),
        "vehicles": draw(
            st.lists(st.sampled_from(["uav-1", "uav-2", 7]), min_size=1, max_size=2, unique=True)
        ),
        "regions": regions,
        "behaviors": {
            b: {"task": draw(st.sampled_from(["LoiterTask", "AreaSearchTask"]))}
            for b in behavior_names
        },
        "sensors": {n: {"kind": k} for n, k in kinds.items()},
    }
    mode = draw(st.sampled_from(["star", "star", "explicit", "geometry", "none"]))
    if mode != "none":
        data["hub"] = ref(region_names)
    if mode == "geometry":
        data["adjacency"] = "geometry"
    elif mode == "explicit":
        data["adjacency"] = {
            r: [x for x in region_names if x != r and draw(st.booleans())] for r in region_names
        }
    plays: dict[str, Any] = {}
    for command in command_names:
        play: dict[str, Any] = {"behavior_1": ref(behavior_names), "health": some(health)}
        if draw(st.booleans()):
            play["region_1"] = ref(region_names)
        if mission and draw(st.booleans()):
            literal = ref(mission)
            if isinstance(literal, str) and draw(st.booleans()):
                literal = "!" + literal
            play["mission_sensor"] = literal
            play["behavior_2"] = ref(behavior_names)
            if draw(st.booleans()):
                play["region_2"] = ref(region_names)
        plays[command] = play
    data["plays"] = plays
    if health and draw(st.booleans()):
        data["contingencies"] = [
            {
                "health_false": [ref(health)],
                "behavior": ref(behavior_names),
                "region": ref(region_names),
                **({"priority": draw(st.integers(-2, 2) | scalars)} if draw(st.booleans()) else {}),
            }
            for _ in range(draw(st.integers(1, 2)))
        ]
    env = command_names + sensor_names
    every = env + region_names + behavior_names
    templates = [
        lambda: f"G F {ref(every)}",
        lambda: f"G ({ref(every)} -> X {ref(env)})",
        lambda: f"!{ref(env)}",
        lambda: f"G ({ref(env)} -> X {ref(every)})",  # may be a system next in an assumption
        lambda: f"G ({ref(every)} -> F {ref(every)})",  # not GR(1)
    ]
    for key in ("assumptions", "guarantees"):
        if draw(st.booleans()):
            data[key] = [draw(st.sampled_from(templates))() for _ in range(draw(st.integers(1, 2)))]
    if draw(st.booleans()):
        data["options"] = {
            "exclusive_behaviors": draw(st.booleans()),
            "contingency": draw(st.sampled_from(["triggered", "paper"])),
        }
    return data


def check(data: Any) -> Playbook | InputError:
    """The property: a Playbook or an InputError; if a Playbook, the schema agrees."""
    text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True)
    try:
        result: Playbook | InputError = parse_playbook(text, "prop.yaml")
    except InputError as exc:
        assert exc.diagnostics
        for d in exc.diagnostics:
            assert d.code and d.message and d.location.file == "prop.yaml"
        return exc
    errors = [e.message for e in VALIDATOR.iter_errors(data)]
    assert not errors, f"the loader accepts but the schema rejects:\n{text}\n{errors}"
    return result


@SETTINGS
@given(playbooks)
def test_random_playbooks(data: dict[str, Any]) -> None:
    check(data)


@SETTINGS
@given(coherent_playbooks())
def test_random_coherent_playbooks(data: dict[str, Any]) -> None:
    check(data)


# --- mutations of the valid example ------------------------------------------------


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for k, v in node.items():
            out.extend(_paths(v, (*prefix, k)))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.extend(_paths(v, (*prefix, i)))
    return out


ISR_PATHS = _paths(ISR)


def _parent(data: Any, path: tuple[Any, ...]) -> Any:
    for p in path[:-1]:
        data = data[p]
    return data


references = st.sampled_from(
    [
        "R_o",
        "R_CS",
        "R_BC",
        "R_F",
        "R_B",
        "SearchArea",
        "Refuel",
        "Fuel",
        "Target",
        "!Target",
        "DataOut",
        "TrackTargetBC",
        "Nope",
    ]
)
mutation = st.tuples(
    st.sampled_from(["delete", "replace", "reference", "rename", "type"]),
    st.sampled_from(ISR_PATHS),
    values,
    references,
)


def _mutate(data: Any, op: str, path: tuple[Any, ...], value: Any, ref: str) -> None:
    key = path[-1]
    try:
        parent = _parent(data, path)
        current = parent[key]
    except (KeyError, IndexError, TypeError):
        return  # an earlier mutation removed or replaced it
    if not isinstance(parent, dict | list):
        return
    if op == "delete":
        del parent[key]
    elif op == "replace":
        parent[key] = value
    elif op == "reference":
        parent[key] = ref
    elif op == "rename" and isinstance(parent, dict):
        parent[ref] = parent.pop(key)
    elif op == "type":
        if isinstance(current, list):
            parent[key] = {str(i): v for i, v in enumerate(current)}
        elif isinstance(current, dict):
            parent[key] = list(current)
        elif isinstance(current, str):
            parent[key] = [current]
        else:
            parent[key] = str(current)


@SETTINGS
@given(st.lists(mutation, min_size=1, max_size=4))
def test_mutations_of_the_example(mutations: list[tuple[str, tuple[Any, ...], Any, str]]) -> None:
    data = copy.deepcopy(ISR)
    for op, path, value, ref in mutations:
        _mutate(data, op, path, value, ref)
    check(data)


@SETTINGS
@given(
    st.lists(
        st.tuples(st.integers(0, len(ISR_TEXT)), st.integers(0, 4), st.text(max_size=3)),
        min_size=1,
        max_size=3,
    )
)
def test_text_edits_of_the_example(edits: list[tuple[int, int, str]]) -> None:
    """Raw character edits (YAML syntax errors, broken indentation, odd characters)."""
    text = ISR_TEXT
    for pos, cut, insert in edits:
        pos = min(pos, len(text))
        text = text[:pos] + insert + text[pos + cut :]
    try:
        parse_playbook(text, "edit.yaml")
    except InputError as exc:
        assert exc.diagnostics
        for d in exc.diagnostics:
            assert d.location.line >= 0 and d.location.column >= 0


def test_unmodified_example_passes_the_property() -> None:
    assert isinstance(check(copy.deepcopy(ISR)), Playbook)
