"""The second pass, for the play tables: plays and contingencies.

A play's or a contingency's body is made of references (behaviors, regions, health and
mission sensors) to what the first pass declared; :func:`read_play` and
:func:`read_contingencies` read each body and resolve its references through the
:class:`~playcall.playbook.context.Context`, then check what only the whole table shows
(the counters of ``confirm:`` and ``hold:``, equal priorities that would order nothing).
"""

from __future__ import annotations

from collections.abc import Sequence

from yaml.nodes import Node, ScalarNode, SequenceNode

from playcall.errors import SourceLocation
from playcall.nodereader import Entry, describe, is_null, join_path, plain_int, quoted_integer
from playcall.playbook.context import CONTINGENCY_KEYS, PLAY_KEYS, Context, prefixed
from playcall.playbook.model import (
    Contingency,
    Play,
    Sensor,
    SensorLiteral,
    confirm_counter,
    conflicting_demands,
    hold_counter,
    may_fire_together,
)

_NEGATIONS = ("!", "¬", "~")


def read_play(ctx: Context, command: str, entry: Entry) -> Play | None:
    path = f"plays.{command}"
    owner = ctx.loc(entry.key_node, path)
    body = ctx.mapping(
        entry.value,
        path,
        f"play {command}",
        ctx.example_play(),
    )
    if body is None:
        return None
    ctx.check_keys(body, PLAY_KEYS, path, f"play {command}")
    locations: list[tuple[str, SourceLocation]] = [("", owner)]
    for key, e in body.items():
        if key in PLAY_KEYS:
            locations.append((key, ctx.loc(e.value, join_path(path, key))))

    def present(key: str) -> Node | None:
        e = body.get(key)
        return None if e is None or is_null(e.value) else e.value

    behavior_1: str | None = None
    if (node := present("behavior_1")) is not None:
        behavior_1 = ctx.ref(node, f"{path}.behavior_1", "behavior", "behavior_1")
    elif "behavior_1" in body:
        ctx.wrong_type(
            body["behavior_1"].value,
            f"{path}.behavior_1",
            "behavior_1",
            "name",
            ctx.example("behavior"),
        )
    else:
        ctx.missing(owner, path, f"play {command}", "behavior_1", ctx.example("behavior"))

    health: tuple[str, ...] | None = None
    if "health" in body:
        hnode = body["health"].value
        health = ctx.health_list(hnode, f"{path}.health", "health", null_ok=False)
        if isinstance(hnode, SequenceNode):
            for i, item in enumerate(hnode.value):
                locations.append((f"health[{i}]", ctx.loc(item, f"{path}.health[{i}]")))
    else:
        ctx.missing(
            owner,
            path,
            f"play {command}",
            "health",
            f"[{ctx.example('health-sensor', 2)}]  (or [] if the play needs no health "
            "sensor)",
        )

    region_1 = region_2 = behavior_2 = None
    if (node := present("region_1")) is not None:
        region_1 = ctx.ref(node, f"{path}.region_1", "region", "region_1")
    if (node := present("region_2")) is not None:
        region_2 = ctx.ref(node, f"{path}.region_2", "region", "region_2")
    b2_node = present("behavior_2")
    if b2_node is not None:
        behavior_2 = ctx.ref(b2_node, f"{path}.behavior_2", "behavior", "behavior_2")

    mission: SensorLiteral | None = None
    ms_node = present("mission_sensor")
    if ms_node is not None:
        mission = mission_literal(ctx, ms_node, f"{path}.mission_sensor")
    if ms_node is not None and b2_node is None:
        ctx.error(
            ms_node,
            f"{path}.mission_sensor",
            "missing-behavior-2",
            f"play {command} has a mission_sensor but no behavior_2: the mission sensor "
            "switches the play from behavior_1 to behavior_2",
            "add 'behavior_2: <behavior>' to the play, or remove mission_sensor",
        )
    if b2_node is not None and ms_node is None:
        ctx.error(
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
        ctx.error(
            r2_node,
            f"{path}.region_2",
            "region-2-without-behavior-2",
            f"play {command} has a region_2 but no behavior_2: region_2 is where "
            "behavior_2 is performed",
            "add behavior_2 and mission_sensor, or remove region_2",
        )

    confirm: int | None = None
    if (c_node := present("confirm")) is not None:
        confirm = ctx.steps_count(c_node, f"{path}.confirm", "confirm", f"play {command}")
        if confirm is not None and ms_node is None:
            ctx.error(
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
            ctx.string(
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


def mission_literal(ctx: Context, node: Node, path: str) -> SensorLiteral | None:
    text = ctx.string(node, path, "mission_sensor", ctx.example("mission-sensor"))
    if text is None:
        return None
    raw = text.strip()
    positive = True
    while raw[:1] in _NEGATIONS and raw:
        positive = not positive
        raw = raw[1:].strip()
    if not raw:
        ctx.error(
            node,
            path,
            "invalid-value",
            f"mission_sensor '{text}' names no sensor",
            f'write a mission sensor, e.g. {ctx.example("mission-sensor")} or '
            f'"!{ctx.example("mission-sensor")}"',
        )
        return None
    name = ctx.sensor_name(node, path, raw, "mission", "mission_sensor")
    if name is None:
        return None
    return SensorLiteral(name, positive)


def counter_names(ctx: Context, plays: Sequence[Play], sensors: Sequence[Sensor]) -> None:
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
        kind = ctx.kind_of(name)
        if kind is None:
            continue
        decl = next(d for d in ctx.declarations if d.name == name)
        ctx.error(
            where,
            where.field,
            "duplicate-name",
            f"{key} counts with a specification variable named '{name}', but '{name}' is "
            f"declared as a {kind} at line {decl.location.line}",
            f"rename the {kind}, e.g. '{prefixed(name, kind)}'",
        )


def read_contingencies(ctx: Context, node: Node) -> list[Contingency]:
    items = ctx.seq(
        node,
        "contingencies",
        "contingencies",
        f"[{ctx.example_contingency()}]",
        null_ok=True,
    )
    if items is None:
        return []
    out: list[Contingency] = []
    labels: dict[str, Node] = {}
    priority_nodes: dict[int, Node] = {}
    for index, item in enumerate(items):
        path = f"contingencies[{index}]"
        body = ctx.mapping(
            item,
            path,
            f"contingency {index + 1}",
            ctx.example_contingency(),
        )
        if body is None:
            continue
        ctx.check_keys(body, CONTINGENCY_KEYS, path, f"contingency {index + 1}")
        owner = ctx.loc(item, path)
        locations: list[tuple[str, SourceLocation]] = [("", owner)]
        for key, e in body.items():
            if key in CONTINGENCY_KEYS:
                locations.append((key, ctx.loc(e.value, f"{path}.{key}")))
        label = f"contingency {index + 1}"
        name = ""
        if "name" in body:
            name = (
                ctx.string(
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
                    ctx.warn(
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
            behavior = ctx.ref(
                body["behavior"].value,
                f"{path}.behavior",
                "behavior",
                "the contingency behavior",
            )
        else:
            ctx.missing(owner, path, label, "behavior", "Refuel")
        lists: dict[str, tuple[str, ...] | None] = {}
        for key in ("health_false", "health_true"):
            lists[key] = ()
            if key in body:
                lists[key] = ctx.health_list(
                    body[key].value, f"{path}.{key}", key, null_ok=True
                )
        hf, ht = lists["health_false"], lists["health_true"]
        if hf is not None and ht is not None:
            if not hf and not ht:
                ctx.error(
                    owner,
                    path,
                    "empty-contingency",
                    f"{label} lists no health sensor: it would say nothing about when "
                    "to perform its behavior",
                    "list the sensors whose failure triggers it, e.g. health_false: "
                    f"[{ctx.example('health-sensor')}]",
                )
            ht_node = body["health_true"].value if "health_true" in body else None
            for sensor in hf:
                if sensor in ht and isinstance(ht_node, SequenceNode):
                    i = next(
                        i
                        for i, n in enumerate(ht_node.value)
                        if isinstance(n, ScalarNode) and n.value == sensor
                    )
                    ctx.error(
                        ht_node.value[i],
                        f"{path}.health_true[{i}]",
                        "health-conflict",
                        f"'{sensor}' is in both health_false and health_true of {label}: "
                        "the contingency could never apply",
                        f"remove '{sensor}' from one of the two lists",
                    )
        region: str | None = None
        if "region" in body and not is_null(body["region"].value):
            region = ctx.ref(
                body["region"].value, f"{path}.region", "region", "the contingency region"
            )
        priority: int | None = None
        if "priority" in body and not is_null(body["priority"].value):
            priority = _priority(ctx, body["priority"].value, f"{path}.priority", label)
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
    equal_priorities(ctx, out, priority_nodes)
    return out


def _priority(ctx: Context, node: Node, path: str, label: str) -> int | None:
    """A contingency's ``priority:``, an integer (YAML's booleans are not)."""
    value = plain_int(node)
    if value is not None:
        return value
    if (digits := quoted_integer(node)) is not None:
        fix = f"write it without quotes: priority: {digits}"
    else:
        fix = "write a whole number, e.g. priority: 1 (the higher priority wins)"
    ctx.error(
        node,
        path,
        "wrong-type",
        f"the priority of {label} must be an integer, not {describe(node)}",
        fix,
    )
    return None


def equal_priorities(
    ctx: Context, contingencies: Sequence[Contingency], nodes: dict[int, Node]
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
            ctx.error(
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
