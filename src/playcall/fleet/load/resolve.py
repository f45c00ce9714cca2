"""The second pass of the fleet loader: resolve what one section says about another.

:func:`resolve` takes the drafts of the first pass (:mod:`playcall.fleet.load.read`) and
checks every reference between sections, in the order of the file:

- each vehicle's playbook is loaded (once per file; its own errors come with its own
  file), and it must be for that vehicle, and the vehicle's start must lie in the
  playbook's start region;
- a team's members are vehicles of the fleet, each listed once;
- a fault strikes a vehicle of the fleet, and fails or restores a health sensor of that
  vehicle's playbook; a random fault's kinds are ``leak`` or such sensors;
- a scripted call is for a vehicle or team of the fleet, and its play is a play of each
  of their playbooks;
- the team constraints (read by :mod:`playcall.team.constraints`) name the vehicles,
  teams, regions and plays of the fleet.
"""

from __future__ import annotations

from dataclasses import dataclass

from playcall.fleet.load.context import Context
from playcall.fleet.load.read import Sections, VehicleDraft
from playcall.fleet.model import ScriptCall, VehicleSpec
from playcall.nodereader import join_path, suggest
from playcall.playbook.model import Playbook
from playcall.sim.continuous import (
    FaultSpec,
    RandomFaults,
    RegionMap,
    SimulationError,
)
from playcall.team.model import TeamConstraint


@dataclass(frozen=True, slots=True)
class Resolved:
    """What the second pass resolved: the teams (members that are vehicles), the
    faults, the scripted calls (by time) and the team constraints."""

    teams: tuple[tuple[str, tuple[str, ...]], ...]
    faults: tuple[FaultSpec, ...]
    random_faults: RandomFaults | None
    script: tuple[ScriptCall, ...]
    constraints: tuple[TeamConstraint, ...]


def resolve(ctx: Context, sections: Sections) -> Resolved:
    for draft in sections.vehicles:
        resolve_vehicle(ctx, draft)
    specs = {d.spec.id: d.spec for d in sections.vehicles}
    teams = resolve_teams(ctx, sections, list(specs))
    faults = resolve_faults(ctx, sections, specs)
    random_faults = resolve_random_faults(ctx, sections, specs)
    script = resolve_script(ctx, sections, specs, teams)
    constraints = resolve_constraints(ctx, sections, specs, teams)
    return Resolved(
        teams=tuple((team, tuple(members)) for team, members in teams.items()),
        faults=faults,
        random_faults=random_faults,
        script=script,
        constraints=constraints,
    )


def resolve_vehicle(ctx: Context, draft: VehicleDraft) -> None:
    """Load the playbook of the vehicle ``draft`` and check the vehicle against it."""
    spec, fields, path = draft.spec, draft.fields, draft.path
    if spec.playbook is None:
        return
    node, field = fields["playbook"].value, join_path(path, "playbook")
    playbook = ctx.load_playbook(spec.playbook, node, field)
    if playbook is None:
        return
    if playbook.vehicles and spec.id not in playbook.vehicles:
        ctx.error(
            node,
            field,
            "vehicle-not-in-playbook",
            f"playbook {playbook.name} ({playbook.source}) is not for vehicle {spec.id}: its "
            f"vehicles are {', '.join(playbook.vehicles)}",
            f"add {spec.id} to the playbook's `vehicles:` list, or use one of its vehicle IDs",
        )
    start = spec.start
    if start is None:
        return
    node, field = fields["start"].value, join_path(path, "start")
    try:
        regions = RegionMap.from_playbook(playbook)
    except SimulationError as error:
        ctx.error(
            node, field, "no-geometry", str(error), "give every region a polygon in the playbook"
        )
        return
    where = regions.region_at(start)
    if where != playbook.start:
        inner = regions.interior(playbook.start)
        actually = f"it is in region {where}" if where else "it is outside every region"
        ctx.error(
            node,
            field,
            "start-outside-region",
            f"the start [{start[0]:g}, {start[1]:g}] of {spec.id} is not in the playbook's start "
            f"region {playbook.start}: {actually}",
            f"move it inside {playbook.start}, e.g. start: [{inner[0]:.3g}, {inner[1]:.3g}]",
        )


def unknown_vehicle(ids: list[str], name: str) -> str:
    """The end of an ``unknown-vehicle`` message: a did-you-mean, if one is close."""
    close = suggest(name, ids)
    return f"; did you mean {close}?" if close else ""


def resolve_teams(ctx: Context, sections: Sections, ids: list[str]) -> dict[str, list[str]]:
    """Each team's members that are vehicles of the fleet, each once."""
    out: dict[str, list[str]] = {}
    for team in sections.teams:
        members: list[str] = []
        for member, node in team.members:
            if member not in ids:
                ctx.error(
                    node,
                    team.path,
                    "unknown-vehicle",
                    f"team {team.name} lists {member}, which is not a vehicle of the fleet"
                    + unknown_vehicle(ids, member),
                    f"use one of {', '.join(ids)}" if ids else "declare the vehicle first",
                )
            elif member in members:
                ctx.error(
                    node,
                    team.path,
                    "duplicate-entry",
                    f"{member} is listed twice in team {team.name}",
                    "remove one",
                )
            else:
                members.append(member)
        out[team.name] = members
    return out


def health_sensors(playbook: Playbook | None) -> tuple[str, ...] | None:
    return tuple(s.name for s in playbook.health_sensors) if playbook is not None else None


def resolve_faults(
    ctx: Context, sections: Sections, specs: dict[str, VehicleSpec]
) -> tuple[FaultSpec, ...]:
    ids = list(specs)
    out: list[FaultSpec] = []
    for draft in sections.world.faults:
        vehicle = None
        if draft.vehicle is not None:
            vehicle, node = draft.vehicle
            if vehicle not in specs:
                ctx.error(
                    node,
                    f"{draft.path}.vehicle",
                    "unknown-vehicle",
                    f"{vehicle} is not a vehicle of the fleet" + unknown_vehicle(ids, vehicle),
                    f"use one of {', '.join(ids)}",
                )
                vehicle = None
        if draft.kind is None:
            continue
        sensor = None
        if draft.sensor is not None:
            sensor, node = draft.sensor
            known = health_sensors(ctx.playbook_of(specs[vehicle])) if vehicle else None
            if known is not None and sensor not in known:
                close = suggest(sensor, known)
                ctx.error(
                    node,
                    join_path(draft.path, draft.kind),
                    "unknown-sensor",
                    f"{sensor} is not a health sensor of {vehicle}'s playbook"
                    + (f"; did you mean {close}?" if close else ""),
                    f"health sensors are: {', '.join(known) or 'none'}",
                )
                continue
        if draft.at is None or vehicle is None:
            continue
        out.append(FaultSpec(draft.at, vehicle, draft.kind, sensor, draft.rate, draft.duration))
    return tuple(out)


def resolve_random_faults(
    ctx: Context, sections: Sections, specs: dict[str, VehicleSpec]
) -> RandomFaults | None:
    draft = sections.world.random
    if draft is None:
        return None
    every = {s for spec in specs.values() for s in health_sensors(ctx.playbook_of(spec)) or ()}
    if draft.kinds is None:
        kinds = ["leak", *sorted(every)]
    else:
        kinds = []
        for kind, node in draft.kinds:
            if kind != "leak" and every and kind not in every:
                ctx.error(
                    node,
                    f"{draft.path}.kinds",
                    "unknown-sensor",
                    f"{kind} is neither 'leak' nor a health sensor of the fleet's playbooks",
                    f"use leak or one of {', '.join(sorted(every))}",
                )
                continue
            kinds.append(kind)
    return RandomFaults(draft.rate, tuple(kinds), draft.leak_rate, draft.duration, draft.seed)


def resolve_script(
    ctx: Context,
    sections: Sections,
    specs: dict[str, VehicleSpec],
    teams: dict[str, list[str]],
) -> tuple[ScriptCall, ...]:
    out: list[ScriptCall] = []
    for draft in sections.script:
        if draft.which == "vehicle":
            if draft.name not in specs:
                ctx.error(
                    draft.node,
                    f"{draft.path}.vehicle",
                    "unknown-vehicle",
                    f"{draft.name} is not a vehicle of the fleet",
                    f"use one of {', '.join(specs)}",
                )
                continue
            members = [draft.name]
        else:
            if draft.name not in teams:
                ctx.error(
                    draft.node,
                    f"{draft.path}.team",
                    "unknown-team",
                    f"{draft.name} is not a team of the fleet",
                    f"use one of {', '.join(teams) or '(declare teams first)'}",
                )
                continue
            members = teams[draft.name]
        for member in members if draft.play is not None else ():
            playbook = ctx.playbook_of(specs[member])
            if playbook is not None and draft.play not in playbook.commands:
                ctx.error(
                    draft.call,
                    f"{draft.path}.call",
                    "unknown-play",
                    f"{member}'s playbook {playbook.name} has no play {draft.play}",
                    f"its plays are: {', '.join(playbook.commands)}",
                )
                break
        if draft.at is not None:
            vehicle = draft.name if draft.which == "vehicle" else None
            team = draft.name if draft.which == "team" else None
            out.append(ScriptCall(draft.at, draft.play, vehicle, team))
    return tuple(sorted(out, key=lambda c: c.at))


def resolve_constraints(
    ctx: Context,
    sections: Sections,
    specs: dict[str, VehicleSpec],
    teams: dict[str, list[str]],
) -> tuple[TeamConstraint, ...]:
    """``constraints:``, the team constraints (read by :mod:`playcall.team.constraints`,
    docs/team.md), against the vehicles' playbooks and the teams."""
    from playcall.team.constraints import read_constraints

    playbooks = {vid: ctx.playbook_of(spec) for vid, spec in specs.items()}
    unloaded = {
        v for v, spec in specs.items() if spec.playbook is not None and playbooks[v] is None
    }
    return tuple(
        read_constraints(
            ctx, sections.constraints, ctx.text, ctx.source, playbooks, unloaded, teams
        )
    )
