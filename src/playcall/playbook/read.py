"""The first pass of the playbook loader: read the file, section by section.

:func:`read_sections` composes the YAML, refuses what no playbook may contain (tags,
recursive aliases, a top level that is not a mapping), checks the top-level keys, and
reads the sections that *declare* names, in the order of the format: the playbook's
name, description and vehicles, ``options``, ``regions`` (with their polygons),
``behaviors``, ``sensors`` and the play commands (the keys of ``plays``). Each name is
checked and entered in the one namespace, which is checked last. The sections that
*refer* to these names are the second pass's (:mod:`playcall.playbook.resolve`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from playcall.errors import SourceLocation
from playcall.limits import CODE as LIMIT_CODE
from playcall.limits import LIMITS_DOC, MAX_POLYGON_VERTICES, MAX_REGIONS
from playcall.nodereader import (
    FLOAT_TAG,
    INT_TAG,
    STR_TAG,
    Entry,
    describe,
    is_null,
    scalar_text,
    scalar_value,
    suggest,
)
from playcall.playbook.context import (
    BEHAVIOR_KEYS,
    CONTINGENCY_SEMANTICS,
    IDENTIFIER,
    KNOWN_TASK_TYPES,
    OPTION_KEYS,
    REGION_KEYS,
    REQUIRED_TOP_KEYS,
    SENSOR_KEYS,
    SENSOR_KINDS,
    TOP_KEYS,
    Context,
    Declaration,
    SensorDraft,
    load_geometry,
)
from playcall.playbook.model import Behavior, ContingencySemantics, Point, Region
from playcall.playbook.yamlsrc import compose

_PARAMETER_BUDGET = 10_000
_TOP_EXAMPLES = {
    "playbook": "<name>",
    "vehicles": "[<vehicle id>]",
    "regions": "{<hub>: {}, <region>: {}}",
    "behaviors": "{<behavior>: {task: AreaSearchTask}}",
    "plays": "{<play>: {behavior_1: <behavior>, health: []}}",
}


@dataclass(frozen=True, slots=True)
class Sections:
    """What the first pass read: the top-level entries, where the playbook starts
    (``owner``), the positions of the top-level values, and the header."""

    top: dict[str, Entry]
    owner: SourceLocation
    locations: tuple[tuple[str, SourceLocation], ...]
    name: str
    description: str
    vehicles: tuple[str, ...] | None

    def value(self, key: str) -> Node | None:
        """The value of the top-level key ``key``, None when it is absent."""
        entry = self.top.get(key)
        return entry.value if entry is not None else None


def read_root(ctx: Context) -> MappingNode | None:
    """The playbook's top-level mapping; None (with the error) for a YAML syntax error,
    an empty file, a recursive alias or a top level that is not a mapping."""
    composed = compose(ctx.text, ctx.source)
    if composed.error is not None:
        ctx.errors.append(composed.error)
        return None
    root = composed.root
    if root is None:
        ctx.error(
            SourceLocation(ctx.source, 1, 1),
            "",
            "empty-file",
            "the playbook file is empty",
            "start with 'playbook: <name>', then vehicles, regions, behaviors, sensors "
            "and plays (see docs/playbook.md)",
        )
        return None
    if not ctx.scan(root):
        return None
    if not isinstance(root, MappingNode):
        ctx.error(
            root,
            "",
            "not-a-mapping",
            f"the top level of a playbook must be a mapping of keys, not {describe(root)}",
            "start with 'playbook: <name>' and the other keys, each on its own line at "
            "column 1",
        )
        return None
    return root


def read_sections(ctx: Context) -> Sections | None:
    """The first pass: every declaring section, into ``ctx``'s tables. None when the
    file cannot be read further (see :func:`read_root`; too many regions)."""
    root = read_root(ctx)
    if root is None:
        return None
    top = ctx.mapping(root, "", "the playbook", "")
    assert top is not None
    ctx.check_keys(top, TOP_KEYS, "", "the playbook")
    owner = ctx.loc(root, "")
    for key in REQUIRED_TOP_KEYS:
        if key not in top:
            ctx.missing(owner, "", "the playbook", key, _TOP_EXAMPLES[key])
    locations: list[tuple[str, SourceLocation]] = [("", owner)]
    for key, entry in top.items():
        if key in TOP_KEYS:
            locations.append((key, ctx.loc(entry.value, key)))

    def value(key: str) -> Node | None:
        entry = top.get(key)
        return entry.value if entry is not None else None

    name = ""
    if (node := value("playbook")) is not None:
        name = ctx.string(node, "playbook", "the playbook name", "<name>") or ""
        if isinstance(node, ScalarNode) and node.tag == STR_TAG and not name.strip():
            ctx.error(
                node,
                "playbook",
                "invalid-value",
                "the playbook name is empty",
                "write a name: playbook: <name>",
            )
    description = ""
    if (node := value("description")) is not None:
        description = ctx.string(node, "description", "the description", "...", null_ok=True) or ""
    vehicles: tuple[str, ...] | None = None
    if (node := value("vehicles")) is not None:
        vehicles = read_vehicles(ctx, node)
        if isinstance(node, SequenceNode):
            for i, item in enumerate(node.value):
                locations.append((f"vehicles[{i}]", ctx.loc(item, f"vehicles[{i}]")))
    if (node := value("options")) is not None:
        read_options(ctx, node)
    if (node := value("regions")) is not None:
        if isinstance(node, MappingNode) and len(node.value) > MAX_REGIONS:
            # stop here: maps and adjacency grow with the square of the regions
            ctx.error(
                top["regions"].key_node,
                "regions",
                LIMIT_CODE,
                f"the playbook declares {len(node.value)} regions; playcall reads at "
                f"most {MAX_REGIONS} ({LIMITS_DOC})",
                "merge regions, or split the mission into several playbooks",
            )
            return None
        read_regions(ctx, node)
    if (node := value("behaviors")) is not None:
        read_behaviors(ctx, node)
    if (node := value("sensors")) is not None:
        read_sensors(ctx, node)
    if (node := value("plays")) is not None:
        read_play_commands(ctx, node)
    if ctx.options.exclusive_behaviors:
        idle_loc = ctx.option_locations.get(
            "idle_behavior", ctx.option_locations.get("exclusive_behaviors", owner)
        )
        ctx.declarations.append(
            Declaration(
                ctx.options.idle_behavior,
                "idle behavior",
                replace(idle_loc, field="options.idle_behavior"),
            )
        )
    ctx.check_namespace()
    return Sections(top, owner, tuple(locations), name, description, vehicles)


def read_play_commands(ctx: Context, node: Node) -> None:
    """The keys of ``plays``: the play commands, declared (their bodies refer to the
    other sections and are read by the second pass)."""
    entries = ctx.mapping(
        node,
        "plays",
        "plays",
        f"{{<play>: {ctx.example_play()}}}",
        null_ok=True,
    )
    if entries is None:
        return
    if not entries:
        ctx.error(
            node,
            "plays",
            "no-plays",
            "the playbook defines no plays: there would be nothing to call",
            f"add a play, e.g. plays: {{<play>: {ctx.example_play()}}}",
        )
    for command, entry in entries.items():
        ctx.declare(entry, f"plays.{command}", "play command")
        ctx.play_entries[command] = entry


def read_vehicles(ctx: Context, node: Node) -> tuple[str, ...] | None:
    items = ctx.seq(node, "vehicles", "vehicles", "[<vehicle id>, <vehicle id>]")
    if items is None:
        return None
    if not items:
        ctx.error(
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
            vid = ctx.string(item, path, "a vehicle ID", "<vehicle id>")
            if vid is None:
                continue
        if vid is None or not vid.strip():
            ctx.error(
                item,
                path,
                "invalid-value",
                "a vehicle ID must not be empty",
                "write the vehicle's ID (the name it is known by in the fleet)",
            )
            continue
        if vid in seen:
            ctx.error(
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


def read_polygon(ctx: Context, node: Node, path: str) -> tuple[Point, ...] | None:
    if is_null(node):
        return None
    items = ctx.seq(node, path, "a polygon", "[[0, 0], [4, 0], [4, 3], [0, 3]]")
    if items is None:
        return None
    if len(items) > MAX_POLYGON_VERTICES:
        ctx.error(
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
        point = _point(item)
        if point is None:
            ctx.error(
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
    problem = load_geometry().polygon_problem(points)
    if problem is not None:
        ctx.error(
            node,
            path,
            "invalid-polygon",
            problem,
            "list the corners in order around the region, at least 3, without crossing "
            "edges, e.g. [[0, 0], [4, 0], [4, 3], [0, 3]]",
        )
        return None
    return tuple(points)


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


def read_regions(ctx: Context, node: Node) -> None:
    entries = ctx.mapping(node, "regions", "regions", "{<hub>: {}, <region>: {}}")
    if entries is None:
        return
    if not entries:
        ctx.error(
            node,
            "regions",
            "no-regions",
            "the playbook declares no regions; the vehicle must be somewhere",
            "declare at least the hub: regions: {<hub>: {}}",
        )
    for key, entry in entries.items():
        path = f"regions.{key}"
        ctx.declare(entry, path, "region")
        locations: list[tuple[str, SourceLocation]] = [("", ctx.loc(entry.key_node, path))]
        polygon: tuple[Point, ...] | None = None
        description = ""
        body = ctx.mapping(
            entry.value,
            path,
            f"region {key}",
            "{polygon: [[0, 0], [4, 0], [4, 3]]}",
            null_ok=True,
        )
        if body is not None:
            ctx.check_keys(body, REGION_KEYS, path, f"region {key}")
            if "polygon" in body:
                pnode = body["polygon"].value
                polygon = read_polygon(ctx, pnode, f"{path}.polygon")
                if not is_null(pnode):
                    ctx.region_polygon_nodes[key] = pnode
                    if polygon is None:
                        ctx.bad_polygons.add(key)
                    else:
                        locations.append(("polygon", ctx.loc(pnode, f"{path}.polygon")))
            if "description" in body:
                d = ctx.string(
                    body["description"].value,
                    f"{path}.description",
                    "a description",
                    "control station",
                    null_ok=True,
                )
                description = d or ""
                locations.append(
                    ("description", ctx.loc(body["description"].value, f"{path}.description"))
                )
        ctx.regions[key] = Region(key, polygon, description, tuple(locations))


def read_behaviors(ctx: Context, node: Node) -> None:
    entries = ctx.mapping(
        node, "behaviors", "behaviors", "{<behavior>: {task: AreaSearchTask}}"
    )
    if entries is None:
        return
    for key, entry in entries.items():
        path = f"behaviors.{key}"
        ctx.declare(entry, path, "behavior")
        locations: list[tuple[str, SourceLocation]] = [("", ctx.loc(entry.key_node, path))]
        task: str | None = None
        task_node: Node | None = None
        description = ""
        parameters: list[tuple[str, object]] = []
        value = entry.value
        if isinstance(value, ScalarNode) and not is_null(value):
            task = ctx.string(value, path, f"behavior {key}", "{task: AreaSearchTask}")
            task_node = value
        else:
            body = ctx.mapping(
                value,
                path,
                f"behavior {key}",
                "{task: AreaSearchTask, description: ...}",
                null_ok=True,
            )
            if body is None:
                continue
            ctx.check_keys(body, BEHAVIOR_KEYS, path, f"behavior {key}")
            if "task" in body:
                task_node = body["task"].value
                task = ctx.string(task_node, f"{path}.task", "a task type", "AreaSearchTask")
            else:
                ctx.missing(
                    ctx.loc(entry.key_node, path),
                    path,
                    f"behavior {key}",
                    "task",
                    "AreaSearchTask  (the CMASI task type)",
                )
            if "parameters" in body:
                pnode = body["parameters"].value
                pentries = ctx.mapping(
                    pnode,
                    f"{path}.parameters",
                    "parameters",
                    "{LoiterType: Circular}",
                    null_ok=True,
                )
                if pentries is not None:
                    budget = [_PARAMETER_BUDGET]
                    for pkey, pentry in pentries.items():
                        parameters.append((pkey, _plain(pentry.value, budget)))
                    if budget[0] < 0:
                        ctx.error(
                            pnode,
                            f"{path}.parameters",
                            "invalid-value",
                            "the parameters are too large",
                            "keep behavior parameters small",
                        )
                locations.append(("parameters", ctx.loc(pnode, f"{path}.parameters")))
            if "description" in body:
                dnode = body["description"].value
                description = (
                    ctx.string(
                        dnode,
                        f"{path}.description",
                        "a description",
                        "Fly a trajectory",
                        null_ok=True,
                    )
                    or ""
                )
                locations.append(("description", ctx.loc(dnode, f"{path}.description")))
        if task is not None and task_node is not None:
            tpath = f"{path}.task"
            locations.append(("task", ctx.loc(task_node, tpath)))
            if not IDENTIFIER.match(task):
                ctx.error(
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
                ctx.warn(
                    task_node,
                    tpath,
                    "unknown-task-type",
                    message,
                    f"write '{close}'"
                    if close
                    else "ignore this warning if the runtime knows the task type",
                )
        ctx.behaviors[key] = Behavior(
            key, task or "", tuple(parameters), description, tuple(locations)
        )


def _plain(node: Node, budget: list[int]) -> object:
    budget[0] -= 1
    if budget[0] < 0:
        return None
    if isinstance(node, ScalarNode):
        return scalar_value(node)
    if isinstance(node, SequenceNode):
        return tuple(_plain(c, budget) for c in node.value)
    assert isinstance(node, MappingNode)
    return tuple(
        (scalar_text(k) if isinstance(k, ScalarNode) else "?", _plain(v, budget))
        for k, v in node.value
    )


def read_sensors(ctx: Context, node: Node) -> None:
    entries = ctx.mapping(
        node, "sensors", "sensors", "{<sensor>: {kind: health}}", null_ok=True
    )
    if entries is None:
        return
    for key, entry in entries.items():
        path = f"sensors.{key}"
        draft = SensorDraft(key, None, "", None, None)
        draft.locations.append(("", ctx.loc(entry.key_node, path)))
        value = entry.value
        kind_node: Node | None = None
        if isinstance(value, ScalarNode) and not is_null(value):
            kind_node = value
            kind_path = path
        else:
            kind_path = f"{path}.kind"
            body = ctx.mapping(value, path, f"sensor {key}", "{kind: mission}")
            if body is not None:
                ctx.check_keys(body, SENSOR_KEYS, path, f"sensor {key}")
                if "kind" in body:
                    kind_node = body["kind"].value
                else:
                    ctx.missing(
                        draft.locations[0][1],
                        path,
                        f"sensor {key}",
                        "kind",
                        "mission  (or health)",
                    )
                if "description" in body:
                    dnode = body["description"].value
                    draft.description = (
                        ctx.string(
                            dnode,
                            f"{path}.description",
                            "a description",
                            "The UAV has detected a ground target",
                            null_ok=True,
                        )
                        or ""
                    )
                    draft.locations.append(
                        ("description", ctx.loc(dnode, f"{path}.description"))
                    )
                for shorthand in ("holds_until", "restored_by", "hold"):
                    if shorthand in body and not is_null(body[shorthand].value):
                        snode = body[shorthand].value
                        setattr(draft, shorthand, snode)
                        draft.locations.append(
                            (shorthand, ctx.loc(snode, f"{path}.{shorthand}"))
                        )
        if kind_node is not None:
            kind = ctx.choice(kind_node, kind_path, f"the kind of sensor {key}", SENSOR_KINDS)
            if kind == "mission":
                draft.kind = "mission"
            elif kind == "health":
                draft.kind = "health"
            draft.locations.append(("kind", ctx.loc(kind_node, kind_path)))
        label = f"{draft.kind} sensor" if draft.kind else "sensor"
        ctx.declare(entry, path, label)
        ctx.sensors[key] = draft


def read_options(ctx: Context, node: Node) -> None:
    entries = ctx.mapping(node, "options", "options", "{contingency: triggered}", null_ok=True)
    if entries is None:
        return
    ctx.check_keys(entries, OPTION_KEYS, "options", "options")
    opts = ctx.options
    for key, entry in entries.items():
        path = f"options.{key}"
        value = entry.value
        ctx.option_locations[key] = ctx.loc(value, path)
        if key == "contingency":
            choice = ctx.choice(value, path, "options.contingency", CONTINGENCY_SEMANTICS)
            if choice is not None:
                semantics: ContingencySemantics = "paper" if choice == "paper" else "triggered"
                opts = replace(opts, contingency=semantics)
        elif key in ("exclusive_behaviors", "merge_behaviors"):
            flag = ctx.boolean(value, path, f"options.{key}", "true")
            if flag is not None and key == "exclusive_behaviors":
                opts = replace(opts, exclusive_behaviors=flag)
            elif flag is not None:
                opts = replace(opts, merge_behaviors=flag)
        elif key == "idle_behavior":
            name = ctx.string(value, path, "options.idle_behavior", "Idle")
            if name is not None and ctx.check_name(value, path, name, "idle behavior"):
                opts = replace(opts, idle_behavior=name)
        elif key == "adjacency_tolerance":
            number = ctx.number(value, path, "options.adjacency_tolerance", "0.001")
            if number is not None:
                if not math.isfinite(number) or number <= 0:
                    ctx.error(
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
    ctx.options = opts
