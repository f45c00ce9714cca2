"""Read a Playbook YAML file and validate it like a compiler.

``parse_playbook`` composes the YAML into PyYAML nodes (so every value keeps its line and
column), converts them itself (reporting duplicate keys, which PyYAML's constructor
silently overwrites), and checks the whole file: shape and types, names, every
reference, the regions map, the user formulas and the options. It reports *all*
problems of the file at once in one :class:`~playcall.errors.InputError`; each
:class:`~playcall.errors.Diagnostic` has a stable ``code`` (see
:mod:`playcall.playbook.codes`), the position of the offending value, its field path
(``plays.TrackTargetBC.region_1``) and a concrete fix.

The language reference is docs/playbook.md.
"""

from __future__ import annotations

import math
import re
from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import ModuleType
from typing import Literal

from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from playcall.errors import Diagnostic, InputError, SourceLocation
from playcall.limits import CODE as LIMIT_CODE
from playcall.limits import LIMITS_DOC, MAX_POLYGON_VERTICES, MAX_REGIONS
from playcall.ltl.ast import names
from playcall.playbook.formulas import Vocabulary, check_formula
from playcall.playbook.model import (
    MAX_CONFIRM,
    AdjacencyMode,
    Behavior,
    Contingency,
    ContingencySemantics,
    Options,
    Play,
    Playbook,
    Point,
    Region,
    Sensor,
    SensorKind,
    SensorLiteral,
    UserFormula,
    confirm_counter,
    conflicting_demands,
    hold_counter,
    may_fire_together,
)
from playcall.playbook.vehicle import read_vehicle_model
from playcall.playbook.yamlsrc import (
    FLOAT_TAG,
    INT_TAG,
    MERGE_TAG,
    NULL_TAG,
    STANDARD_TAG_PREFIX,
    STR_TAG,
    Entry,
    Expected,
    NodeReader,
    compose,
    describe,
    is_custom_tag,
    is_null,
    join_path,
    node_location,
    read_source,
    scalar_text,
    scalar_value,
    suggest,
)

IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
RESERVED: tuple[str, ...] = (
    "region",
    "behavior",
    "true",
    "false",
    "TRUE",
    "FALSE",
    "G",
    "F",
    "X",
    "GF",
    "one",
)
"""Words that cannot name a region, behavior, sensor or command: the keywords of the
formula language and the names of the specification's enumeration variables."""

TOP_KEYS: tuple[str, ...] = (
    "playbook",
    "description",
    "vehicles",
    "hub",
    "regions",
    "adjacency",
    "start",
    "behaviors",
    "sensors",
    "plays",
    "contingencies",
    "assumptions",
    "guarantees",
    "options",
    "vehicle",
)
REQUIRED_TOP_KEYS: tuple[str, ...] = ("playbook", "vehicles", "regions", "behaviors", "plays")
REGION_KEYS: tuple[str, ...] = ("polygon", "description")
BEHAVIOR_KEYS: tuple[str, ...] = ("task", "parameters", "description")
SENSOR_KEYS: tuple[str, ...] = ("kind", "description", "holds_until", "restored_by", "hold")
PLAY_KEYS: tuple[str, ...] = (
    "behavior_1",
    "region_1",
    "mission_sensor",
    "behavior_2",
    "region_2",
    "health",
    "description",
    "confirm",
)
CONTINGENCY_KEYS: tuple[str, ...] = (
    "health_false",
    "health_true",
    "behavior",
    "region",
    "name",
    "priority",
)
OPTION_KEYS: tuple[str, ...] = (
    "contingency",
    "exclusive_behaviors",
    "idle_behavior",
    "merge_behaviors",
    "adjacency_tolerance",
)
ADJACENCY_MODES: tuple[str, ...] = ("star", "geometry")
CONTINGENCY_SEMANTICS: tuple[str, ...] = ("triggered", "paper")
SENSOR_KINDS: tuple[str, ...] = ("mission", "health")

KNOWN_TASK_TYPES: tuple[str, ...] = (
    # CMASI (afrl.cmasi)
    "AreaSearchTask",
    "LineSearchTask",
    "PointSearchTask",
    "LoiterTask",
    "MustFlyTask",
    # IMPACT (afrl.impact)
    "AngledAreaSearchTask",
    "ImpactLineSearchTask",
    "ImpactPointSearchTask",
    "PatternSearchTask",
    "WatchTask",
    "MultiVehicleWatchTask",
    "EscortTask",
    "CordonTask",
    "BlockadeTask",
)
"""Task types for which no ``unknown-task-type`` warning is given."""

_ALLOWED_STANDARD_TAGS = frozenset(
    STANDARD_TAG_PREFIX + t
    for t in ("str", "int", "float", "bool", "null", "seq", "map", "merge", "timestamp")
)
_TIMESTAMP_TAG = STANDARD_TAG_PREFIX + "timestamp"
_NEGATIONS = ("!", "¬", "~")
_PARAMETER_BUDGET = 10_000


def _geometry() -> ModuleType:
    """:mod:`playcall.playbook.geometry`, imported on first use: it loads shapely (and
    numpy), about 100 ms that a playbook without polygons does not need."""
    from playcall.playbook import geometry

    return geometry


def _plural(kind: str) -> str:
    return {"play command": "play commands"}.get(kind, kind + "s")


def _yaml_float(text: str) -> str | None:
    """``1e-3`` spelled so that YAML 1.1 reads it as a float (``1.0e-3``), or None."""
    m = re.fullmatch(r"([-+]?[0-9]+)(?:\.([0-9]*))?[eE]([-+]?)([0-9]+)", text.strip())
    if m is None:
        return None
    return f"{m[1]}.{m[2] or '0'}e{m[3] or '+'}{m[4]}"


def _stop(message: str) -> str:
    return " " if message.endswith(("?", ")")) else ". "


_PREFIXES = {"region": "R_", "behavior": "B_", "sensor": "S_", "command": "C_"}


def _prefixed(name: str, kind: str) -> str:
    """A renaming suggestion in the paper's notation: R_x, B_x, S_x, C_x."""
    prefix = _PREFIXES.get(kind.split()[-1], "")
    return prefix + name if prefix and not name.startswith(prefix) else name + "_2"


def _identifier_like(name: str) -> str:
    fixed = re.sub(r"[^A-Za-z0-9_]", "_", name)
    if not fixed or not re.match(r"[A-Za-z_]", fixed):
        fixed = "_" + fixed
    return fixed


@dataclass(slots=True)
class _SensorDraft:
    name: str
    kind: SensorKind | None
    description: str
    holds_until: Node | None
    restored_by: Node | None
    locations: list[tuple[str, SourceLocation]] = field(default_factory=list)
    hold: Node | None = None


@dataclass(frozen=True, slots=True)
class _Declaration:
    name: str
    kind: str  # "region", "behavior", "mission sensor", "health sensor", "play command", ...
    location: SourceLocation


class _Loader(NodeReader):
    def __init__(self, text: str, source: str) -> None:
        super().__init__(source)
        self.text = text
        self.warnings: list[Diagnostic] = []
        self.declarations: list[_Declaration] = []
        self.regions: dict[str, Region] = {}
        self.region_polygon_nodes: dict[str, Node] = {}
        self.bad_polygons: set[str] = set()
        self.behaviors: dict[str, Behavior] = {}
        self.sensors: dict[str, _SensorDraft] = {}
        self.play_entries: dict[str, Entry] = {}
        self.used_behaviors: set[str] = set()
        self.used_sensors: set[str] = set()
        self.options = Options()
        self.option_locations: dict[str, SourceLocation] = {}
        # explicit adjacency: the mapping, its keys and every listed pair's entry
        self.adjacency_entries: (
            tuple[Node, dict[str, Node], dict[tuple[str, str], tuple[Node, str]]] | None
        ) = None

    # --- examples in fixes ---------------------------------------------------------------
    # A fix's example uses the playbook's own names when it has declared some of the kind
    # (so far: the sections are read in order), else a neutral placeholder such as
    # <region>; never the names of another playbook.

    def names_of(self, kind: str) -> list[str]:
        if kind == "region":
            return list(self.regions)
        if kind == "behavior":
            return list(self.behaviors)
        if kind in ("health-sensor", "mission-sensor"):
            want = kind.split("-")[0]
            return [n for n, d in self.sensors.items() if d.kind == want]
        if kind == "play":
            return list(self.play_entries)
        return []

    def example(self, kind: str, count: int = 1, *, skip: str = "") -> str:
        """Up to ``count`` declared names of ``kind`` (region, behavior, health-sensor,
        mission-sensor, play), comma-separated; ``<kind>`` (``<health sensor>``) if there
        is none."""
        names = [n for n in self.names_of(kind) if n != skip][:count]
        return ", ".join(names) if names else f"<{kind.replace('-', ' ')}>"

    def example_play(self) -> str:
        """A play body for a fix: ``{behavior_1: B, health: [H]}`` in the playbook's names."""
        health = self.names_of("health-sensor")
        return (
            f"{{behavior_1: {self.example('behavior')}, health: "
            f"[{', '.join(health[:1]) if health else ''}]}}"
        )

    def example_contingency(self) -> str:
        return (
            f"{{health_false: [{self.example('health-sensor')}], behavior: "
            f"{self.example('behavior')}, region: {self.example('region')}}}"
        )

    def example_adjacency(self) -> str:
        regions = self.names_of("region")
        a, b = (regions[0], regions[1]) if len(regions) > 1 else ("<region>", "<other region>")
        return f"{{{a}: [{b}], {b}: [{a}]}}"

    # --- reporting ---------------------------------------------------------------------

    def loc(self, node: Node, path: str) -> SourceLocation:
        return node_location(node, self.source, path)

    def warn(
        self, where: Node | SourceLocation, path: str, code: str, message: str, fix: str = ""
    ) -> None:
        self.warnings.append(
            Diagnostic(self.location(where, path), message, fix, code, severity="warning")
        )

    def wrong_type(
        self, node: Node, path: str, what: str, expected: Expected, example: str
    ) -> None:
        article = {
            "mapping": "a mapping",
            "list": "a list",
            "string": "a string",
            "boolean": "true or false",
            "number": "a number",
            "name": "a name",
        }[expected]
        message = f"{what} must be {article}, not {describe(node)}"
        leaf = path.rsplit(".", 1)[-1]
        if expected in ("string", "name") and isinstance(node, ScalarNode):
            if is_null(node):
                fix = f"write a value: {leaf}: {example}"
            else:
                message += " (YAML reads yes/no/on/off/true/false as booleans and 1.5 as a number)"
                fix = f'quote it: {leaf}: "{node.value}"'
        elif expected == "list" and isinstance(node, ScalarNode) and not is_null(node):
            fix = f"write it as a list: {leaf}: [{node.value}]"
        elif expected == "boolean" and isinstance(node, ScalarNode) and node.tag == STR_TAG:
            fix = f"write true or false without quotes: {leaf}: {example}"
        else:
            fix = f"for example {leaf}: {example}"
        self.error(node, path, "wrong-type", message, fix)

    # --- YAML nodes --------------------------------------------------------------------

    def scan(self, root: Node) -> bool:
        """Report unsupported tags; return False if the node graph has a cycle."""
        stack: list[tuple[Node, str, bool]] = [(root, "", False)]
        on_path: set[int] = set()
        done: set[int] = set()
        while stack:
            node, path, leaving = stack.pop()
            if leaving:
                on_path.discard(id(node))
                done.add(id(node))
                continue
            if id(node) in done:
                continue
            on_path.add(id(node))
            stack.append((node, path, True))
            tag = node.tag or ""
            if is_custom_tag(node):
                if isinstance(node, ScalarNode) and node.value == "":
                    self.error(
                        node,
                        path,
                        "yaml-tag",
                        f"YAML reads the unquoted '{tag}' as a tag, not as text (a leading '!' "
                        "starts a YAML tag)",
                        f'quote it: "{tag}"',
                    )
                else:
                    self.error(
                        node,
                        path,
                        "yaml-tag",
                        f"YAML tag '{tag}' is not supported in a playbook",
                        "remove the tag; if the value starts with '!', quote it",
                    )
            elif tag not in _ALLOWED_STANDARD_TAGS:
                self.error(
                    node,
                    path,
                    "yaml-tag",
                    f"YAML tag '!!{tag.removeprefix(STANDARD_TAG_PREFIX)}' is not supported "
                    "in a playbook",
                    "remove the tag: a playbook uses only strings, numbers, booleans, lists and "
                    "mappings",
                )
            children: list[tuple[Node, str]] = []
            if isinstance(node, SequenceNode):
                children = [(c, f"{path}[{i}]") for i, c in enumerate(node.value)]
            elif isinstance(node, MappingNode):
                for k, v in node.value:
                    key = scalar_text(k) if isinstance(k, ScalarNode) else "?"
                    children.append((k, path))
                    children.append((v, join_path(path, key)))
            for child, child_path in reversed(children):
                if id(child) in on_path:
                    self.error(
                        child,
                        child_path,
                        "yaml-recursive-alias",
                        "this alias refers to a node that contains it (a recursive structure)",
                        "replace the alias (*name) by a copy of the value it should stand for",
                    )
                    return False
                if id(child) not in done:
                    stack.append((child, child_path, False))
        return True

    def reject_key(self, key_node: Node, path: str, what: str) -> bool:
        if not isinstance(key_node, ScalarNode):
            self.error(
                key_node,
                path,
                "wrong-type",
                f"a key of {what} is {describe(key_node)}; keys must be names",
                "write the key as a plain name",
            )
            return True
        if key_node.tag == MERGE_TAG:
            self.error(
                key_node,
                path,
                "yaml-merge-key",
                "YAML merge keys (<<) are not supported in a playbook",
                "write the keys out (an alias *name can still stand for a whole value)",
            )
            return True
        return False

    def missing(self, owner: SourceLocation, path: str, what: str, key: str, example: str) -> None:
        self.error(
            owner,
            join_path(path, key),
            "missing-key",
            f"{what} has no '{key}'",
            f"add '{key}: {example.split('  (')[0]}'"
            + (f" ({example.split('  (', 1)[1]}" if "  (" in example else ""),
        )

    def string(
        self, node: Node, path: str, what: str, example: str, *, null_ok: bool = False
    ) -> str | None:
        if isinstance(node, ScalarNode):
            if node.tag in (STR_TAG, _TIMESTAMP_TAG) or is_custom_tag(node):
                return scalar_text(node)
            if null_ok and node.tag == NULL_TAG:
                return ""
        self.wrong_type(node, path, what, "string", example)
        return None

    def number(self, node: Node, path: str, what: str, example: str) -> float | None:
        if isinstance(node, ScalarNode) and node.tag in (INT_TAG, FLOAT_TAG):
            value = scalar_value(node)
            if isinstance(value, int | float) and not isinstance(value, bool):
                return float(value)
        if isinstance(node, ScalarNode) and node.tag == STR_TAG:
            spelled = _yaml_float(str(node.value))
            if spelled is not None:
                self.error(
                    node,
                    path,
                    "wrong-type",
                    f"{what} must be a number, not the string '{node.value}' (YAML 1.1 reads "
                    "exponent notation as a number only with a dot and a signed exponent)",
                    f"write {path.rsplit('.', 1)[-1]}: {spelled}",
                )
                return None
        self.wrong_type(node, path, what, "number", example)
        return None

    def choice(self, node: Node, path: str, what: str, choices: Sequence[str]) -> str | None:
        value = self.string(node, path, what, choices[0])
        if value is None:
            return None
        if value in choices:
            return value
        close = suggest(value, choices)
        message = f"{what} must be one of {', '.join(choices)}, not '{value}'"
        if close:
            message += f"; did you mean '{close}'?"
        leaf = path.rsplit(".", 1)[-1]
        self.error(node, path, "invalid-value", message, f"write {leaf}: {close or choices[0]}")
        return None

    # --- names -------------------------------------------------------------------------

    def declare(self, entry: Entry, path: str, kind: str) -> None:
        node, name = entry.key_node, entry.key
        self.check_name(node, path, name, kind)
        self.declarations.append(_Declaration(name, kind, self.loc(node, path)))

    def check_name(self, node: Node, path: str, name: str, kind: str) -> bool:
        if (
            isinstance(node, ScalarNode)
            and node.tag not in (STR_TAG, _TIMESTAMP_TAG)
            and not is_custom_tag(node)
        ):
            self.error(
                node,
                path,
                "invalid-name",
                f"the {kind} name '{name}' is read by YAML as {describe(node)}, not a name",
                f"quote it ('{name}') or choose another name",
            )
            return False
        if not IDENTIFIER.match(name):
            self.error(
                node,
                path,
                "invalid-name",
                f"'{name}' is not a valid {kind} name: names become propositions and must "
                "match [A-Za-z_][A-Za-z0-9_]*",
                f"rename it, e.g. '{_identifier_like(name)}'",
            )
            return False
        if name in RESERVED:
            self.error(
                node,
                path,
                "reserved-name",
                f"'{name}' is a reserved word and cannot name a {kind} (reserved: "
                f"{', '.join(RESERVED)})",
                f"rename it, e.g. '{_prefixed(name, kind)}'",
            )
            return False
        return True

    def kind_of(self, name: str) -> str | None:
        for decl in self.declarations:
            if decl.name == name:
                return decl.kind
        return None

    def check_namespace(self) -> None:
        by_name: dict[str, list[_Declaration]] = {}
        for decl in self.declarations:
            by_name.setdefault(decl.name, []).append(decl)
        for name, decls in by_name.items():
            if len(decls) < 2:
                continue
            ordered = sorted(decls, key=lambda d: (d.location.line, d.location.column))
            first = ordered[0]
            for later in ordered[1:]:
                if "idle behavior" in (first.kind, later.kind):
                    other = later if first.kind == "idle behavior" else first
                    idle = first if other is later else later
                    self.error(
                        idle.location,
                        idle.location.field,
                        "duplicate-name",
                        f"the idle behavior '{name}' (options.idle_behavior) is implicit with "
                        f"exclusive_behaviors, but '{name}' is also declared as a {other.kind} "
                        f"(line {other.location.line})",
                        "set options.idle_behavior to a fresh name"
                        if other.kind != "behavior"
                        else f"remove behaviors.{name} (the idle behavior needs no declaration), "
                        "or set options.idle_behavior to another name",
                    )
                    continue
                self.error(
                    later.location,
                    later.location.field,
                    "duplicate-name",
                    f"'{name}' is declared as a {later.kind} here and as a {first.kind} at line "
                    f"{first.location.line}; regions, behaviors, sensors and play commands "
                    "share one namespace because each becomes a proposition",
                    f"rename one of them, e.g. '{_prefixed(name, later.kind)}'",
                )

    # --- references --------------------------------------------------------------------

    def ref(
        self, node: Node, path: str, kind: Literal["region", "behavior"], what: str
    ) -> str | None:
        name = self.string(node, path, what, self.example(kind))
        if name is None:
            return None
        table: dict[str, object] = dict(self.regions) if kind == "region" else dict(self.behaviors)
        if name in table:
            if kind == "behavior":
                self.used_behaviors.add(name)
            return name
        self.unknown(node, path, kind, name, list(table), f"{kind}s")
        return None

    def unknown(
        self, node: Node, path: str, kind: str, name: str, candidates: list[str], section: str
    ) -> None:
        close = suggest(name, candidates)
        message = f"unknown {kind} '{name}'"
        if close:
            message += f"; did you mean '{close}'?"
        other = self.kind_of(name)
        if other is not None and other != kind:
            message += f" ('{name}' is a {other}, not a {kind})"
        listed = ", ".join(candidates) if candidates else "(none declared)"
        message += f"{_stop(message)}{_plural(kind).capitalize()} are: {listed}"
        fix = f"write '{close}'" if close else f"use one of the declared {_plural(kind)}"
        fix += f", or declare '{name}' under {section}:"
        self.error(node, path, f"unknown-{kind.split()[-1]}", message, fix)

    def sensor_ref(self, node: Node, path: str, want: SensorKind, what: str) -> str | None:
        name = self.string(node, path, what, self.example(f"{want}-sensor"))
        if name is None:
            return None
        return self.sensor_name(node, path, name, want, what)

    def sensor_name(
        self, node: Node, path: str, name: str, want: SensorKind, what: str
    ) -> str | None:
        wanted = [s for s, d in self.sensors.items() if d.kind == want]
        draft = self.sensors.get(name)
        if draft is None:
            close = suggest(name, wanted) or suggest(name, self.sensors)
            message = f"unknown sensor '{name}'"
            if close:
                message += f"; did you mean '{close}'?"
            other = self.kind_of(name)
            if other is not None:
                message += f" ('{name}' is a {other}, not a sensor)"
            message += f"{_stop(message)}{want.capitalize()} sensors are: "
            message += ", ".join(wanted) or "(none)"
            fix = f"write '{close}'" if close else f"use a declared {want} sensor"
            fix += f", or declare it: sensors: {{{name}: {{kind: {want}}}}}"
            self.error(node, path, "unknown-sensor", message, fix)
            return None
        self.used_sensors.add(name)
        if draft.kind is not None and draft.kind != want:
            self.error(
                node,
                path,
                "wrong-sensor-kind",
                f"{what} '{name}' is a {draft.kind} sensor, but {what} must be a {want} sensor. "
                f"{want.capitalize()} sensors are: {', '.join(wanted) or '(none)'}",
                f"name a {want} sensor here, or declare {name} with kind: {want} "
                f"(sensors.{name}.kind)",
            )
            return None
        return name

    def health_list(
        self, node: Node, path: str, what: str, *, null_ok: bool
    ) -> tuple[str, ...] | None:
        if not null_ok and is_null(node):
            self.error(
                node,
                path,
                "wrong-type",
                f"{what} is empty (null); a play must list its health sensors",
                f"list them, e.g. {path.rsplit('.', 1)[-1]}: "
                f"[{self.example('health-sensor', 2)}], or write "
                f"{path.rsplit('.', 1)[-1]}: [] if the play needs none",
            )
            return None
        items = self.seq(
            node, path, what, f"[{self.example('health-sensor', 2)}]", null_ok=null_ok
        )
        if items is None:
            return None
        out: list[str] = []
        for i, item in enumerate(items):
            item_path = f"{path}[{i}]"
            name = self.sensor_ref(item, item_path, "health", f"{what} entry")
            if name is None:
                continue
            if name in out:
                self.warn(
                    item,
                    item_path,
                    "duplicate-entry",
                    f"'{name}' is listed twice in {what}",
                    "remove the second one",
                )
                continue
            out.append(name)
        return tuple(out)

    # --- sections ----------------------------------------------------------------------

    def read_vehicles(self, node: Node) -> tuple[str, ...] | None:
        items = self.seq(node, "vehicles", "vehicles", "[<vehicle id>, <vehicle id>]")
        if items is None:
            return None
        if not items:
            self.error(
                node,
                "vehicles",
                "no-vehicles",
                "the vehicles list is empty: no vehicle would load this playbook's controller",
                "list the vehicle IDs: vehicles: [<vehicle id>, <vehicle id>]",
            )
            return None
        out: list[str] = []
        seen: dict[str, Node] = {}
        for i, item in enumerate(items):
            path = f"vehicles[{i}]"
            vid: str | None
            if isinstance(item, ScalarNode) and item.tag == INT_TAG:
                value = scalar_value(item)
                vid = str(value) if isinstance(value, int) else None
            else:
                vid = self.string(item, path, "a vehicle ID", "<vehicle id>")
                if vid is None:
                    continue
            if vid is None or not vid.strip():
                self.error(
                    item,
                    path,
                    "invalid-value",
                    "a vehicle ID must not be empty",
                    "write the vehicle's ID (the name it is known by in the fleet)",
                )
                continue
            if vid in seen:
                self.error(
                    item,
                    path,
                    "duplicate-vehicle",
                    f"vehicle '{vid}' is listed twice (first at line "
                    f"{seen[vid].start_mark.line + 1})",
                    "remove the second entry",
                )
                continue
            seen[vid] = item
            out.append(vid)
        return tuple(out)

    def read_polygon(self, node: Node, path: str) -> tuple[Point, ...] | None:
        if is_null(node):
            return None
        items = self.seq(node, path, "a polygon", "[[0, 0], [4, 0], [4, 3], [0, 3]]")
        if items is None:
            return None
        if len(items) > MAX_POLYGON_VERTICES:
            self.error(
                node,
                path,
                LIMIT_CODE,
                f"the polygon has {len(items)} corners; playcall reads at most "
                f"{MAX_POLYGON_VERTICES} per region ({LIMITS_DOC})",
                "simplify the outline (drop corners that barely change it)",
            )
            return None
        points: list[Point] = []
        ok = True
        for i, item in enumerate(items):
            point = self._point(item)
            if point is None:
                self.error(
                    item,
                    f"{path}[{i}]",
                    "invalid-polygon",
                    f"point {i + 1} of the polygon must be [x, y] with two numbers, not "
                    f"{describe(item)}",
                    "write each point as [x, y], e.g. [4, 0]",
                )
                ok = False
                continue
            points.append(point)
        if not ok:
            return None
        problem = _geometry().polygon_problem(points)
        if problem is not None:
            self.error(
                node,
                path,
                "invalid-polygon",
                problem,
                "list the corners in order around the region, at least 3, without crossing "
                "edges, e.g. [[0, 0], [4, 0], [4, 3], [0, 3]]",
            )
            return None
        return tuple(points)

    @staticmethod
    def _point(node: Node) -> Point | None:
        if not isinstance(node, SequenceNode) or len(node.value) != 2:
            return None
        coords: list[float] = []
        for c in node.value:
            if not isinstance(c, ScalarNode) or c.tag not in (INT_TAG, FLOAT_TAG):
                return None
            value = scalar_value(c)
            if not isinstance(value, int | float) or isinstance(value, bool):
                return None
            coords.append(float(value))
        return coords[0], coords[1]

    def read_regions(self, node: Node) -> None:
        entries = self.mapping(node, "regions", "regions", "{<hub>: {}, <region>: {}}")
        if entries is None:
            return
        if not entries:
            self.error(
                node,
                "regions",
                "no-regions",
                "the playbook declares no regions; the vehicle must be somewhere",
                "declare at least the hub: regions: {<hub>: {}}",
            )
        for key, entry in entries.items():
            path = f"regions.{key}"
            self.declare(entry, path, "region")
            locations: list[tuple[str, SourceLocation]] = [("", self.loc(entry.key_node, path))]
            polygon: tuple[Point, ...] | None = None
            description = ""
            body = self.mapping(
                entry.value,
                path,
                f"region {key}",
                "{polygon: [[0, 0], [4, 0], [4, 3]]}",
                null_ok=True,
            )
            if body is not None:
                self.check_keys(body, REGION_KEYS, path, f"region {key}")
                if "polygon" in body:
                    pnode = body["polygon"].value
                    polygon = self.read_polygon(pnode, f"{path}.polygon")
                    if not is_null(pnode):
                        self.region_polygon_nodes[key] = pnode
                        if polygon is None:
                            self.bad_polygons.add(key)
                        else:
                            locations.append(("polygon", self.loc(pnode, f"{path}.polygon")))
                if "description" in body:
                    d = self.string(
                        body["description"].value,
                        f"{path}.description",
                        "a description",
                        "control station",
                        null_ok=True,
                    )
                    description = d or ""
                    locations.append(
                        ("description", self.loc(body["description"].value, f"{path}.description"))
                    )
            self.regions[key] = Region(key, polygon, description, tuple(locations))

    def read_behaviors(self, node: Node) -> None:
        entries = self.mapping(
            node, "behaviors", "behaviors", "{<behavior>: {task: AreaSearchTask}}"
        )
        if entries is None:
            return
        for key, entry in entries.items():
            path = f"behaviors.{key}"
            self.declare(entry, path, "behavior")
            locations: list[tuple[str, SourceLocation]] = [("", self.loc(entry.key_node, path))]
            task: str | None = None
            task_node: Node | None = None
            description = ""
            parameters: list[tuple[str, object]] = []
            value = entry.value
            if isinstance(value, ScalarNode) and not is_null(value):
                task = self.string(value, path, f"behavior {key}", "{task: AreaSearchTask}")
                task_node = value
            else:
                body = self.mapping(
                    value,
                    path,
                    f"behavior {key}",
                    "{task: AreaSearchTask, description: ...}",
                    null_ok=True,
                )
                if body is None:
                    continue
                self.check_keys(body, BEHAVIOR_KEYS, path, f"behavior {key}")
                if "task" in body:
                    task_node = body["task"].value
                    task = self.string(task_node, f"{path}.task", "a task type", "AreaSearchTask")
                else:
                    self.missing(
                        self.loc(entry.key_node, path),
                        path,
                        f"behavior {key}",
                        "task",
                        "AreaSearchTask  (the CMASI task type)",
                    )
                if "parameters" in body:
                    pnode = body["parameters"].value
                    pentries = self.mapping(
                        pnode,
                        f"{path}.parameters",
                        "parameters",
                        "{LoiterType: Circular}",
                        null_ok=True,
                    )
                    if pentries is not None:
                        budget = [_PARAMETER_BUDGET]
                        for pkey, pentry in pentries.items():
                            parameters.append((pkey, self._plain(pentry.value, budget)))
                        if budget[0] < 0:
                            self.error(
                                pnode,
                                f"{path}.parameters",
                                "invalid-value",
                                "the parameters are too large",
                                "keep behavior parameters small",
                            )
                    locations.append(("parameters", self.loc(pnode, f"{path}.parameters")))
                if "description" in body:
                    dnode = body["description"].value
                    description = (
                        self.string(
                            dnode,
                            f"{path}.description",
                            "a description",
                            "Fly a trajectory",
                            null_ok=True,
                        )
                        or ""
                    )
                    locations.append(("description", self.loc(dnode, f"{path}.description")))
            if task is not None and task_node is not None:
                tpath = f"{path}.task"
                locations.append(("task", self.loc(task_node, tpath)))
                if not IDENTIFIER.match(task):
                    self.error(
                        task_node,
                        tpath,
                        "invalid-value",
                        f"'{task}' is not a task type name",
                        "write a CMASI task type such as AreaSearchTask or LoiterTask",
                    )
                elif task not in KNOWN_TASK_TYPES:
                    close = suggest(task, KNOWN_TASK_TYPES)
                    message = f"'{task}' is not a known CMASI or IMPACT task type"
                    if close:
                        message += f"; did you mean '{close}'?"
                    self.warn(
                        task_node,
                        tpath,
                        "unknown-task-type",
                        message,
                        f"write '{close}'"
                        if close
                        else "ignore this warning if the runtime knows the task type",
                    )
            self.behaviors[key] = Behavior(
                key, task or "", tuple(parameters), description, tuple(locations)
            )

    def _plain(self, node: Node, budget: list[int]) -> object:
        budget[0] -= 1
        if budget[0] < 0:
            return None
        if isinstance(node, ScalarNode):
            return scalar_value(node)
        if isinstance(node, SequenceNode):
            return tuple(self._plain(c, budget) for c in node.value)
        assert isinstance(node, MappingNode)
        return tuple(
            (scalar_text(k) if isinstance(k, ScalarNode) else "?", self._plain(v, budget))
            for k, v in node.value
        )

    def read_sensors(self, node: Node) -> None:
        entries = self.mapping(
            node, "sensors", "sensors", "{<sensor>: {kind: health}}", null_ok=True
        )
        if entries is None:
            return
        for key, entry in entries.items():
            path = f"sensors.{key}"
            draft = _SensorDraft(key, None, "", None, None)
            draft.locations.append(("", self.loc(entry.key_node, path)))
            value = entry.value
            kind_node: Node | None = None
            if isinstance(value, ScalarNode) and not is_null(value):
                kind_node = value
                kind_path = path
            else:
                kind_path = f"{path}.kind"
                body = self.mapping(value, path, f"sensor {key}", "{kind: mission}")
                if body is not None:
                    self.check_keys(body, SENSOR_KEYS, path, f"sensor {key}")
                    if "kind" in body:
                        kind_node = body["kind"].value
                    else:
                        self.missing(
                            draft.locations[0][1],
                            path,
                            f"sensor {key}",
                            "kind",
                            "mission  (or health)",
                        )
                    if "description" in body:
                        dnode = body["description"].value
                        draft.description = (
                            self.string(
                                dnode,
                                f"{path}.description",
                                "a description",
                                "The UAV has detected a ground target",
                                null_ok=True,
                            )
                            or ""
                        )
                        draft.locations.append(
                            ("description", self.loc(dnode, f"{path}.description"))
                        )
                    for shorthand in ("holds_until", "restored_by", "hold"):
                        if shorthand in body and not is_null(body[shorthand].value):
                            snode = body[shorthand].value
                            setattr(draft, shorthand, snode)
                            draft.locations.append(
                                (shorthand, self.loc(snode, f"{path}.{shorthand}"))
                            )
            if kind_node is not None:
                kind = self.choice(kind_node, kind_path, f"the kind of sensor {key}", SENSOR_KINDS)
                if kind == "mission":
                    draft.kind = "mission"
                elif kind == "health":
                    draft.kind = "health"
                draft.locations.append(("kind", self.loc(kind_node, kind_path)))
            label = f"{draft.kind} sensor" if draft.kind else "sensor"
            self.declare(entry, path, label)
            self.sensors[key] = draft

    def read_options(self, node: Node) -> None:
        entries = self.mapping(node, "options", "options", "{contingency: triggered}", null_ok=True)
        if entries is None:
            return
        self.check_keys(entries, OPTION_KEYS, "options", "options")
        opts = self.options
        for key, entry in entries.items():
            path = f"options.{key}"
            value = entry.value
            self.option_locations[key] = self.loc(value, path)
            if key == "contingency":
                choice = self.choice(value, path, "options.contingency", CONTINGENCY_SEMANTICS)
                if choice is not None:
                    semantics: ContingencySemantics = "paper" if choice == "paper" else "triggered"
                    opts = replace(opts, contingency=semantics)
            elif key in ("exclusive_behaviors", "merge_behaviors"):
                flag = self.boolean(value, path, f"options.{key}", "true")
                if flag is not None and key == "exclusive_behaviors":
                    opts = replace(opts, exclusive_behaviors=flag)
                elif flag is not None:
                    opts = replace(opts, merge_behaviors=flag)
            elif key == "idle_behavior":
                name = self.string(value, path, "options.idle_behavior", "Idle")
                if name is not None and self.check_name(value, path, name, "idle behavior"):
                    opts = replace(opts, idle_behavior=name)
            elif key == "adjacency_tolerance":
                number = self.number(value, path, "options.adjacency_tolerance", "0.001")
                if number is not None:
                    if not math.isfinite(number) or number <= 0:
                        self.error(
                            value,
                            path,
                            "invalid-value",
                            f"options.adjacency_tolerance must be a positive length, not "
                            f"{value.value if isinstance(value, ScalarNode) else number}",
                            "write a small positive number, e.g. adjacency_tolerance: 0.001, "
                            "or remove it for the default (1e-6 of the map's size)",
                        )
                    else:
                        opts = replace(opts, adjacency_tolerance=number)
        self.options = opts

    # --- plays and contingencies -------------------------------------------------------

    def read_play(self, command: str, entry: Entry) -> Play | None:
        path = f"plays.{command}"
        owner = self.loc(entry.key_node, path)
        body = self.mapping(
            entry.value,
            path,
            f"play {command}",
            self.example_play(),
        )
        if body is None:
            return None
        self.check_keys(body, PLAY_KEYS, path, f"play {command}")
        locations: list[tuple[str, SourceLocation]] = [("", owner)]
        for key, e in body.items():
            if key in PLAY_KEYS:
                locations.append((key, self.loc(e.value, join_path(path, key))))

        def present(key: str) -> Node | None:
            e = body.get(key)
            return None if e is None or is_null(e.value) else e.value

        behavior_1: str | None = None
        if (node := present("behavior_1")) is not None:
            behavior_1 = self.ref(node, f"{path}.behavior_1", "behavior", "behavior_1")
        elif "behavior_1" in body:
            self.wrong_type(
                body["behavior_1"].value,
                f"{path}.behavior_1",
                "behavior_1",
                "name",
                self.example("behavior"),
            )
        else:
            self.missing(owner, path, f"play {command}", "behavior_1", self.example("behavior"))

        health: tuple[str, ...] | None = None
        if "health" in body:
            hnode = body["health"].value
            health = self.health_list(hnode, f"{path}.health", "health", null_ok=False)
            if isinstance(hnode, SequenceNode):
                for i, item in enumerate(hnode.value):
                    locations.append((f"health[{i}]", self.loc(item, f"{path}.health[{i}]")))
        else:
            self.missing(
                owner,
                path,
                f"play {command}",
                "health",
                f"[{self.example('health-sensor', 2)}]  (or [] if the play needs no health "
                "sensor)",
            )

        region_1 = region_2 = behavior_2 = None
        if (node := present("region_1")) is not None:
            region_1 = self.ref(node, f"{path}.region_1", "region", "region_1")
        if (node := present("region_2")) is not None:
            region_2 = self.ref(node, f"{path}.region_2", "region", "region_2")
        b2_node = present("behavior_2")
        if b2_node is not None:
            behavior_2 = self.ref(b2_node, f"{path}.behavior_2", "behavior", "behavior_2")

        mission: SensorLiteral | None = None
        ms_node = present("mission_sensor")
        if ms_node is not None:
            mission = self.mission_literal(ms_node, f"{path}.mission_sensor")
        if ms_node is not None and b2_node is None:
            self.error(
                ms_node,
                f"{path}.mission_sensor",
                "missing-behavior-2",
                f"play {command} has a mission_sensor but no behavior_2: the mission sensor "
                "switches the play from behavior_1 to behavior_2",
                "add 'behavior_2: <behavior>' to the play, or remove mission_sensor",
            )
        if b2_node is not None and ms_node is None:
            self.error(
                b2_node,
                f"{path}.behavior_2",
                "missing-mission-sensor",
                f"play {command} has a behavior_2 but no mission_sensor: behavior_2 runs when "
                "the mission sensor holds",
                "add 'mission_sensor: <mission sensor>' (or \"!<sensor>\") to the play, or "
                "remove behavior_2",
            )
        r2_node = present("region_2")
        if r2_node is not None and b2_node is None:
            self.error(
                r2_node,
                f"{path}.region_2",
                "region-2-without-behavior-2",
                f"play {command} has a region_2 but no behavior_2: region_2 is where "
                "behavior_2 is performed",
                "add behavior_2 and mission_sensor, or remove region_2",
            )

        confirm: int | None = None
        if (c_node := present("confirm")) is not None:
            confirm = self.steps_count(c_node, f"{path}.confirm", "confirm", f"play {command}")
            if confirm is not None and ms_node is None:
                self.error(
                    c_node,
                    f"{path}.confirm",
                    "invalid-value",
                    f"play {command} has confirm: {confirm} but no mission_sensor: confirm "
                    "counts the steps the mission sensor reads true before behavior_2",
                    "add mission_sensor and behavior_2 to the play, or remove confirm",
                )
                confirm = None

        description = ""
        if "description" in body:
            description = (
                self.string(
                    body["description"].value,
                    f"{path}.description",
                    "a description",
                    "...",
                    null_ok=True,
                )
                or ""
            )
        if behavior_1 is None or health is None:
            return None
        return Play(
            command,
            behavior_1,
            health,
            region_1,
            mission,
            behavior_2,
            region_2,
            description,
            tuple(locations),
            confirm,
        )

    def steps_count(self, node: Node, path: str, key: str, owner: str) -> int | None:
        """A play's ``confirm:`` or a health sensor's ``hold:``: a whole number of steps
        from 1 (no filter) to MAX_CONFIRM."""
        value = scalar_value(node) if isinstance(node, ScalarNode) else None
        if (
            isinstance(node, ScalarNode)
            and node.tag == INT_TAG
            and isinstance(value, int)
            and not isinstance(value, bool)
        ):
            if 1 <= value <= MAX_CONFIRM:
                return value
            self.error(
                node,
                path,
                "invalid-value",
                f"{key} of {owner} must be a number of steps from 1 to {MAX_CONFIRM}, not "
                f"{value}",
                f"write {key}: 2 (the sensor must read true for 2 consecutive steps), or "
                f"remove {key} (1, the default, switches at once)",
            )
            return None
        if (
            isinstance(node, ScalarNode)
            and node.tag == STR_TAG
            and re.fullmatch(r"[-+]?[0-9]+", str(node.value).strip())
        ):
            fix = f"write it without quotes: {key}: {str(node.value).strip()}"
        else:
            fix = f"write a whole number of steps, e.g. {key}: 2"
        self.error(
            node,
            path,
            "wrong-type",
            f"{key} of {owner} must be a whole number of steps, not {describe(node)}",
            fix,
        )
        return None

    def counter_names(self, plays: Sequence[Play], sensors: Sequence[Sensor]) -> None:
        """The counters of confirm: and hold: are specification variables: their names
        must not be taken by a declaration (docs/semantics.md, fix 8)."""
        wanted: list[tuple[str, SourceLocation, str]] = []
        for play in plays:
            if play.mission_sensor is not None and (play.confirm or 1) >= 2:
                wanted.append(
                    (confirm_counter(play.mission_sensor), play.where("confirm"), "confirm")
                )
        for sensor in sensors:
            if sensor.hold is not None and sensor.hold >= 2:
                wanted.append((hold_counter(sensor.name), sensor.where("hold"), "hold"))
        for name, where, key in wanted:
            kind = self.kind_of(name)
            if kind is None:
                continue
            decl = next(d for d in self.declarations if d.name == name)
            self.error(
                where,
                where.field,
                "duplicate-name",
                f"{key} counts with a specification variable named '{name}', but '{name}' is "
                f"declared as a {kind} at line {decl.location.line}",
                f"rename the {kind}, e.g. '{_prefixed(name, kind)}'",
            )

    def mission_literal(self, node: Node, path: str) -> SensorLiteral | None:
        text = self.string(node, path, "mission_sensor", self.example("mission-sensor"))
        if text is None:
            return None
        raw = text.strip()
        positive = True
        while raw[:1] in _NEGATIONS and raw:
            positive = not positive
            raw = raw[1:].strip()
        if not raw:
            self.error(
                node,
                path,
                "invalid-value",
                f"mission_sensor '{text}' names no sensor",
                f'write a mission sensor, e.g. {self.example("mission-sensor")} or '
                f'"!{self.example("mission-sensor")}"',
            )
            return None
        name = self.sensor_name(node, path, raw, "mission", "mission_sensor")
        if name is None:
            return None
        return SensorLiteral(name, positive)

    def read_contingencies(self, node: Node) -> list[Contingency]:
        items = self.seq(
            node,
            "contingencies",
            "contingencies",
            f"[{self.example_contingency()}]",
            null_ok=True,
        )
        if items is None:
            return []
        out: list[Contingency] = []
        labels: dict[str, Node] = {}
        priority_nodes: dict[int, Node] = {}
        for index, item in enumerate(items):
            path = f"contingencies[{index}]"
            body = self.mapping(
                item,
                path,
                f"contingency {index + 1}",
                self.example_contingency(),
            )
            if body is None:
                continue
            self.check_keys(body, CONTINGENCY_KEYS, path, f"contingency {index + 1}")
            owner = self.loc(item, path)
            locations: list[tuple[str, SourceLocation]] = [("", owner)]
            for key, e in body.items():
                if key in CONTINGENCY_KEYS:
                    locations.append((key, self.loc(e.value, f"{path}.{key}")))
            label = f"contingency {index + 1}"
            name = ""
            if "name" in body:
                name = (
                    self.string(
                        body["name"].value,
                        f"{path}.name",
                        "a contingency name",
                        "refuel",
                        null_ok=True,
                    )
                    or ""
                )
                if name:
                    label = f"contingency '{name}'"
                    if name in labels:
                        self.warn(
                            body["name"].value,
                            f"{path}.name",
                            "duplicate-label",
                            f"two contingencies are named '{name}' (first at line "
                            f"{labels[name].start_mark.line + 1})",
                            "give each contingency its own name",
                        )
                    else:
                        labels[name] = body["name"].value
            behavior: str | None = None
            if "behavior" in body and not is_null(body["behavior"].value):
                behavior = self.ref(
                    body["behavior"].value,
                    f"{path}.behavior",
                    "behavior",
                    "the contingency behavior",
                )
            else:
                self.missing(owner, path, label, "behavior", "Refuel")
            lists: dict[str, tuple[str, ...] | None] = {}
            for key in ("health_false", "health_true"):
                lists[key] = ()
                if key in body:
                    lists[key] = self.health_list(
                        body[key].value, f"{path}.{key}", key, null_ok=True
                    )
            hf, ht = lists["health_false"], lists["health_true"]
            if hf is not None and ht is not None:
                if not hf and not ht:
                    self.error(
                        owner,
                        path,
                        "empty-contingency",
                        f"{label} lists no health sensor: it would say nothing about when "
                        "to perform its behavior",
                        "list the sensors whose failure triggers it, e.g. health_false: "
                        f"[{self.example('health-sensor')}]",
                    )
                ht_node = body["health_true"].value if "health_true" in body else None
                for sensor in hf:
                    if sensor in ht and isinstance(ht_node, SequenceNode):
                        i = next(
                            i
                            for i, n in enumerate(ht_node.value)
                            if isinstance(n, ScalarNode) and n.value == sensor
                        )
                        self.error(
                            ht_node.value[i],
                            f"{path}.health_true[{i}]",
                            "health-conflict",
                            f"'{sensor}' is in both health_false and health_true of {label}: "
                            "the contingency could never apply",
                            f"remove '{sensor}' from one of the two lists",
                        )
            region: str | None = None
            if "region" in body and not is_null(body["region"].value):
                region = self.ref(
                    body["region"].value, f"{path}.region", "region", "the contingency region"
                )
            priority: int | None = None
            if "priority" in body and not is_null(body["priority"].value):
                priority = self.priority(body["priority"].value, f"{path}.priority", label)
                priority_nodes[index] = body["priority"].value
            if behavior is not None and hf is not None and ht is not None:
                out.append(
                    Contingency(
                        index,
                        behavior,
                        hf,
                        ht,
                        region,
                        name,
                        tuple(locations),
                        priority=priority,
                    )
                )
        self.equal_priorities(out, priority_nodes)
        return out

    def priority(self, node: Node, path: str, label: str) -> int | None:
        """A contingency's ``priority:``, an integer (YAML's booleans are not)."""
        if isinstance(node, ScalarNode) and node.tag == INT_TAG:
            value = scalar_value(node)
            if isinstance(value, int) and not isinstance(value, bool):
                return value
        if (
            isinstance(node, ScalarNode)
            and node.tag == STR_TAG
            and re.fullmatch(r"[-+]?[0-9]+", str(node.value).strip())
        ):
            fix = f"write it without quotes: priority: {str(node.value).strip()}"
        else:
            fix = "write a whole number, e.g. priority: 1 (the higher priority wins)"
        self.error(
            node,
            path,
            "wrong-type",
            f"the priority of {label} must be an integer, not {describe(node)}",
            fix,
        )
        return None

    def equal_priorities(
        self, contingencies: Sequence[Contingency], nodes: dict[int, Node]
    ) -> None:
        """Equal priorities order nothing: an error where the order would matter, i.e. for
        two contingencies that can fire together and demand different things."""
        for i, first in enumerate(contingencies):
            for second in contingencies[i + 1 :]:
                if first.priority is None or first.priority != second.priority:
                    continue
                conflict = conflicting_demands(first, second)
                if conflict is None or not may_fire_together(first, second):
                    continue
                node = nodes[second.index]
                self.error(
                    node,
                    f"contingencies[{second.index}].priority",
                    "duplicate-priority",
                    f"{second.title} has the same priority {second.priority} as "
                    f"{first.title} (line {nodes[first.index].start_mark.line + 1}), but both "
                    f"can fire together ({first.trigger_text}; {second.trigger_text}) and "
                    f"they demand {conflict}: equal priorities do not say which one wins",
                    f"give the one that should win a higher priority, e.g. priority: "
                    f"{second.priority + 1} on {first.title}",
                )

    # --- the map -----------------------------------------------------------------------

    def read_adjacency(
        self, node: Node | None, hub: str | None
    ) -> tuple[AdjacencyMode, dict[str, list[str]] | None]:
        regions = list(self.regions)
        if node is None or is_null(node):
            mode: AdjacencyMode = "star"
        elif isinstance(node, MappingNode):
            mode = "explicit"
        elif isinstance(node, ScalarNode):
            choice = self.choice(node, "adjacency", "adjacency", ADJACENCY_MODES)
            if choice is None:
                return "star", None
            mode = "geometry" if choice == "geometry" else "star"
        else:
            self.wrong_type(
                node,
                "adjacency",
                "adjacency",
                "mapping",
                f"star  (or geometry, or {self.example_adjacency()})",
            )
            return "star", None

        if mode == "star":
            if hub is None:
                return mode, None
            return mode, {
                r: [x for x in regions if x != hub] if r == hub else [hub] for r in regions
            }
        if mode == "explicit":
            assert node is not None
            return mode, self.explicit_adjacency(node)
        return mode, self.geometric_adjacency(node, hub)

    def explicit_adjacency(self, node: Node) -> dict[str, list[str]] | None:
        entries = self.mapping(node, "adjacency", "adjacency", self.example_adjacency())
        if entries is None:
            return None
        neighbours: dict[str, list[str]] = {r: [] for r in self.regions}
        listed: dict[tuple[str, str], tuple[Node, str]] = {}
        ok = True
        for key, entry in entries.items():
            path = f"adjacency.{key}"
            if key not in self.regions:
                self.unknown(entry.key_node, path, "region", key, list(self.regions), "regions")
                ok = False
                continue
            items = self.seq(
                entry.value,
                path,
                f"the neighbours of {key}",
                f"[{self.example('region', skip=key)}]",
                null_ok=True,
            )
            if items is None:
                ok = False
                continue
            for i, item in enumerate(items):
                item_path = f"{path}[{i}]"
                other = self.ref(item, item_path, "region", f"a neighbour of {key}")
                if other is None:
                    ok = False
                    continue
                if other == key:
                    continue  # staying in a region is always allowed
                if other in neighbours[key]:
                    self.warn(
                        item,
                        item_path,
                        "duplicate-entry",
                        f"'{other}' is listed twice as a neighbour of {key}",
                        "remove the second one",
                    )
                    continue
                neighbours[key].append(other)
                listed[(key, other)] = (item, item_path)
        reported: set[frozenset[str]] = set()
        for (a, b), (item, item_path) in listed.items():
            pair = frozenset((a, b))
            if (b, a) in listed or pair in reported:
                continue
            reported.add(pair)
            ok = False
            self.error(
                item,
                item_path,
                "asymmetric-adjacency",
                f"{a} lists {b} as a neighbour, but {b} does not list {a}: adjacency must be "
                "symmetric (a vehicle that can fly from one region to the other can fly back)",
                f"add {a} to {b}'s neighbours (adjacency.{b}), or remove {b} from adjacency.{a}",
            )
        if not ok:
            return None
        self.adjacency_entries = (
            node,
            {key: entry.key_node for key, entry in entries.items()},
            listed,
        )
        order = list(self.regions)
        return {r: sorted(n, key=order.index) for r, n in neighbours.items()}

    def adjacency_against_polygons(self, hub: str | None) -> None:
        """Warn where an explicit adjacency and the regions' polygons disagree: a listed
        pair whose polygons do not touch, an unlisted pair whose polygons share a border.
        Only drawn regions are compared; the hub ("everything else") only when every
        other region is drawn."""
        if self.adjacency_entries is None or self.bad_polygons:
            return
        mapping_node, key_nodes, listed = self.adjacency_entries
        drawn = {n: r.polygon for n, r in self.regions.items() if r.polygon is not None}
        if len(drawn) < 2:
            return
        whole = hub is not None and all(n in drawn for n in self.regions if n != hub)
        if not whole:
            drawn.pop(hub or "", None)
        found = _geometry().contacts(drawn, hub if whole else None)
        order = list(self.regions)
        lines = {pair: item.start_mark.line + 1 for pair, (item, _) in listed.items()}
        for (a, b), (item, item_path) in listed.items():
            pair = frozenset((a, b))
            if pair not in found.apart or order.index(a) > order.index(b):
                continue
            self.warn(
                item,
                item_path,
                "adjacent-not-touching",
                f"adjacency lists {a} and {b} as neighbours (adjacency.{a}, line "
                f"{lines[(a, b)]}; adjacency.{b}, line {lines[(b, a)]}), but their polygons "
                f"do not touch ({found.apart[pair]:.6g} apart)",
                f"remove {b} from adjacency.{a} and {a} from adjacency.{b}, or move the "
                "polygons so that they share an edge (adjacency: geometry derives the map "
                "from the polygons)",
            )
        for pair, length in found.borders.items():
            a, b = sorted(pair, key=order.index)
            if (a, b) in listed:
                continue
            owner = a if a in key_nodes else b
            where: Node = key_nodes.get(owner, mapping_node)
            path = f"adjacency.{owner}" if owner in key_nodes else "adjacency"
            other = b if owner == a else a
            self.warn(
                where,
                path,
                "touching-not-adjacent",
                f"the polygons of {a} and {b} share a border (length {length:.6g}), but "
                f"adjacency does not list them as neighbours",
                f"if the vehicle can cross it, add {other} to adjacency.{owner} and {owner} "
                f"to adjacency.{other}; if not, draw the polygons apart (adjacency: geometry "
                "derives the map from the polygons)",
            )

    def geometric_adjacency(
        self, node: Node | None, hub: str | None
    ) -> dict[str, list[str]] | None:
        ok = True
        for name, region in self.regions.items():
            if region.polygon is None and name != hub and name not in self.bad_polygons:
                self.error(
                    region.where(""),
                    f"regions.{name}",
                    "missing-polygon",
                    f"adjacency: geometry derives the map from polygons, but region {name} has "
                    "no polygon (only the hub may have none: it is then everything else)",
                    f"add 'polygon: [[x, y], ...]' to regions.{name}, or use adjacency: star "
                    "or an explicit adjacency mapping",
                )
                ok = False
        if not ok or self.bad_polygons or hub is None:
            return None
        polygons = {n: r.polygon for n, r in self.regions.items() if r.polygon is not None}
        derived = _geometry().derive_adjacency(
            polygons, list(self.regions), hub, self.options.adjacency_tolerance
        )
        for overlap in derived.overlaps:
            second = overlap.second
            pnode = self.region_polygon_nodes.get(second) or self.region_polygon_nodes.get(
                overlap.first
            )
            where: Node | SourceLocation = (
                pnode if pnode is not None else self.regions[second].where("")
            )
            self.error(
                where,
                f"regions.{second}.polygon",
                "overlapping-regions",
                f"the polygons of {overlap.first} and {second} overlap (area "
                f"{overlap.area:.6g}): regions must be mutually exclusive",
                "move the points so that the polygons only share edges "
                f"(tolerance {derived.tolerance:.3g}; options.adjacency_tolerance sets it)",
            )
        if derived.overlaps:
            return None
        order = list(self.regions)
        return {r: sorted(n, key=order.index) for r, n in derived.neighbours.items()}

    # --- formulas ----------------------------------------------------------------------

    def vocabulary(self) -> Vocabulary:
        kinds: dict[str, str] = {}
        for name in self.regions:
            kinds.setdefault(name, "region")
        for name in self.behaviors:
            kinds.setdefault(name, "behavior")
        for name, draft in self.sensors.items():
            kinds.setdefault(name, f"{draft.kind} sensor" if draft.kind else "sensor")
        for name in self.play_entries:
            kinds.setdefault(name, "play command")
        notes = {
            "region": "it is the specification's region variable; write a region's name "
            f"(e.g. {self.example('region')}), which holds while the vehicle is in that region",
            "behavior": "it is the specification's behavior variable; write a behavior's "
            "name, which holds while the behavior is performed",
        }
        idle = self.options.idle_behavior
        if self.options.exclusive_behaviors:
            kinds.setdefault(idle, "idle behavior")
        elif idle not in kinds:
            notes[idle] = "the idle behavior exists only with options.exclusive_behaviors: true"
        return Vocabulary(kinds, notes)

    def read_formulas(self, node: Node, key: str, vocabulary: Vocabulary) -> list[UserFormula]:
        role: Literal["assumption", "guarantee"] = (
            "assumption" if key == "assumptions" else "guarantee"
        )
        items = self.seq(node, key, key, f'["G F {self.example("region")}"]', null_ok=True)
        if items is None:
            return []
        out: list[UserFormula] = []
        for i, item in enumerate(items):
            path = f"{key}[{i}]"
            text = self.string(item, path, f"{role} {i + 1}", f'"G F {self.example("region")}"')
            if text is None:
                continue
            assert isinstance(item, ScalarNode)
            checked = check_formula(
                item, self.text, self.source, path, role, f"{role} {i + 1}", vocabulary
            )
            self.errors.extend(checked.diagnostics)
            if checked.formula is None:
                continue
            for name in names(checked.formula):
                if name in self.behaviors:
                    self.used_behaviors.add(name)
                if name in self.sensors:
                    self.used_sensors.add(name)
            out.append(UserFormula(text, checked.formula, (("", self.loc(item, path)),)))
        return out

    # --- the whole file ----------------------------------------------------------------

    def run(self) -> Playbook | None:
        composed = compose(self.text, self.source)
        if composed.error is not None:
            self.errors.append(composed.error)
            return None
        root = composed.root
        if root is None:
            self.error(
                SourceLocation(self.source, 1, 1),
                "",
                "empty-file",
                "the playbook file is empty",
                "start with 'playbook: <name>', then vehicles, regions, behaviors, sensors "
                "and plays (see docs/playbook.md)",
            )
            return None
        if not self.scan(root):
            return None
        if not isinstance(root, MappingNode):
            self.error(
                root,
                "",
                "not-a-mapping",
                f"the top level of a playbook must be a mapping of keys, not {describe(root)}",
                "start with 'playbook: <name>' and the other keys, each on its own line at "
                "column 1",
            )
            return None
        top = self.mapping(root, "", "the playbook", "")
        assert top is not None
        self.check_keys(top, TOP_KEYS, "", "the playbook")
        owner = self.loc(root, "")
        for key in REQUIRED_TOP_KEYS:
            if key not in top:
                example = {
                    "playbook": "<name>",
                    "vehicles": "[<vehicle id>]",
                    "regions": "{<hub>: {}, <region>: {}}",
                    "behaviors": "{<behavior>: {task: AreaSearchTask}}",
                    "plays": "{<play>: {behavior_1: <behavior>, health: []}}",
                }[key]
                self.missing(owner, "", "the playbook", key, example)
        locations: list[tuple[str, SourceLocation]] = [("", owner)]
        for key, entry in top.items():
            if key in TOP_KEYS:
                locations.append((key, self.loc(entry.value, key)))

        def value(key: str) -> Node | None:
            entry = top.get(key)
            return entry.value if entry is not None else None

        name = ""
        if (node := value("playbook")) is not None:
            name = self.string(node, "playbook", "the playbook name", "<name>") or ""
            if isinstance(node, ScalarNode) and node.tag == STR_TAG and not name.strip():
                self.error(
                    node,
                    "playbook",
                    "invalid-value",
                    "the playbook name is empty",
                    "write a name: playbook: <name>",
                )
        description = ""
        if (node := value("description")) is not None:
            description = (
                self.string(node, "description", "the description", "...", null_ok=True) or ""
            )
        vehicles: tuple[str, ...] | None = None
        if (node := value("vehicles")) is not None:
            vehicles = self.read_vehicles(node)
            if isinstance(node, SequenceNode):
                for i, item in enumerate(node.value):
                    locations.append((f"vehicles[{i}]", self.loc(item, f"vehicles[{i}]")))
        if (node := value("options")) is not None:
            self.read_options(node)
        if (node := value("regions")) is not None:
            if isinstance(node, MappingNode) and len(node.value) > MAX_REGIONS:
                # stop here: maps and adjacency grow with the square of the regions
                self.error(
                    top["regions"].key_node,
                    "regions",
                    LIMIT_CODE,
                    f"the playbook declares {len(node.value)} regions; playcall reads at "
                    f"most {MAX_REGIONS} ({LIMITS_DOC})",
                    "merge regions, or split the mission into several playbooks",
                )
                return None
            self.read_regions(node)
        if (node := value("behaviors")) is not None:
            self.read_behaviors(node)
        if (node := value("sensors")) is not None:
            self.read_sensors(node)
        plays_node = value("plays")
        if plays_node is not None:
            entries = self.mapping(
                plays_node,
                "plays",
                "plays",
                f"{{<play>: {self.example_play()}}}",
                null_ok=True,
            )
            if entries is not None:
                if not entries:
                    self.error(
                        plays_node,
                        "plays",
                        "no-plays",
                        "the playbook defines no plays: there would be nothing to call",
                        f"add a play, e.g. plays: {{<play>: {self.example_play()}}}",
                    )
                for command, entry in entries.items():
                    self.declare(entry, f"plays.{command}", "play command")
                    self.play_entries[command] = entry
        if self.options.exclusive_behaviors:
            idle_loc = self.option_locations.get(
                "idle_behavior", self.option_locations.get("exclusive_behaviors", owner)
            )
            self.declarations.append(
                _Declaration(
                    self.options.idle_behavior,
                    "idle behavior",
                    replace(idle_loc, field="options.idle_behavior"),
                )
            )
        self.check_namespace()

        # sensor shorthands
        sensors: list[Sensor] = []
        for sname, draft in self.sensors.items():
            refs: dict[str, str | None] = {}
            for shorthand in ("holds_until", "restored_by"):
                snode: Node | None = getattr(draft, shorthand)
                refs[shorthand] = None
                if snode is not None:
                    refs[shorthand] = self.ref(
                        snode, f"sensors.{sname}.{shorthand}", "behavior", shorthand
                    )
            hold: int | None = None
            if draft.hold is not None:
                hold = self.steps_count(
                    draft.hold, f"sensors.{sname}.hold", "hold", f"sensor {sname}"
                )
                if hold is not None and draft.kind == "mission":
                    self.error(
                        draft.hold,
                        f"sensors.{sname}.hold",
                        "invalid-value",
                        f"hold is for health sensors; {sname} is a mission sensor",
                        "to make a play wait for a mission sensor, write confirm: "
                        f"{hold} in the play that uses {sname}, and remove hold here",
                    )
                    hold = None
            if draft.kind is not None:
                sensors.append(
                    Sensor(
                        sname,
                        draft.kind,
                        draft.description,
                        refs["holds_until"],
                        refs["restored_by"],
                        tuple(draft.locations),
                        hold,
                    )
                )

        # hub, start, adjacency
        adjacency_node = value("adjacency")
        star = (
            adjacency_node is None
            or is_null(adjacency_node)
            or (isinstance(adjacency_node, ScalarNode) and scalar_text(adjacency_node) == "star")
        )
        hub: str | None = None
        if (node := value("hub")) is not None and not is_null(node):
            hub = self.ref(node, "hub", "region", "hub")
        elif self.regions and star:
            first = next(iter(self.regions))
            self.missing(
                owner,
                "",
                "the playbook",
                "hub",
                f"{first}  (the 'others' region; adjacency is a star around it)",
            )
        elif self.regions:
            hub = next(iter(self.regions))
        start = hub
        if (node := value("start")) is not None and not is_null(node):
            start = self.ref(node, "start", "region", "start")
        mode, neighbours = self.read_adjacency(adjacency_node, hub)
        if self.options.adjacency_tolerance is not None and mode != "geometry":
            self.warn(
                self.option_locations["adjacency_tolerance"],
                "options.adjacency_tolerance",
                "unused-option",
                "options.adjacency_tolerance has an effect only with adjacency: geometry",
                "remove it, or set adjacency: geometry",
            )
        if "idle_behavior" in self.option_locations and not self.options.exclusive_behaviors:
            self.warn(
                self.option_locations["idle_behavior"],
                "options.idle_behavior",
                "unused-option",
                "options.idle_behavior has an effect only with exclusive_behaviors: true",
                "remove it, or set options.exclusive_behaviors: true",
            )
        if mode != "geometry":
            drawn = {n: r.polygon for n, r in self.regions.items() if r.polygon is not None}
            for overlap in _geometry().overlapping_pairs(drawn, hub):
                self.warn(
                    self.region_polygon_nodes[overlap.second],
                    f"regions.{overlap.second}.polygon",
                    "overlapping-polygons",
                    f"the polygons of {overlap.first} and {overlap.second} overlap; with "
                    f"adjacency: {mode} polygons are only drawn, but regions are meant to be "
                    "mutually exclusive",
                    "draw them side by side (only the hub's polygon may surround other regions)",
                )
        if mode == "explicit":
            self.adjacency_against_polygons(hub)

        # the vehicle model (docs/derive.md)
        vehicle_model = None
        if (node := value("vehicle")) is not None:
            read = read_vehicle_model(
                self,
                node,
                "vehicle",
                source=self.source,
                regions=list(self.regions),
                behaviors=list(self.behaviors),
                health_sensors=[n for n, d in self.sensors.items() if d.kind == "health"],
                playbook=name or None,
                warn=self.warn,
            )
            vehicle_model = read[0] if read is not None else None

        # plays, contingencies, formulas
        plays = [p for c, e in self.play_entries.items() if (p := self.read_play(c, e))]
        self.counter_names(plays, sensors)
        contingencies: list[Contingency] = []
        if (node := value("contingencies")) is not None:
            contingencies = self.read_contingencies(node)
        vocabulary = self.vocabulary()
        formulas: dict[str, list[UserFormula]] = {"assumptions": [], "guarantees": []}
        for key in ("assumptions", "guarantees"):
            if (node := value(key)) is not None:
                formulas[key] = self.read_formulas(node, key, vocabulary)

        if neighbours is not None and start is not None and start in neighbours:
            self.reachability(neighbours, start)
        locations.extend((f"options.{k}", loc) for k, loc in self.option_locations.items())
        self.unused()

        if self.errors:
            return None
        assert vehicles is not None and hub is not None and start is not None
        assert neighbours is not None
        adjacency = tuple((r, tuple(neighbours[r])) for r in self.regions)
        return Playbook(
            name=name,
            vehicles=vehicles,
            hub=hub,
            regions=tuple(self.regions.values()),
            adjacency=adjacency,
            adjacency_mode=mode,
            start=start,
            behaviors=tuple(self.behaviors.values()),
            sensors=tuple(sensors),
            plays=tuple(plays),
            contingencies=tuple(contingencies),
            assumptions=tuple(formulas["assumptions"]),
            guarantees=tuple(formulas["guarantees"]),
            options=self.options,
            source=self.source,
            locations=tuple(locations),
            description=description,
            warnings=tuple(_sorted(self.warnings)),
            vehicle=vehicle_model,
        )

    def reachability(self, neighbours: dict[str, list[str]], start: str) -> None:
        seen = {start}
        queue = deque([start])
        while queue:
            for nxt in neighbours.get(queue.popleft(), []):
                if nxt not in seen:
                    seen.add(nxt)
                    queue.append(nxt)
        for name, region in self.regions.items():
            if name not in seen:
                self.warn(
                    region.where(""),
                    f"regions.{name}",
                    "unreachable-region",
                    f"region {name} cannot be reached from the start region {start}",
                    f"add {name} to the neighbours of a reachable region, or remove it",
                )

    def unused(self) -> None:
        for name, behavior in self.behaviors.items():
            if name not in self.used_behaviors:
                self.warn(
                    behavior.where(""),
                    f"behaviors.{name}",
                    "unused-behavior",
                    f"behavior {name} is not used by any play, contingency, sensor or formula",
                    "use it in a play or remove it",
                )
        for name, draft in self.sensors.items():
            if name not in self.used_sensors:
                self.warn(
                    draft.locations[0][1],
                    f"sensors.{name}",
                    "unused-sensor",
                    f"sensor {name} is not used by any play, contingency or formula",
                    "use it in a play (mission_sensor or health) or remove it",
                )


def _sorted(diagnostics: Iterable[Diagnostic]) -> list[Diagnostic]:
    return sorted(diagnostics, key=lambda d: (d.location.line, d.location.column))


def parse_playbook(text: str, source: str = "<playbook>") -> Playbook:
    """Validate the playbook ``text`` (YAML) and return it as an immutable model.

    Raises :class:`InputError` with every error of the text, sorted by position.
    Warnings (which do not stop compilation) are in ``Playbook.warnings``.
    """
    loader = _Loader(text, source)
    playbook = loader.run()
    if playbook is None or loader.errors:
        raise InputError(_sorted(loader.errors))
    return playbook


def load_playbook(path: str | Path) -> Playbook:
    """Read and validate the playbook file at ``path`` (see :func:`parse_playbook`)."""
    return parse_playbook(read_source(path, "playbook"), str(path))


def render_warning(diagnostic: Diagnostic) -> str:
    """``diagnostic`` rendered as a warning (whatever its severity)."""
    return diagnostic.as_warning().render()


__all__ = ["KNOWN_TASK_TYPES", "RESERVED", "load_playbook", "parse_playbook", "render_warning"]
