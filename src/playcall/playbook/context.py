"""The state the passes of the playbook loader share (:mod:`playcall.playbook.loader`).

A :class:`Context` is the file's :class:`~playcall.nodereader.NodeReader` (every error
and warning goes through it) and the tables the passes fill and read: the declarations
(one namespace), the regions, behaviors and sensor drafts, the play commands, the
options, and which behaviors and sensors something uses. Its methods are what more than
one pass needs: examples in fixes in the playbook's own names, declaring and checking a
name, and resolving a reference to a declared region, behavior or sensor. The words of
the format (keys, reserved words, known task types) are here too.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from types import ModuleType
from typing import Literal

from yaml.nodes import Node, ScalarNode

from playcall.errors import SourceLocation
from playcall.nodereader import (
    STR_TAG,
    TIMESTAMP_TAG,
    Entry,
    NodeReader,
    describe,
    is_custom_tag,
    is_null,
    plain_int,
    quoted_integer,
    suggest,
)
from playcall.playbook.model import MAX_CONFIRM, Behavior, Options, Region, SensorKind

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



def load_geometry() -> ModuleType:
    """:mod:`playcall.playbook.geometry`, imported on first use: it loads shapely (and
    numpy), about 100 ms that a playbook without polygons does not need."""
    from playcall.playbook import geometry

    return geometry


def _plural(kind: str) -> str:
    return {"play command": "play commands"}.get(kind, kind + "s")


def _stop(message: str) -> str:
    return " " if message.endswith(("?", ")")) else ". "


_PREFIXES = {"region": "R_", "behavior": "B_", "sensor": "S_", "command": "C_"}


def prefixed(name: str, kind: str) -> str:
    """A renaming suggestion in the paper's notation: R_x, B_x, S_x, C_x."""
    prefix = _PREFIXES.get(kind.split()[-1], "")
    return prefix + name if prefix and not name.startswith(prefix) else name + "_2"


def _identifier_like(name: str) -> str:
    fixed = re.sub(r"[^A-Za-z0-9_]", "_", name)
    if not fixed or not re.match(r"[A-Za-z_]", fixed):
        fixed = "_" + fixed
    return fixed


@dataclass(slots=True)
class SensorDraft:
    name: str
    kind: SensorKind | None
    description: str
    holds_until: Node | None
    restored_by: Node | None
    locations: list[tuple[str, SourceLocation]] = field(default_factory=list)
    hold: Node | None = None


@dataclass(frozen=True, slots=True)
class Declaration:
    name: str
    kind: str  # "region", "behavior", "mission sensor", "health sensor", "play command", ...
    location: SourceLocation


class Context(NodeReader):
    """One playbook file being loaded: its reader and the tables the passes share."""

    def __init__(self, text: str, source: str) -> None:
        super().__init__(source)
        self.text = text  # the whole YAML text (formulas point into their scalars)
        self.declarations: list[Declaration] = []
        self.regions: dict[str, Region] = {}
        self.region_polygon_nodes: dict[str, Node] = {}
        self.bad_polygons: set[str] = set()
        self.behaviors: dict[str, Behavior] = {}
        self.sensors: dict[str, SensorDraft] = {}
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

    def declare(self, entry: Entry, path: str, kind: str) -> None:
        node, name = entry.key_node, entry.key
        self.check_name(node, path, name, kind)
        self.declarations.append(Declaration(name, kind, self.loc(node, path)))

    def check_name(self, node: Node, path: str, name: str, kind: str) -> bool:
        if (
            isinstance(node, ScalarNode)
            and node.tag not in (STR_TAG, TIMESTAMP_TAG)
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
                f"rename it, e.g. '{prefixed(name, kind)}'",
            )
            return False
        return True

    def kind_of(self, name: str) -> str | None:
        for decl in self.declarations:
            if decl.name == name:
                return decl.kind
        return None

    def check_namespace(self) -> None:
        """Report every name declared twice: regions, behaviors, sensors, play commands
        and the idle behavior share one namespace."""
        by_name: dict[str, list[Declaration]] = {}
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
                    f"rename one of them, e.g. '{prefixed(name, later.kind)}'",
                )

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

    def steps_count(self, node: Node, path: str, key: str, owner: str) -> int | None:
        """A play's ``confirm:`` or a health sensor's ``hold:``: a whole number of steps
        from 1 (no filter) to MAX_CONFIRM."""
        value = plain_int(node)
        if value is not None:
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
        if (digits := quoted_integer(node)) is not None:
            fix = f"write it without quotes: {key}: {digits}"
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
