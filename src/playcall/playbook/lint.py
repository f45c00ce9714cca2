"""The third pass of the playbook loader: lint what was read and resolved.

:func:`lint` only warns (``Diagnostic.severity`` "warning", in ``Playbook.warnings``):
options that have no effect with the other settings, polygons that overlap where they
are only drawn, an explicit adjacency that disagrees with the polygons, regions that
cannot be reached from the start region, and behaviors and sensors that nothing uses.
"""

from __future__ import annotations

from collections import deque

from yaml.nodes import Node

from playcall.playbook.context import Context, load_geometry
from playcall.playbook.model import AdjacencyMode
from playcall.playbook.resolve import Resolved


def lint(ctx: Context, resolved: Resolved) -> None:
    """The third pass: every warning that needs the whole playbook."""
    unused_options(ctx, resolved.mode)
    if resolved.mode != "geometry":
        drawn_overlaps(ctx, resolved.mode, resolved.hub)
    if resolved.mode == "explicit":
        adjacency_against_polygons(ctx, resolved.hub)
    neighbours, start = resolved.neighbours, resolved.start
    if neighbours is not None and start is not None and start in neighbours:
        reachability(ctx, neighbours, start)
    unused_entries(ctx)


def unused_options(ctx: Context, mode: AdjacencyMode) -> None:
    """Warn of the options that have no effect with the other settings."""
    if ctx.options.adjacency_tolerance is not None and mode != "geometry":
        ctx.warn(
            ctx.option_locations["adjacency_tolerance"],
            "options.adjacency_tolerance",
            "unused-option",
            "options.adjacency_tolerance has an effect only with adjacency: geometry",
            "remove it, or set adjacency: geometry",
        )
    if "idle_behavior" in ctx.option_locations and not ctx.options.exclusive_behaviors:
        ctx.warn(
            ctx.option_locations["idle_behavior"],
            "options.idle_behavior",
            "unused-option",
            "options.idle_behavior has an effect only with exclusive_behaviors: true",
            "remove it, or set options.exclusive_behaviors: true",
        )


def drawn_overlaps(ctx: Context, mode: AdjacencyMode, hub: str | None) -> None:
    """Warn of overlapping polygons where they are only drawn (star or explicit
    adjacency; with adjacency: geometry an overlap is an error of the second pass)."""
    drawn = {n: r.polygon for n, r in ctx.regions.items() if r.polygon is not None}
    for overlap in load_geometry().overlapping_pairs(drawn, hub):
        ctx.warn(
            ctx.region_polygon_nodes[overlap.second],
            f"regions.{overlap.second}.polygon",
            "overlapping-polygons",
            f"the polygons of {overlap.first} and {overlap.second} overlap; with "
            f"adjacency: {mode} polygons are only drawn, but regions are meant to be "
            "mutually exclusive",
            "draw them side by side (only the hub's polygon may surround other regions)",
        )


def adjacency_against_polygons(ctx: Context, hub: str | None) -> None:
    """Warn where an explicit adjacency and the regions' polygons disagree: a listed
    pair whose polygons do not touch, an unlisted pair whose polygons share a border.
    Only drawn regions are compared; the hub ("everything else") only when every
    other region is drawn."""
    if ctx.adjacency_entries is None or ctx.bad_polygons:
        return
    mapping_node, key_nodes, listed = ctx.adjacency_entries
    drawn = {n: r.polygon for n, r in ctx.regions.items() if r.polygon is not None}
    if len(drawn) < 2:
        return
    whole = hub is not None and all(n in drawn for n in ctx.regions if n != hub)
    if not whole:
        drawn.pop(hub or "", None)
    found = load_geometry().contacts(drawn, hub if whole else None)
    order = list(ctx.regions)
    lines = {pair: item.start_mark.line + 1 for pair, (item, _) in listed.items()}
    for (a, b), (item, item_path) in listed.items():
        pair = frozenset((a, b))
        if pair not in found.apart or order.index(a) > order.index(b):
            continue
        ctx.warn(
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
        ctx.warn(
            where,
            path,
            "touching-not-adjacent",
            f"the polygons of {a} and {b} share a border (length {length:.6g}), but "
            f"adjacency does not list them as neighbours",
            f"if the vehicle can cross it, add {other} to adjacency.{owner} and {owner} "
            f"to adjacency.{other}; if not, draw the polygons apart (adjacency: geometry "
            "derives the map from the polygons)",
        )


def reachability(ctx: Context, neighbours: dict[str, list[str]], start: str) -> None:
    seen = {start}
    queue = deque([start])
    while queue:
        for nxt in neighbours.get(queue.popleft(), []):
            if nxt not in seen:
                seen.add(nxt)
                queue.append(nxt)
    for name, region in ctx.regions.items():
        if name not in seen:
            ctx.warn(
                region.where(""),
                f"regions.{name}",
                "unreachable-region",
                f"region {name} cannot be reached from the start region {start}",
                f"add {name} to the neighbours of a reachable region, or remove it",
            )


def unused_entries(ctx: Context) -> None:
    """Warn of every behavior and sensor that nothing uses."""
    for name, behavior in ctx.behaviors.items():
        if name not in ctx.used_behaviors:
            ctx.warn(
                behavior.where(""),
                f"behaviors.{name}",
                "unused-behavior",
                f"behavior {name} is not used by any play, contingency, sensor or formula",
                "use it in a play or remove it",
            )
    for name, draft in ctx.sensors.items():
        if name not in ctx.used_sensors:
            ctx.warn(
                draft.locations[0][1],
                f"sensors.{name}",
                "unused-sensor",
                f"sensor {name} is not used by any play, contingency or formula",
                "use it in a play (mission_sensor or health) or remove it",
            )
