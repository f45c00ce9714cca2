"""The second pass of the playbook loader: resolve the references between sections.

:func:`resolve` reads the sections that refer to what the first pass
(:mod:`playcall.playbook.read`) declared, and resolves every reference through the
:class:`~playcall.playbook.context.Context`: the sensors' shorthands (behaviors), the map
(``hub``, ``start``, ``adjacency``: star, explicit or derived from the polygons), the
vehicle model, the plays and contingencies (:mod:`playcall.playbook.plays`) and the
user's formulas (every name they mention). What is used is recorded for the third pass.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from yaml.nodes import MappingNode, Node, ScalarNode

from playcall.errors import SourceLocation
from playcall.ltl.ast import names
from playcall.nodereader import is_null, scalar_text
from playcall.playbook.context import ADJACENCY_MODES, Context, load_geometry
from playcall.playbook.formulas import Vocabulary, check_formula
from playcall.playbook.model import (
    AdjacencyMode,
    Contingency,
    Play,
    Sensor,
    UserFormula,
    VehicleModel,
)
from playcall.playbook.plays import counter_names, read_contingencies, read_play
from playcall.playbook.read import Sections
from playcall.playbook.vehicle import read_vehicle_model


@dataclass(frozen=True, slots=True)
class Resolved:
    """What the second pass resolved: the sensors, the map, the vehicle model, the plays,
    contingencies and formulas."""

    sensors: tuple[Sensor, ...]
    hub: str | None
    start: str | None
    mode: AdjacencyMode
    neighbours: dict[str, list[str]] | None
    vehicle: VehicleModel | None
    plays: tuple[Play, ...]
    contingencies: tuple[Contingency, ...]
    assumptions: tuple[UserFormula, ...]
    guarantees: tuple[UserFormula, ...]


def resolve(ctx: Context, sections: Sections) -> Resolved:
    """The second pass: every referring section, in the order of the format."""
    value = sections.value
    sensors = resolve_sensors(ctx)

    # hub, start, adjacency
    adjacency_node = value("adjacency")
    star = (
        adjacency_node is None
        or is_null(adjacency_node)
        or (isinstance(adjacency_node, ScalarNode) and scalar_text(adjacency_node) == "star")
    )
    hub: str | None = None
    if (node := value("hub")) is not None and not is_null(node):
        hub = ctx.ref(node, "hub", "region", "hub")
    elif ctx.regions and star:
        first = next(iter(ctx.regions))
        ctx.missing(
            sections.owner,
            "",
            "the playbook",
            "hub",
            f"{first}  (the 'others' region; adjacency is a star around it)",
        )
    elif ctx.regions:
        hub = next(iter(ctx.regions))
    start = hub
    if (node := value("start")) is not None and not is_null(node):
        start = ctx.ref(node, "start", "region", "start")
    mode, neighbours = read_adjacency(ctx, adjacency_node, hub)

    # the vehicle model (docs/derive.md)
    vehicle_model = None
    if (node := value("vehicle")) is not None:
        read = read_vehicle_model(
            ctx,
            node,
            "vehicle",
            source=ctx.source,
            regions=list(ctx.regions),
            behaviors=list(ctx.behaviors),
            health_sensors=[n for n, d in ctx.sensors.items() if d.kind == "health"],
            playbook=sections.name or None,
            warn=ctx.warn,
        )
        vehicle_model = read[0] if read is not None else None

    # plays, contingencies, formulas
    plays = [p for c, e in ctx.play_entries.items() if (p := read_play(ctx, c, e))]
    counter_names(ctx, plays, sensors)
    contingencies: list[Contingency] = []
    if (node := value("contingencies")) is not None:
        contingencies = read_contingencies(ctx, node)
    vocabulary = vocabulary_of(ctx)
    formulas: dict[str, list[UserFormula]] = {"assumptions": [], "guarantees": []}
    for key in ("assumptions", "guarantees"):
        if (node := value(key)) is not None:
            formulas[key] = read_formulas(ctx, node, key, vocabulary)
    return Resolved(
        tuple(sensors),
        hub,
        start,
        mode,
        neighbours,
        vehicle_model,
        tuple(plays),
        tuple(contingencies),
        tuple(formulas["assumptions"]),
        tuple(formulas["guarantees"]),
    )


def resolve_sensors(ctx: Context) -> list[Sensor]:
    """The sensors, their shorthands resolved (``holds_until``, ``restored_by``: a
    behavior; ``hold``: a number of steps, for a health sensor)."""
    sensors: list[Sensor] = []
    for sname, draft in ctx.sensors.items():
        refs: dict[str, str | None] = {}
        for shorthand in ("holds_until", "restored_by"):
            snode: Node | None = getattr(draft, shorthand)
            refs[shorthand] = None
            if snode is not None:
                refs[shorthand] = ctx.ref(
                    snode, f"sensors.{sname}.{shorthand}", "behavior", shorthand
                )
        hold: int | None = None
        if draft.hold is not None:
            hold = ctx.steps_count(draft.hold, f"sensors.{sname}.hold", "hold", f"sensor {sname}")
            if hold is not None and draft.kind == "mission":
                ctx.error(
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
    return sensors


def read_adjacency(
    ctx: Context, node: Node | None, hub: str | None
) -> tuple[AdjacencyMode, dict[str, list[str]] | None]:
    regions = list(ctx.regions)
    if node is None or is_null(node):
        mode: AdjacencyMode = "star"
    elif isinstance(node, MappingNode):
        mode = "explicit"
    elif isinstance(node, ScalarNode):
        choice = ctx.choice(node, "adjacency", "adjacency", ADJACENCY_MODES)
        if choice is None:
            return "star", None
        mode = "geometry" if choice == "geometry" else "star"
    else:
        ctx.wrong_type(
            node,
            "adjacency",
            "adjacency",
            "mapping",
            f"star  (or geometry, or {ctx.example_adjacency()})",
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
        return mode, explicit_adjacency(ctx, node)
    return mode, geometric_adjacency(ctx, node, hub)


def explicit_adjacency(ctx: Context, node: Node) -> dict[str, list[str]] | None:
    entries = ctx.mapping(node, "adjacency", "adjacency", ctx.example_adjacency())
    if entries is None:
        return None
    neighbours: dict[str, list[str]] = {r: [] for r in ctx.regions}
    listed: dict[tuple[str, str], tuple[Node, str]] = {}
    ok = True
    for key, entry in entries.items():
        path = f"adjacency.{key}"
        if key not in ctx.regions:
            ctx.unknown(entry.key_node, path, "region", key, list(ctx.regions), "regions")
            ok = False
            continue
        items = ctx.seq(
            entry.value,
            path,
            f"the neighbours of {key}",
            f"[{ctx.example('region', skip=key)}]",
            null_ok=True,
        )
        if items is None:
            ok = False
            continue
        for i, item in enumerate(items):
            item_path = f"{path}[{i}]"
            other = ctx.ref(item, item_path, "region", f"a neighbour of {key}")
            if other is None:
                ok = False
                continue
            if other == key:
                continue  # staying in a region is always allowed
            if other in neighbours[key]:
                ctx.warn(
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
        ctx.error(
            item,
            item_path,
            "asymmetric-adjacency",
            f"{a} lists {b} as a neighbour, but {b} does not list {a}: adjacency must be "
            "symmetric (a vehicle that can fly from one region to the other can fly back)",
            f"add {a} to {b}'s neighbours (adjacency.{b}), or remove {b} from adjacency.{a}",
        )
    if not ok:
        return None
    ctx.adjacency_entries = (
        node,
        {key: entry.key_node for key, entry in entries.items()},
        listed,
    )
    order = list(ctx.regions)
    return {r: sorted(n, key=order.index) for r, n in neighbours.items()}


def geometric_adjacency(
    ctx: Context, node: Node | None, hub: str | None
) -> dict[str, list[str]] | None:
    ok = True
    for name, region in ctx.regions.items():
        if region.polygon is None and name != hub and name not in ctx.bad_polygons:
            ctx.error(
                region.where(""),
                f"regions.{name}",
                "missing-polygon",
                f"adjacency: geometry derives the map from polygons, but region {name} has "
                "no polygon (only the hub may have none: it is then everything else)",
                f"add 'polygon: [[x, y], ...]' to regions.{name}, or use adjacency: star "
                "or an explicit adjacency mapping",
            )
            ok = False
    if not ok or ctx.bad_polygons or hub is None:
        return None
    polygons = {n: r.polygon for n, r in ctx.regions.items() if r.polygon is not None}
    derived = load_geometry().derive_adjacency(
        polygons, list(ctx.regions), hub, ctx.options.adjacency_tolerance
    )
    for overlap in derived.overlaps:
        second = overlap.second
        pnode = ctx.region_polygon_nodes.get(second) or ctx.region_polygon_nodes.get(
            overlap.first
        )
        where: Node | SourceLocation = (
            pnode if pnode is not None else ctx.regions[second].where("")
        )
        ctx.error(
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
    order = list(ctx.regions)
    return {r: sorted(n, key=order.index) for r, n in derived.neighbours.items()}


def vocabulary_of(ctx: Context) -> Vocabulary:
    kinds: dict[str, str] = {}
    for name in ctx.regions:
        kinds.setdefault(name, "region")
    for name in ctx.behaviors:
        kinds.setdefault(name, "behavior")
    for name, draft in ctx.sensors.items():
        kinds.setdefault(name, f"{draft.kind} sensor" if draft.kind else "sensor")
    for name in ctx.play_entries:
        kinds.setdefault(name, "play command")
    notes = {
        "region": "it is the specification's region variable; write a region's name "
        f"(e.g. {ctx.example('region')}), which holds while the vehicle is in that region",
        "behavior": "it is the specification's behavior variable; write a behavior's "
        "name, which holds while the behavior is performed",
    }
    idle = ctx.options.idle_behavior
    if ctx.options.exclusive_behaviors:
        kinds.setdefault(idle, "idle behavior")
    elif idle not in kinds:
        notes[idle] = "the idle behavior exists only with options.exclusive_behaviors: true"
    return Vocabulary(kinds, notes)


def read_formulas(
    ctx: Context, node: Node, key: str, vocabulary: Vocabulary
) -> list[UserFormula]:
    role: Literal["assumption", "guarantee"] = (
        "assumption" if key == "assumptions" else "guarantee"
    )
    items = ctx.seq(node, key, key, f'["G F {ctx.example("region")}"]', null_ok=True)
    if items is None:
        return []
    out: list[UserFormula] = []
    for i, item in enumerate(items):
        path = f"{key}[{i}]"
        text = ctx.string(item, path, f"{role} {i + 1}", f'"G F {ctx.example("region")}"')
        if text is None:
            continue
        assert isinstance(item, ScalarNode)
        checked = check_formula(
            item, ctx.text, ctx.source, path, role, f"{role} {i + 1}", vocabulary
        )
        ctx.errors.extend(checked.diagnostics)
        if checked.formula is None:
            continue
        for name in names(checked.formula):
            if name in ctx.behaviors:
                ctx.used_behaviors.add(name)
            if name in ctx.sensors:
                ctx.used_sensors.add(name)
        out.append(UserFormula(text, checked.formula, (("", ctx.loc(item, path)),)))
    return out
