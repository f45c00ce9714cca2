"""The playbook loader: the good example, every error class with its exact position and
field, all errors at once, locations on the model, warnings."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

from playcall.errors import Diagnostic, InputError
from playcall.playbook import (
    ERRORS,
    WARNINGS,
    Playbook,
    SensorLiteral,
    load_playbook,
    parse_playbook,
    render_warning,
)

HERE = Path(__file__).parent
PLAYBOOKS = HERE / "playbooks"
ISR = PLAYBOOKS / "isr.yaml"
EXAMPLE = HERE.parent / "examples" / "isr" / "playbook.yaml"

# A small valid playbook; the bad cases below change one line of it (keeping the line
# numbers) so that each expected position is easy to check by eye.
BASE = """\
playbook: demo
vehicles: [uav-1]
hub: R_o
regions:
  R_o: {}
  R_CS: {}
behaviors:
  SearchArea: {task: AreaSearchTask}
  Refuel: {task: LoiterTask}
sensors:
  Target: {kind: mission}
  Fuel: {kind: health}
plays:
  Search:
    behavior_1: SearchArea
    region_1: R_CS
    health: [Fuel]
contingencies:
  - {health_false: [Fuel], behavior: Refuel, region: R_CS}
"""


def mutate(old: str, new: str, text: str = BASE) -> str:
    assert text.count(old) == 1, old
    return text.replace(old, new)


def errors_of(text: str) -> tuple[Diagnostic, ...]:
    with pytest.raises(InputError) as info:
        parse_playbook(text, "t.yaml")
    diags = info.value.diagnostics
    assert diags, "an InputError must carry diagnostics"
    for d in diags:
        assert d.code in ERRORS, f"undocumented error code {d.code!r}"
        assert d.fix, f"every error has a fix: {d.render()}"
    return diags


def expect(
    text: str,
    code: str,
    line: int,
    field: str,
    *,
    column: int | None = None,
    contains: tuple[str, ...] = (),
) -> Diagnostic:
    """The first diagnostic with ``code``; asserts its line, field (in the rendered
    message) and, optionally, column and message fragments."""
    diags = errors_of(text)
    rendered = "\n".join(d.render() for d in diags)
    matching = [d for d in diags if d.code == code]
    assert matching, f"no {code} in:\n{rendered}"
    d = matching[0]
    assert d.location.file == "t.yaml"
    assert d.location.line == line, d.render()
    if column is not None:
        assert d.location.column == column, d.render()
    if field:
        assert f"[{field}]" in d.render(), d.render()
    else:
        assert d.location.field == ""
    for fragment in contains:
        assert fragment in d.render(), d.render()
    return d


# --- the good examples -------------------------------------------------------------


def test_base_is_valid() -> None:
    playbook = parse_playbook(BASE)
    assert playbook.commands == ("Search",)
    assert [w.code for w in playbook.warnings] == ["unused-sensor"]  # Target


def test_isr_example_loads() -> None:
    pb = load_playbook(ISR)
    assert isinstance(pb, Playbook)
    assert pb.name == "isr-demo"
    assert pb.vehicles == ("uav-1", "uav-2")
    assert pb.region_names == ("R_o", "R_CS", "R_BC", "R_F")
    assert pb.hub == "R_o" and pb.start == "R_o"
    assert pb.adjacency_mode == "star"
    assert pb.adjacency == (
        ("R_o", ("R_CS", "R_BC", "R_F")),
        ("R_CS", ("R_o",)),
        ("R_BC", ("R_o",)),
        ("R_F", ("R_o",)),
    )
    assert pb.behavior_names == (
        "SearchArea",
        "SearchPerimeter",
        "TrackTarget",
        "DeliverData",
        "Refuel",
    )
    assert pb.behavior("SearchArea").task == "AreaSearchTask"
    assert pb.behavior("SearchPerimeter").task == "LineSearchTask"
    assert pb.behavior("TrackTarget").parameters == (("LoiterType", "Circular"),)
    assert [s.name for s in pb.mission_sensors] == ["Target", "DataOut"]
    assert [s.name for s in pb.health_sensors] == ["Fuel", "Sensor"]
    assert pb.sensor("DataOut").holds_until == "DeliverData"
    assert pb.sensor("Fuel").restored_by == "Refuel"
    assert pb.commands == ("TrackTargetBC", "SearchForest", "SearchForestPerimeter")
    track = pb.play("TrackTargetBC")
    assert (track.behavior_1, track.region_1, track.behavior_2, track.region_2) == (
        "SearchArea",
        "R_BC",
        "TrackTarget",
        "R_BC",
    )
    assert track.mission_sensor == SensorLiteral("Target")
    assert track.health == ("Fuel", "Sensor")
    forest = pb.play("SearchForest")
    assert (forest.behavior_1, forest.region_1, forest.behavior_2, forest.region_2) == (
        "SearchArea",
        "R_F",
        "DeliverData",
        "R_CS",
    )
    perimeter = pb.play("SearchForestPerimeter")
    assert perimeter.behavior_1 == "SearchPerimeter"
    assert perimeter.mission_sensor == SensorLiteral("DataOut")
    (refuel,) = pb.contingencies
    assert (refuel.health_false, refuel.health_true, refuel.behavior, refuel.region) == (
        ("Fuel",),
        (),
        "Refuel",
        "R_CS",
    )
    assert refuel.label == "refuel"
    assert pb.options.contingency == "triggered"
    assert pb.options.merge_behaviors and not pb.options.exclusive_behaviors
    assert pb.warnings == ()
    assert pb.source == str(ISR)


@pytest.mark.skipif(not EXAMPLE.exists(), reason="examples/isr/playbook.yaml not present")
def test_shipped_example_loads_without_warnings() -> None:
    pb = load_playbook(EXAMPLE)
    assert pb.warnings == ()
    assert pb.region_names == ("R_o", "R_CS", "R_BC", "R_F")


@pytest.mark.parametrize("path", [ISR, EXAMPLE], ids=["tests", "examples"])
def test_isr_polygons_are_consistent_with_the_star(path: Path) -> None:
    """In both drawings (hub without polygon; hub polygon around the others) the map that
    `adjacency: geometry` derives is the paper's star (8)."""
    if not path.exists():
        pytest.skip("example not present")
    star = load_playbook(path)
    text = path.read_text(encoding="utf-8")
    geo = parse_playbook(mutate("adjacency: star", "adjacency: geometry", text), str(path))
    assert geo.adjacency_mode == "geometry"
    assert geo.adjacency == star.adjacency
    assert geo.warnings == ()


def test_model_locations() -> None:
    pb = load_playbook(ISR)
    lines = ISR.read_text(encoding="utf-8").splitlines()

    def line_of(pattern: str) -> int:
        return next(i for i, text in enumerate(lines, 1) if re.search(pattern, text))

    assert pb.where("hub").line == line_of(r"^hub:")
    assert pb.where("hub").column == len("hub: ") + 1
    assert pb.where("hub").field == "hub"
    assert pb.where("vehicles[1]").column == len("vehicles: [uav-1, ") + 1
    track = pb.play("TrackTargetBC")
    assert track.where("").line == line_of(r"^  TrackTargetBC:")
    assert track.where("region_1").field == "plays.TrackTargetBC.region_1"
    assert track.where("health[1]").line == track.where("health").line
    assert pb.region("R_CS").where("polygon").line == line_of(r"polygon: \[\[0, 0\]")
    assert pb.sensor("DataOut").where("holds_until").line == line_of(r"^    holds_until:")
    (refuel,) = pb.contingencies
    assert refuel.where("behavior").line == line_of(r"behavior: Refuel, region")
    assert refuel.where("").field == "contingencies[0]"
    # a field that is not written falls back to the object's own position
    assert track.where("nonexistent").line == track.where("").line


# --- bad playbooks: one error class each ------------------------------------------

CASES: list[tuple[str, str, str, int, str, tuple[str, ...]]] = [
    # (id, text, code, line, field, fragments of the rendered message)
    ("yaml-syntax", mutate("hub: R_o", "hub: R_o: x"), "yaml-syntax", 3, "", ("quote",)),
    ("not-a-mapping", "- R_o\n- R_CS\n", "not-a-mapping", 1, "", ("a list",)),
    ("empty-file", "# nothing here\n", "empty-file", 1, "", ()),
    (
        "missing-key",
        mutate("    behavior_1: SearchArea", "    description: none"),
        "missing-key",
        14,
        "plays.Search.behavior_1",
        ("play Search has no 'behavior_1'",),
    ),
    (
        "missing-top-key",
        mutate("vehicles: [uav-1]", "# no vehicles"),
        "missing-key",
        1,
        "vehicles",
        (),
    ),
    (
        "missing-hub-for-star",
        mutate("hub: R_o", "start: R_o"),
        "missing-key",
        1,
        "hub",
        ("hub: R_o",),
    ),
    (
        "unknown-key",
        mutate("    region_1: R_CS", "    regon_1: R_CS"),
        "unknown-key",
        16,
        "plays.Search.regon_1",
        ("did you mean 'region_1'?",),
    ),
    (
        "unknown-top-key",
        mutate("playbook: demo", "playbok: demo"),
        "unknown-key",
        1,
        "playbok",
        ("did you mean 'playbook'?",),
    ),
    (
        "wrong-type-list",
        mutate("    health: [Fuel]", "    health: Fuel"),
        "wrong-type",
        17,
        "plays.Search.health",
        ("must be a list", "[Fuel]"),
    ),
    (
        "wrong-type-mapping",
        mutate("  R_CS: {}", "  R_CS: [0, 0]"),
        "wrong-type",
        6,
        "regions.R_CS",
        ("must be a mapping",),
    ),
    (
        "wrong-type-bool",
        BASE + "options: {exclusive_behaviors: 'yes'}\n",
        "wrong-type",
        20,
        "options.exclusive_behaviors",
        ("true or false",),
    ),
    (
        "wrong-type-yaml-boolean-name",
        mutate("hub: R_o", "hub: on"),
        "wrong-type",
        3,
        "hub",
        ("the boolean true", 'quote it: hub: "on"'),
    ),
    (
        "null-health",
        mutate("    health: [Fuel]", "    health:"),
        "wrong-type",
        17,
        "plays.Search.health",
        ("health: []",),
    ),
    (
        "duplicate-key",
        mutate("  R_CS: {}", "  R_o: {polygon: [[0, 0], [1, 0], [0, 1]]}"),
        "duplicate-key",
        6,
        "regions.R_o",
        ("first at line 5",),
    ),
    (
        "duplicate-name",
        mutate("  Refuel: {task: LoiterTask}", "  R_CS: {task: LoiterTask}"),
        "duplicate-name",
        9,
        "behaviors.R_CS",
        ("as a region at line 6", "one namespace"),
    ),
    (
        "duplicate-name-command",
        mutate("  Search:", "  Fuel:"),
        "duplicate-name",
        14,
        "plays.Fuel",
        ("health sensor",),
    ),
    (
        "reserved-name",
        mutate("  R_CS: {}", "  region: {}"),
        "reserved-name",
        6,
        "regions.region",
        ("reserved word",),
    ),
    (
        "reserved-name-keyword",
        mutate("  Target: {kind: mission}", "  GF: {kind: mission}"),
        "reserved-name",
        11,
        "sensors.GF",
        (),
    ),
    (
        "invalid-name",
        mutate("  R_CS: {}", "  R-CS: {}"),
        "invalid-name",
        6,
        "regions.R-CS",
        ("[A-Za-z_][A-Za-z0-9_]*", "'R_CS'"),
    ),
    ("no-vehicles", mutate("vehicles: [uav-1]", "vehicles: []"), "no-vehicles", 2, "vehicles", ()),
    (
        "duplicate-vehicle",
        mutate("vehicles: [uav-1]", "vehicles: [uav-1, uav-1]"),
        "duplicate-vehicle",
        2,
        "vehicles[1]",
        (),
    ),
    (
        "no-plays",
        mutate(
            "plays:\n  Search:\n    behavior_1: SearchArea\n    region_1: R_CS\n"
            "    health: [Fuel]\n",
            "plays: {}\n\n\n\n\n",
        ),
        "no-plays",
        13,
        "plays",
        (),
    ),
    (
        "unknown-region",
        mutate("    region_1: R_CS", "    region_1: R_C"),
        "unknown-region",
        16,
        "plays.Search.region_1",
        ("unknown region 'R_C'; did you mean 'R_CS'? Regions are: R_o, R_CS",),
    ),
    (
        "unknown-region-is-a-behavior",
        mutate("    region_1: R_CS", "    region_1: Refuel"),
        "unknown-region",
        16,
        "plays.Search.region_1",
        ("'Refuel' is a behavior, not a region",),
    ),
    (
        "unknown-start",
        mutate("hub: R_o", "hub: R_o\nstart: R_X").replace("R_o: {}\n  R_CS", "R_o: {}\n  R_CS"),
        "unknown-region",
        4,
        "start",
        (),
    ),
    (
        "unknown-contingency-region",
        mutate("region: R_CS}", "region: RCS}"),
        "unknown-region",
        19,
        "contingencies[0].region",
        ("did you mean 'R_CS'?",),
    ),
    (
        "unknown-behavior",
        mutate("    behavior_1: SearchArea", "    behavior_1: SearchAre"),
        "unknown-behavior",
        15,
        "plays.Search.behavior_1",
        ("did you mean 'SearchArea'?",),
    ),
    (
        "unknown-behavior-shorthand",
        mutate("  Fuel: {kind: health}", "  Fuel: {kind: health, restored_by: Refill}"),
        "unknown-behavior",
        12,
        "sensors.Fuel.restored_by",
        (),
    ),
    (
        "unknown-sensor",
        mutate("    health: [Fuel]", "    health: [Fuell]"),
        "unknown-sensor",
        17,
        "plays.Search.health[0]",
        ("did you mean 'Fuel'?",),
    ),
    (
        "wrong-sensor-kind-health",
        mutate("    health: [Fuel]", "    health: [Fuel, Target]"),
        "wrong-sensor-kind",
        17,
        "plays.Search.health[1]",
        ("'Target' is a mission sensor",),
    ),
    (
        "wrong-sensor-kind-mission",
        mutate("    region_1: R_CS", "    mission_sensor: Fuel"),
        "wrong-sensor-kind",
        16,
        "plays.Search.mission_sensor",
        ("'Fuel' is a health sensor",),
    ),
    (
        "wrong-sensor-kind-contingency",
        mutate("{health_false: [Fuel]", "{health_false: [Target]"),
        "wrong-sensor-kind",
        19,
        "contingencies[0].health_false[0]",
        (),
    ),
    (
        "missing-behavior-2",
        mutate("    region_1: R_CS", "    mission_sensor: Target"),
        "missing-behavior-2",
        16,
        "plays.Search.mission_sensor",
        ("behavior_2",),
    ),
    (
        "missing-mission-sensor",
        mutate("    region_1: R_CS", "    behavior_2: Refuel"),
        "missing-mission-sensor",
        16,
        "plays.Search.behavior_2",
        (),
    ),
    (
        "region-2-without-behavior-2",
        mutate("    region_1: R_CS", "    region_2: R_CS"),
        "region-2-without-behavior-2",
        16,
        "plays.Search.region_2",
        (),
    ),
    (
        "health-conflict",
        mutate("{health_false: [Fuel],", "{health_false: [Fuel], health_true: [Fuel],"),
        "health-conflict",
        19,
        "contingencies[0].health_true[0]",
        ("both health_false and health_true",),
    ),
    (
        "empty-contingency",
        mutate("{health_false: [Fuel],", "{health_false: [],"),
        "empty-contingency",
        19,
        "contingencies[0]",
        (),
    ),
    (
        "duplicate-priority",
        mutate(
            "region: R_CS}\n",
            "region: R_CS, priority: 1}\n"
            "  - {health_false: [Fuel], behavior: SearchArea, region: R_o, priority: 1}\n",
        ),
        "duplicate-priority",
        20,
        "contingencies[1].priority",
        ("same priority 1 as contingency 1 (line 19)", "different regions (R_CS and R_o)"),
    ),
    (
        "priority-not-an-integer",
        mutate("region: R_CS}", "region: R_CS, priority: high}"),
        "wrong-type",
        19,
        "contingencies[0].priority",
        ("must be an integer, not the string 'high'", "priority: 1"),
    ),
    (
        "asymmetric-adjacency",
        mutate("hub: R_o", "adjacency: {R_o: [R_CS], R_CS: []}"),
        "asymmetric-adjacency",
        3,
        "adjacency.R_o[0]",
        ("add R_o to R_CS's neighbours",),
    ),
    (
        "unknown-neighbour",
        mutate("hub: R_o", "adjacency: {R_o: [R_CS, R_X], R_CS: [R_o]}"),
        "unknown-region",
        3,
        "adjacency.R_o[1]",
        (),
    ),
    (
        "invalid-value-adjacency",
        mutate("hub: R_o", "adjacency: stars"),
        "invalid-value",
        3,
        "adjacency",
        ("did you mean 'star'?",),
    ),
    (
        "invalid-value-option",
        BASE + "options:\n  contingency: paperr\n",
        "invalid-value",
        21,
        "options.contingency",
        ("did you mean 'paper'?",),
    ),
    (
        "invalid-tolerance",
        BASE + "options: {adjacency_tolerance: -1}\n",
        "invalid-value",
        20,
        "options.adjacency_tolerance",
        (),
    ),
    (
        "yaml-1.1-exponent",
        BASE + "options: {adjacency_tolerance: 1e-3}\n",
        "wrong-type",
        20,
        "options.adjacency_tolerance",
        ("1.0e-3",),
    ),
    (
        "no-regions",
        mutate("  R_o: {}\n  R_CS: {}", "  {}\n").replace("regions:\n  {}", "regions: {}\n"),
        "no-regions",
        4,
        "regions",
        (),
    ),
    (
        "invalid-polygon-bowtie",
        mutate("  R_CS: {}", "  R_CS: {polygon: [[0, 0], [1, 1], [0, 1], [1, 0]]}"),
        "invalid-polygon",
        6,
        "regions.R_CS.polygon",
        ("not a simple polygon",),
    ),
    (
        "invalid-polygon-two-points",
        mutate("  R_CS: {}", "  R_CS: {polygon: [[0, 0], [1, 1]]}"),
        "invalid-polygon",
        6,
        "regions.R_CS.polygon",
        ("at least 3",),
    ),
    (
        "invalid-polygon-point",
        mutate("  R_CS: {}", "  R_CS: {polygon: [[0, 0], [1, 1], [0, x]]}"),
        "invalid-polygon",
        6,
        "regions.R_CS.polygon[2]",
        ("[x, y]",),
    ),
    (
        "missing-polygon",
        mutate("hub: R_o", "adjacency: geometry"),
        "missing-polygon",
        6,
        "regions.R_CS",
        ("geometry",),
    ),
    (
        "yaml-tag",
        mutate("    region_1: R_CS", "    mission_sensor: !Target"),
        "yaml-tag",
        16,
        "plays.Search.mission_sensor",
        ('quote it: "!Target"',),
    ),
    (
        "yaml-merge-key",
        mutate("  R_CS: {}", "  R_CS: {<<: {description: x}}"),
        "yaml-merge-key",
        6,
        "regions.R_CS",
        (),
    ),
    (
        "yaml-recursive-alias",
        mutate("  R_CS: {}", "  R_CS: &a {description: *a}"),
        "yaml-recursive-alias",
        6,
        "regions.R_CS.description",
        (),
    ),
    (
        "formula-syntax",
        BASE + 'assumptions: ["G (Fuel -> )"]\n',
        "formula-syntax",
        20,
        "assumptions[0]",
        ("20:27", "does not parse"),
    ),
    (
        "formula-unknown-name",
        BASE + 'guarantees: ["G F Fule"]\n',
        "formula-unknown-name",
        20,
        "guarantees[0]",
        ("20:19", "did you mean 'Fuel'?"),
    ),
    (
        "formula-not-gr1-response",
        BASE + "guarantees: ['G (Target -> F Refuel)']\n",
        "formula-not-gr1",
        20,
        "guarantees[0]",
        ("response",),
    ),
    (
        "formula-not-gr1-persistence",
        BASE + "guarantees: [F G Refuel]\n",
        "formula-not-gr1",
        20,
        "guarantees[0]",
        ("F G",),
    ),
    (
        "formula-not-gr1-next-in-liveness",
        BASE + "guarantees: [G F X Refuel]\n",
        "formula-not-gr1",
        20,
        "guarantees[0]",
        ("X inside G F",),
    ),
    (
        "formula-env-uses-system",
        BASE + 'assumptions: ["G (Fuel -> X R_CS)"]\n',
        "formula-env-uses-system",
        20,
        "assumptions[0]",
        ("20:29", "X R_CS", "region"),
    ),
    (
        "formula-env-init-uses-system",
        BASE + "assumptions: [Fuel & Refuel]\n",
        "formula-env-uses-system",
        20,
        "assumptions[0]",
        ("initial condition", "behavior"),
    ),
    (
        "formula-comparison",
        BASE + "guarantees: ['G (Fuel = 1)']\n",
        "formula-comparison",
        20,
        "guarantees[0]",
        (),
    ),
    (
        "formula-not-a-string",
        BASE + "guarantees: [[G F Fuel]]\n",
        "wrong-type",
        20,
        "guarantees[0]",
        (),
    ),
]


@pytest.mark.parametrize(
    ("text", "code", "line", "field", "contains"),
    [c[1:] for c in CASES],
    ids=[c[0] for c in CASES],
)
def test_bad_playbook(
    text: str, code: str, line: int, field: str, contains: tuple[str, ...]
) -> None:
    expect(text, code, line, field, contains=contains)


def test_every_error_code_is_exercised() -> None:
    """Each error class (except the file-level ones, tested below) has a case."""
    covered = {c[2] for c in CASES} | {"file-not-found", "file-unreadable"}
    covered |= {"overlapping-regions"}  # tests/playbooks/bad/overlap.yaml
    covered |= {"file-too-large", "limit-exceeded"}  # tests/test_limits.py
    assert set(ERRORS) <= covered, set(ERRORS) - covered


# --- bad fixture files (tests/playbooks/bad/*.yaml, with "# expect:" headers) -------


def _expectations(path: Path) -> list[tuple[str, int, str]]:
    out = []
    for line in path.read_text(encoding="utf-8").splitlines():
        m = re.match(r"# expect: (\S+) line (\d+) \[(.*)\]", line)
        if m:
            out.append((m.group(1), int(m.group(2)), m.group(3)))
    return out


BAD_FILES = sorted((PLAYBOOKS / "bad").glob("*.yaml"))


@pytest.mark.parametrize("path", BAD_FILES, ids=[p.stem for p in BAD_FILES])
def test_bad_fixture_file(path: Path) -> None:
    expectations = _expectations(path)
    assert expectations, f"{path} has no '# expect:' line"
    with pytest.raises(InputError) as info:
        load_playbook(path)
    found = {(d.code, d.location.line, d.location.field) for d in info.value.diagnostics}
    for d in info.value.diagnostics:
        assert d.location.file == str(path)
    for code, line, field in expectations:
        assert (code, line, field) in found, info.value.render()
    rendered = info.value.render()
    for _, line, field in expectations:
        assert f"{path}:{line}:" in rendered
        assert not field or f"[{field}]" in rendered


def test_all_errors_of_a_file_are_reported_at_once() -> None:
    path = PLAYBOOKS / "bad" / "many-errors.yaml"
    with pytest.raises(InputError) as info:
        load_playbook(path)
    diags = info.value.diagnostics
    codes = {d.code for d in diags}
    assert len(diags) == len(_expectations(path))
    assert len(codes) >= 12
    lines = [d.location.line for d in diags]
    assert lines == sorted(lines), "diagnostics are sorted by position"
    # the exception's message is the rendered list, one entry per diagnostic
    assert str(info.value).count(": error [") == len(diags)


# --- files ----------------------------------------------------------------------------


def test_file_not_found(tmp_path: Path) -> None:
    missing = tmp_path / "nope.yaml"
    with pytest.raises(InputError) as info:
        load_playbook(missing)
    (d,) = info.value.diagnostics
    assert d.code == "file-not-found" and str(missing) in d.render()


def test_file_unreadable_directory(tmp_path: Path) -> None:
    with pytest.raises(InputError) as info:
        load_playbook(tmp_path)
    assert [d.code for d in info.value.diagnostics] == ["file-unreadable"]


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="needs file permissions")
def test_file_unreadable_permissions(tmp_path: Path) -> None:
    path = tmp_path / "locked.yaml"
    path.write_text(BASE, encoding="utf-8")
    path.chmod(0)
    try:
        with pytest.raises(InputError) as info:
            load_playbook(path)
    finally:
        path.chmod(0o600)
    assert [d.code for d in info.value.diagnostics] == ["file-unreadable"]


def test_file_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "latin1.yaml"
    path.write_bytes(BASE.encode("utf-8") + b"# caf\xe9\n")
    with pytest.raises(InputError) as info:
        load_playbook(path)
    (d,) = info.value.diagnostics
    assert d.code == "file-unreadable" and d.location.line == 20


def test_utf8_bom_and_crlf(tmp_path: Path) -> None:
    path = tmp_path / "windows.yaml"
    text = mutate("    region_1: R_CS", "    region_1: R_C")
    path.write_bytes(b"\xef\xbb\xbf" + text.replace("\n", "\r\n").encode("utf-8"))
    with pytest.raises(InputError) as info:
        load_playbook(path)
    (d,) = info.value.diagnostics
    assert (d.code, d.location.line, d.location.column) == ("unknown-region", 16, 15)


def test_yaml_syntax_error_position() -> None:
    d = expect(mutate("  R_CS: {}", "  R_CS: {description: [x}"), "yaml-syntax", 6, "")
    assert d.location.column > 0


def test_multiple_documents_are_a_syntax_error() -> None:
    expect(BASE + "---\nplaybook: other\n", "yaml-syntax", 20, "", contains=("'---'",))


def test_tab_indentation() -> None:
    d = expect(mutate("    health: [Fuel]", "\thealth: [Fuel]"), "yaml-syntax", 17, "")
    assert "tab" in d.fix.lower()


# --- formula positions ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("item", "line", "column"),
    [
        ("- G (Fuel -> )", 21, 16),  # plain: the node's mark + offset
        ('- "G (Fuel -> )"', 21, 17),  # double-quoted: + 1 for the quote
        ("- 'G (Fuel -> )'", 21, 17),  # single-quoted
        ("- 'G (Fuel'' -> )'", 21, 19),  # '' is one character (a prime) in the value
        ('- "\\tG (Fuel -> )"', 21, 19),  # an escape is two characters in the file
        ("- |\n    G (Fuel\n       -> )", 23, 11),  # block literal: later lines
        ("- >\n    G (Fuel\n    -> )", 23, 8),  # folded
        ("- G (Fuel\n    -> )", 22, 8),  # plain over two lines
    ],
    ids=["plain", "double", "single", "single-escaped", "escape", "literal", "folded", "multi"],
)
def test_formula_syntax_error_position(item: str, line: int, column: int) -> None:
    text = BASE + "guarantees:\n  " + item + "\n"
    d = expect(text, "formula-syntax", line, "guarantees[0]")
    assert d.location.column == column, d.render()


def test_unknown_name_position_in_quoted_formula() -> None:
    text = BASE + 'guarantees:\n  - "G ((Fuel & Target) -> X Refule)"\n'
    d = expect(text, "formula-unknown-name", 21, "guarantees[0]", contains=("'Refuel'",))
    assert d.location.column == len('  - "G ((Fuel & Target) -> X ') + 1


def test_good_formulas_are_parsed_and_classified() -> None:
    text = BASE + (
        "assumptions:\n"
        "  - '!Target'\n"  # init over environment
        "  - G ((Target & !Refuel) -> X Target)\n"  # current value of a behavior is fine
        "  - GF (Refuel -> Fuel)\n"
        "  - G F Fuel & G (Search -> X Search)\n"
        "guarantees:\n"
        "  - G (X R_CS -> Fuel)\n"
        "  - R_o & !Refuel\n"
        "  - G (Refuel -> R_CS) & GF R_o\n"
    )
    pb = parse_playbook(text)
    assert pb.assumptions[0].text == "!Target"
    assert len(pb.assumptions) == 4 and len(pb.guarantees) == 3
    assert pb.guarantees[0].where("").line == 26
    assert not [w for w in pb.warnings if w.code == "unused-sensor"]  # Target is used


def test_gr1_split_agrees_with_the_spec_compiler() -> None:
    from playcall.ltl.parser import parse
    from playcall.playbook.formulas import split_parts
    from playcall.spec.compiler import split_user_formula

    for text in ["a & G (b -> X c) & G F d", "G (a & F b)", "GF a", "G (a -> X b)", "a"]:
        formula = parse(text)
        parts, problems = split_parts(formula)
        assert not problems
        assert parts == split_user_formula(formula)


# --- geometry ------------------------------------------------------------------------


def test_geometry_adjacency() -> None:
    pb = load_playbook(PLAYBOOKS / "geometry.yaml")
    adj = dict(pb.adjacency)
    assert adj["A"] == ("O", "B", "C", "S")  # shares edges with B, C and (T-junction) S
    assert "D" not in adj["A"]  # a corner-only touch is not adjacency
    assert "C" not in adj["B"]
    assert adj["S"] == ("O", "A", "B")
    assert adj["E"] == ("O", "N")  # N lies 1e-9 above E: within the default tolerance
    assert "O" in adj["D"]  # the hub without polygon surrounds the grid
    assert adj["Inner"] == ("RingU", "Cap")  # enclosed: not adjacent to the hub
    for region, near in pb.adjacency:
        for other in near:
            assert region in dict(pb.adjacency)[other], "adjacency is symmetric"
    assert pb.warnings == ()


def test_geometry_tolerance_option() -> None:
    text = (PLAYBOOKS / "geometry.yaml").read_text(encoding="utf-8")
    pb = parse_playbook(text + "options: {adjacency_tolerance: 1.0e-12}\n")
    assert "N" not in dict(pb.adjacency)["E"]
    assert pb.options.adjacency_tolerance == 1e-12


def test_geometry_hub_polygon_surrounds_the_others() -> None:
    text = mutate(
        "  R_o: {}\n  R_CS: {}",
        "  R_o: {polygon: [[0, 0], [10, 0], [10, 10], [0, 10]]}\n"
        "  R_CS: {polygon: [[1, 1], [2, 1], [2, 2], [1, 2]]}",
    )
    pb = parse_playbook(mutate("hub: R_o", "hub: R_o\nadjacency: geometry", text))
    assert dict(pb.adjacency) == {"R_o": ("R_CS",), "R_CS": ("R_o",)}


# --- options -------------------------------------------------------------------------


def test_options() -> None:
    text = BASE + (
        "options:\n"
        "  contingency: paper\n"
        "  exclusive_behaviors: true\n"
        "  idle_behavior: Loiter\n"
        "  merge_behaviors: false\n"
        "guarantees: [G F Loiter]\n"
    )
    pb = parse_playbook(text)
    opts = pb.options
    assert pb.where("options.idle_behavior").line == 23
    assert (opts.contingency, opts.exclusive_behaviors, opts.idle_behavior) == (
        "paper",
        True,
        "Loiter",
    )
    assert opts.merge_behaviors is False


def test_idle_behavior_needs_exclusive_behaviors_in_formulas() -> None:
    expect(
        BASE + "guarantees: [G F Idle]\n",
        "formula-unknown-name",
        20,
        "guarantees[0]",
        contains=("exclusive_behaviors",),
    )


def test_idle_behavior_must_not_be_declared() -> None:
    text = BASE + "options: {exclusive_behaviors: true, idle_behavior: Refuel}\n"
    expect(text, "duplicate-name", 20, "options.idle_behavior", contains=("implicit",))


def test_default_idle_behavior_clash() -> None:
    text = mutate("  R_CS: {}", "  Idle: {}").replace("R_CS", "Idle")
    text += "options: {exclusive_behaviors: true}\n"
    expect(text, "duplicate-name", 20, "options.idle_behavior", contains=("region",))


# --- warnings ------------------------------------------------------------------------


def _codes(pb: Playbook) -> list[str]:
    for w in pb.warnings:
        assert w.code in WARNINGS
        assert ": warning [" in render_warning(w)
    return [w.code for w in pb.warnings]


def test_warnings() -> None:
    text = mutate("hub: R_o", "adjacency: {R_o: [], R_CS: []}")  # R_CS unreachable
    text = mutate("  Refuel: {task: LoiterTask}", "  Refuel: {task: LoiterTask}\n  Spare: Loiter")
    text = mutate("hub: R_o", "adjacency: {R_o: [], R_CS: []}", text)
    text = mutate("    health: [Fuel]", "    health: [Fuel, Fuel]", text)
    pb = parse_playbook(text)
    assert sorted(_codes(pb)) == sorted(
        [
            "unreachable-region",
            "unused-behavior",
            "unknown-task-type",
            "duplicate-entry",
            "unused-sensor",
        ]
    )
    unknown = next(w for w in pb.warnings if w.code == "unknown-task-type")
    assert "did you mean 'LoiterTask'?" in unknown.message
    assert pb.play("Search").health == ("Fuel",)


def test_overlapping_drawing_polygons_warn_in_star_mode() -> None:
    text = mutate(
        "  R_o: {}\n  R_CS: {}",
        "  R_o: {}\n  R_CS: {polygon: [[0, 0], [2, 0], [2, 2], [0, 2]]}\n"
        "  R_BC: {polygon: [[1, 1], [3, 1], [3, 3], [1, 3]]}",
    )
    pb = parse_playbook(text)
    assert "overlapping-polygons" in _codes(pb)


def test_unused_option_warning() -> None:
    pb = parse_playbook(BASE + "options: {adjacency_tolerance: 0.5, idle_behavior: Wait}\n")
    assert _codes(pb).count("unused-option") == 2


def test_shorthands_for_behaviors_and_sensors() -> None:
    text = mutate("  SearchArea: {task: AreaSearchTask}", "  SearchArea: AreaSearchTask")
    text = mutate("  Fuel: {kind: health}", "  Fuel: health", text)
    pb = parse_playbook(text)
    assert pb.behavior("SearchArea").task == "AreaSearchTask"
    assert pb.sensor("Fuel").kind == "health"


def test_negated_mission_sensor_and_null_optionals() -> None:
    text = mutate(
        "    region_1: R_CS",
        '    mission_sensor: "!Target"\n    behavior_2: Refuel\n    region_2: ~',
    )
    play = parse_playbook(text).play("Search")
    assert play.mission_sensor == SensorLiteral("Target", positive=False)
    assert str(play.mission_sensor) == "!Target"
    assert play.region_2 is None and play.region_1 is None


def test_integer_vehicle_ids() -> None:
    pb = parse_playbook(mutate("vehicles: [uav-1]", "vehicles: [400, 500]"))
    assert pb.vehicles == ("400", "500")


def test_explicit_adjacency_and_start() -> None:
    text = mutate("hub: R_o", "adjacency: {R_o: [R_CS, R_o], R_CS: [R_o]}\nstart: R_CS")
    pb = parse_playbook(text)
    assert pb.adjacency_mode == "explicit"
    assert pb.hub == "R_o"  # the first region
    assert pb.start == "R_CS"
    assert pb.adjacency == (("R_o", ("R_CS",)), ("R_CS", ("R_o",)))  # self-loop implicit


# --- the docs ------------------------------------------------------------------------

DOCS = HERE.parent / "docs" / "playbook.md"


def test_docs_example_loads() -> None:
    text = DOCS.read_text(encoding="utf-8")
    blocks = re.findall(r"```yaml\n(.*?)```", text, re.S)
    example = next(b for b in blocks if "\nplaybook: isr-demo\n" in "\n" + b)
    pb = parse_playbook(example, "docs/playbook.md")
    assert pb.warnings == ()
    assert pb.adjacency == load_playbook(ISR).adjacency


def test_docs_list_every_code() -> None:
    text = DOCS.read_text(encoding="utf-8")
    errors_part, warnings_part = text.split("### Warning codes")
    errors_part = errors_part.split("### Error codes")[1]
    documented_errors = set(re.findall(r"^\| `([a-z0-9-]+)` \|", errors_part, re.M))
    documented_warnings = set(re.findall(r"^\| `([a-z0-9-]+)` \|", warnings_part, re.M))
    assert documented_errors == set(ERRORS)
    assert documented_warnings == set(WARNINGS)
