"""Fuel thresholds by region: how much fuel a vehicle needs, from anywhere in a region,
to reach the charging region its fuel contingency sends it to (docs/derive.md).

The worst case is taken over every start point of the region, every chain of regions
the controller may fly home along, and every crossing point of every shared boundary,
with the legs measured exactly as the continuous simulator's router flies them
(:mod:`playcall.derive.geometry`). Findings that no threshold can work (the tank is too
small for the round trip, a play ignores the sensor, ...) are returned as
:class:`~playcall.derive.model.Problem`; inputs that cannot be derived from (no fuel
sensor, no charging region, a region without a polygon) raise
:class:`~playcall.errors.InputError`.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from playcall.derive.geometry import Array, RegionLegs, farthest_vertex, points
from playcall.derive.model import FuelArgument, FuelThresholds, Leg, Problem
from playcall.errors import Diagnostic, InputError, SourceLocation, plural
from playcall.playbook.model import (
    Contingency,
    Playbook,
    VehicleModel,
    conflicting_demands,
    may_fire_together,
)
from playcall.sim.continuous import RegionMap, Roles, SimulationError
from playcall.spec.compiler import compile_playbook

__all__ = ["DEFAULT_DT", "derive_fuel", "resolve_model"]

DEFAULT_DT = 0.1
"""The simulator's default time step: how often the fuel sensor is read."""

GRID = 60
"""A non-convex region's start points are sampled on a grid of its map's size / GRID."""

Plan = tuple[str, ...]
"""Regions to fly through in this order, then (from the last one) a fewest-hop chain."""


def resolve_model(playbook: Playbook, model: VehicleModel | None = None) -> VehicleModel:
    """The model to derive with: ``model`` if given, else the playbook's ``vehicle:``
    section over the defaults (the simulator's default world)."""
    if model is not None:
        return model
    base = VehicleModel()
    return base.overlay(playbook.vehicle) if playbook.vehicle is not None else base


def _model_where(model: VehicleModel, field: str) -> SourceLocation | None:
    """Where ``field`` of ``model`` is written (None for a model of defaults)."""
    return model.where(field) if model.locations else None


def _error(location: SourceLocation, code: str, message: str, fix: str) -> InputError:
    return InputError([Diagnostic(location, message, fix, code)])


def _fuel_sensor(playbook: Playbook, model: VehicleModel, roles: Roles) -> str:
    health = [s.name for s in playbook.health_sensors]
    if model.fuel_sensor is not None:
        return model.fuel_sensor
    for name in roles.fuel:
        if name in health:
            return name
    raise _error(
        playbook.where("sensors"),
        "no-fuel-sensor",
        f"playbook {playbook.name} has no fuel sensor: no health sensor is named "
        f"{' or '.join(roles.fuel)}"
        + (f" (its health sensors are {', '.join(health)})" if health else ""),
        "name the health sensor the thresholds are for in the vehicle model, e.g. "
        f"vehicle: {{fuel_sensor: {health[0] if health else 'Fuel'}}}",
    )


def _charging(playbook: Playbook, model: VehicleModel, sensor: str) -> tuple[Contingency, str]:
    """The contingency that sends the vehicle to charge when ``sensor`` fails, and its
    region."""
    triggered = [c for c in playbook.contingencies if sensor in c.health_false]
    if not triggered:
        example = next((r.name for r in playbook.regions if r.name != playbook.hub), "<region>")
        raise _error(
            replace(playbook.where("contingencies"), field="contingencies"),
            "no-charging-region",
            f"no contingency of playbook {playbook.name} reacts to {sensor} failing, so "
            "there is no charging region to derive fuel thresholds for",
            f"add a contingency: contingencies: [{{health_false: [{sensor}], "
            f"behavior: Refuel, region: {example}}}]",
        )
    if model.charging_region is not None:
        chosen = [c for c in triggered if c.region == model.charging_region]
        if not chosen:
            regions = sorted({c.region for c in triggered if c.region})
            raise _error(
                model.where("charging_region"),
                "charging-region-mismatch",
                f"charging_region is {model.charging_region}, but the contingencies for "
                f"{sensor} send the vehicle to " + (", ".join(regions) if regions else "no region"),
                f"write charging_region: {regions[0]}"
                if regions
                else "give the contingency a region",
            )
        triggered = chosen
    unconditional = [c for c in triggered if not c.health_true] or triggered
    contingency = unconditional[0]
    targets = {c.region for c in unconditional}
    if len(targets) > 1:
        names = sorted(r or "anywhere" for r in targets)
        raise _error(
            contingency.where("region"),
            "ambiguous-charging-region",
            f"the contingencies for {sensor} send the vehicle to different regions "
            f"({', '.join(names)})",
            "name the one the thresholds are for: vehicle: {charging_region: "
            f"{next(r for r in names if r != 'anywhere')}}}",
        )
    if contingency.region is None:
        raise _error(
            contingency.where("region"),
            "no-charging-region",
            f"{contingency.title} restores {sensor} with {contingency.behavior} but names no "
            "region, so there is no charging region to reach",
            "give it the region where the vehicle refuels, e.g. region: "
            + next((r.name for r in playbook.regions if r.name != playbook.hub), "<region>"),
        )
    return contingency, contingency.region


def _region_map(playbook: Playbook) -> RegionMap:
    try:
        return RegionMap.from_playbook(playbook)
    except SimulationError as error:
        missing = next(
            (r for r in playbook.regions if not r.polygon and r.name != playbook.hub), None
        )
        location = missing.where("polygon") if missing else playbook.where("regions")
        raise _error(
            location,
            "missing-polygon",
            f"{error}; fuel thresholds are computed from the regions' geometry",
            "give the region a polygon: polygon: [[x1, y1], [x2, y2], [x3, y3], ...]",
        ) from None


@dataclass(slots=True)
class _Crossing:
    exit: Array  # waypoints in the region left, one per crossing point
    entry: Array  # waypoints in the region entered
    hop: Array  # straight lengths exit -> entry


@dataclass(slots=True)
class _Best:
    values: Array
    # per row: (next region, the plan after it, column of its crossing), None at the end
    choice: list[tuple[str, Plan, int] | None] = field(default_factory=list)


class _Worst:
    """The longest route from a set of points home, over every allowed chain and
    crossing (a dynamic programme over the crossings; see docs/derive.md)."""

    def __init__(
        self,
        regions: RegionMap,
        home: str,
        hops: Mapping[str, int],
        neighbours: Mapping[str, tuple[str, ...]],
        per_crossing: float,
    ) -> None:
        self.regions = regions
        self.home = home
        self.hops = hops
        self.neighbours = neighbours
        self.per_crossing = per_crossing
        self._legs: dict[str, RegionLegs] = {}
        self._crossings: dict[tuple[str, str], _Crossing] = {}
        self._memo: dict[tuple[Plan, str], _Best] = {}

    def legs(self, region: str) -> RegionLegs:
        if region not in self._legs:
            self._legs[region] = RegionLegs(self.regions, region)
        return self._legs[region]

    def crossing(self, a: str, b: str) -> _Crossing:
        key = (a, b)
        if key not in self._crossings:
            samples = self.regions.crossings(a, b)
            exit_ = points([self.regions.inside_near(a, c) for c in samples])
            entry = points([self.regions.inside_near(b, c) for c in samples])
            hop = np.sqrt(((exit_ - entry) ** 2).sum(axis=1)) if len(samples) else np.zeros(0)
            self._crossings[key] = _Crossing(exit_, entry, hop)
        return self._crossings[key]

    def successors(self, region: str) -> tuple[str, ...]:
        level = self.hops.get(region)
        if level is None:
            return ()
        return tuple(n for n in self.neighbours[region] if self.hops.get(n) == level - 1)

    def options(self, plan: Plan) -> list[tuple[str, Plan]]:
        if len(plan) > 1:
            return [(plan[1], plan[1:])]
        return [(n, (n,)) for n in self.successors(plan[0])]

    def best(self, plan: Plan, starts: Array) -> _Best:
        """For each start point (in ``plan[0]``, on the router's shrunk region): the
        longest route along ``plan`` home, and the first choice on it."""
        region = plan[0]
        count = len(starts)
        if plan == (self.home,):
            return _Best(np.zeros(count), [None] * count)
        values = np.full(count, -np.inf)
        choice: list[tuple[str, Plan, int] | None] = [None] * count
        for nxt, rest in self.options(plan):
            crossing = self.crossing(region, nxt)
            if not len(crossing.hop):
                continue
            tail = self.entered(rest, region).values
            inside = self.legs(region).lengths(starts, crossing.exit)
            total = inside + (crossing.hop + self.per_crossing + tail)[None, :]
            column = total.argmax(axis=1)
            best = total[np.arange(count), column]
            for row in np.flatnonzero(best > values):
                values[row] = best[row]
                choice[row] = (nxt, rest, int(column[row]))
        return _Best(values, choice)

    def entered(self, plan: Plan, came_from: str) -> _Best:
        """:meth:`best` for the waypoints where a route from ``came_from`` enters
        ``plan[0]``."""
        key = (plan, came_from)
        if key not in self._memo:
            self._memo[key] = self.best(plan, self.crossing(came_from, plan[0]).entry)
        return self._memo[key]

    def trace(self, plan: Plan, start: Array, row: int, best: _Best) -> list[Leg]:
        """The legs of the route chosen for ``start[row]``."""
        legs: list[Leg] = []
        here: Array = start[row : row + 1]
        region, current = plan[0], best
        index = row
        while True:
            picked = current.choice[index]
            if picked is None:
                break
            nxt, rest, column = picked
            crossing = self.crossing(region, nxt)
            end = crossing.exit[column : column + 1]
            length = float(self.legs(region).lengths(here, end)[0, 0])
            hop = float(crossing.hop[column])
            legs.append(Leg(region, _point(here[0]), _point(end[0]), length, nxt, hop))
            current = self.entered(rest, region)
            here = crossing.entry[column : column + 1]
            index = column
            region = rest[0]
        return legs


def _point(row: Array) -> tuple[float, float]:
    return (float(row[0]), float(row[1]))


def _bfs(start: str, neighbours: Mapping[str, tuple[str, ...]]) -> dict[str, int]:
    hops = {start: 0}
    queue = deque([start])
    while queue:
        here = queue.popleft()
        for nxt in neighbours[here]:
            if nxt not in hops:
                hops[nxt] = hops[here] + 1
                queue.append(nxt)
    return hops


def _plans(region: str, worst: _Worst, home: str) -> list[Plan]:
    """The chains a vehicle in ``region`` may fly home along: a fewest-hop chain from
    it, or, when its controller is one region ahead of it (it was flying to a
    neighbour B), first to a region the controller moves to from B and on from there."""
    plans: list[Plan] = [(region,)]
    near = worst.neighbours[region]
    for belief in near:
        targets = (home,) if belief == home else worst.successors(belief)
        for target in targets:
            if target == region:
                continue  # the controller moves to where the vehicle is: it settles
            if target in near:
                if target not in worst.successors(region):
                    plans.append((region, target))
                continue
            for middle in near:
                if target in worst.neighbours[middle]:
                    plans.append((region, middle, target))
    return list(dict.fromkeys(plans))


def derive_fuel(
    playbook: Playbook,
    model: VehicleModel | None = None,
    *,
    dt: float = DEFAULT_DT,
    roles: Roles | None = None,
) -> FuelThresholds:
    """Derive the fuel thresholds of ``playbook`` for ``model`` (default: the playbook's
    ``vehicle:`` section over the simulator's defaults) with the fuel sensor read every
    ``dt`` seconds. Raises :class:`InputError` when there is nothing to derive from."""
    model = resolve_model(playbook, model)
    roles = roles or Roles()
    sensor = _fuel_sensor(playbook, model, roles)
    contingency, home = _charging(playbook, model, sensor)
    regions = _region_map(playbook)
    problems: list[Problem] = []
    notes: list[str] = []

    # the plays and contingencies must leave the vehicle free to fly home
    for play in playbook.plays:
        if sensor not in play.health:
            problems.append(
                Problem(
                    "play-ignores-sensor",
                    None,
                    f"play {play.command} does not list {sensor} in its health sensors: "
                    f"while {sensor} reads false the controller may go on with the play "
                    "instead of flying home, so no threshold bounds the flight",
                    "add it to its health list: health: "
                    f"[{', '.join((*play.health, sensor))}]",
                    play.where("health"),
                )
            )
    for other in playbook.contingencies:
        if other is contingency:
            continue
        conflict = conflicting_demands(contingency, other)
        masked = contingency in playbook.masking(other)
        if may_fire_together(contingency, other) and conflict and not masked:
            problems.append(
                Problem(
                    "competing-contingency",
                    None,
                    f"{other.title} ({other.trigger_text}: {other.demand_text}) can fire "
                    f"together with {contingency.title} and demands {conflict}, without a "
                    f"lower priority: with both triggered the vehicle need not fly home",
                    f"give {contingency.title} a higher priority than {other.title} "
                    "(priority: on both; the higher wins)",
                    other.where(""),
                )
            )
    if contingency.behavior not in roles.refuel:
        problems.append(
            Problem(
                "not-refuelling",
                home,
                f"{contingency.title} runs {contingency.behavior}, which does not refuel the "
                f"vehicle (the refuelling behaviors are {', '.join(roles.refuel)}), so "
                f"{sensor} never reads true again",
                "use a refuelling behavior, or list it in the fleet's world.roles.refuel",
                contingency.where("behavior"),
            )
        )
    net = model.refuel_rate - model.burn_of(contingency.behavior)
    if net <= 0:
        problems.append(
            Problem(
                "refuel-too-slow",
                home,
                f"refuelling adds {model.refuel_rate:g}/s but {contingency.behavior} burns "
                f"{model.burn_of(contingency.behavior):g}/s: the tank never fills and "
                f"{sensor} never reads true again",
                f"raise refuel_rate above {model.burn_of(contingency.behavior):g}",
                _model_where(model, "refuel_rate"),
            )
        )

    # the map: crossable neighbours, hops home, what the vehicle can reach
    neighbours = {
        name: tuple(
            n
            for n in regions.neighbours.get(name, ())
            if n in regions.areas and regions.crossings(name, n)
        )
        for name in regions.areas
    }
    hops = _bfs(home, neighbours)
    reachable = _bfs(playbook.start, neighbours) if playbook.start in neighbours else {}
    unreachable = tuple(n for n in regions.areas if n not in reachable)
    band = max((RegionLegs(regions, n).band for n in regions.areas), default=0.0)
    per_crossing = 2.0 * (model.speed * dt + band)
    worst = _Worst(regions, home, hops, neighbours, per_crossing)
    spacing = regions.size / GRID
    burn = model.fuel_burn  # flying home: every play's behaviors are off (checked above)
    per_unit = burn / model.speed * (1.0 + model.margin)
    lag = model.max_burn * dt + 2.0 * burn * dt

    # the flight out of the charging region (for the round trip)
    home_legs = worst.legs(home)
    home_starts = home_legs.starts(spacing)
    out_of_home = 0.0
    for nxt in neighbours[home]:
        crossing = worst.crossing(home, nxt)
        if len(crossing.hop):
            inside = home_legs.lengths(home_starts.points, crossing.exit)
            out_of_home = max(out_of_home, float(inside.max()))
    out_of_home += home_legs.band + home_starts.slack

    work: dict[str, list[str]] = {}
    work_burn: dict[str, float] = {}
    for play in playbook.plays:
        for behavior, region in (
            (play.behavior_1, play.region_1),
            (play.behavior_2, play.region_2),
        ):
            if behavior and region:
                work.setdefault(region, [])
                if play.command not in work[region]:
                    work[region].append(play.command)
                work_burn[region] = max(work_burn.get(region, 0.0), model.burn_of(behavior))

    arguments: list[FuelArgument] = []
    for name in regions.areas:
        if name not in reachable:
            continue
        legs_here = worst.legs(name)
        far, shortest = farthest_vertex(regions.areas[name], regions.areas[home])
        shortest = max(0.0, shortest)
        if name == home:
            chain: tuple[str, ...] = (home,)
            legs: list[Leg] = []
            route = band_here = sampling = 0.0
            crossings = 0
        else:
            if name not in hops:
                problems.append(
                    Problem(
                        "no-route",
                        name,
                        f"no chain of neighbouring regions leads from {name} to the charging "
                        f"region {home}: no fuel threshold can bring the vehicle home from it",
                        f"make {name} a neighbour of a region that leads to {home} "
                        "(adjacency), or give the vehicle a charging region it can reach",
                        playbook.region(name).where(""),
                    )
                )
                continue
            starts = legs_here.starts(spacing)
            top = -math.inf
            chosen: tuple[Plan, int, _Best] | None = None
            for plan in _plans(name, worst, home):
                best = worst.best(plan, starts.points)
                row = int(np.argmax(best.values))
                if best.values[row] > top:
                    top = float(best.values[row])
                    chosen = (plan, row, best)
            if chosen is None or not math.isfinite(top):  # pragma: no cover - hops say it exists
                continue
            plan, row, best = chosen
            legs = worst.trace(plan, starts.points, row, best)
            chain = (name, *(leg.into for leg in legs if leg.into))
            crossings = len(legs)
            route = sum(leg.length + leg.hop for leg in legs)
            band_here, sampling = legs_here.band, starts.slack
        allowance = crossings * per_crossing
        length = route + band_here + sampling + allowance
        flight = length * per_unit
        threshold = flight + lag
        outbound = (length + (out_of_home if name != home else 0.0)) * per_unit
        arrival = model.fuel_capacity - outbound
        plays = tuple(work.get(name, ()))
        rate = work_burn.get(name)
        endurance: float | None = None
        if plays and rate is not None:
            endurance = (arrival - threshold) / rate if rate > 0 else None  # None: unbounded
        argument = FuelArgument(
            region=name,
            chain=chain,
            legs=tuple(legs),
            route=route,
            band=band_here,
            sampling=sampling,
            crossings=crossings,
            allowance=allowance,
            length=length,
            margin=model.margin,
            speed=model.speed,
            burn=burn,
            flight=flight,
            lag=lag,
            threshold=threshold,
            shortest=shortest,
            shortest_from=far,
            necessary=shortest / model.speed * burn,
            outbound=outbound,
            arrival=arrival,
            capacity=model.fuel_capacity,
            plays=plays,
            work_burn=rate if plays else None,
            endurance=endurance,
        )
        arguments.append(argument)
        if name != home and arrival <= threshold:
            needed = threshold + outbound
            least = 2 * shortest / model.speed * burn
            surely = (
                f"; even the shortest round trip to {name} and back needs {least:.2f}"
                if least >= model.fuel_capacity
                else ""
            )
            problems.append(
                Problem(
                    "capacity-too-small",
                    name,
                    f"{sensor} cannot work in {name}: to come home from anywhere in {name} the "
                    f"threshold must be {threshold:.2f} (route {' -> '.join(chain)}, at most "
                    f"{length:.2f} long), but the flight out from {home} takes up to "
                    f"{outbound:.2f}, so a full tank of {model.fuel_capacity:g} arrives with "
                    f"as little as {arrival:.2f}: the vehicle would turn back on arrival" + surely,
                    f"a tank of more than {needed:.2f} (fuel_capacity), a lower burn or "
                    f"higher speed, or a charging region nearer {name}",
                    _model_where(model, "fuel_capacity"),
                )
            )

    # what the derivation assumes beyond the model
    spec = compile_playbook(playbook)
    waiting = [f for f in spec.env_liveness if f.label != f"sensor:{sensor}:restored_by"]
    if waiting:
        described = "; ".join(
            f.provenance[0].describe() if f.provenance else f.label for f in waiting
        )
        notes.append(
            f"the playbook assumes {plural(len(waiting), 'environment liveness goal')} "
            f"({described}): while one is false the "
            "controller may hold the vehicle where it is; the thresholds do not cover waiting"
        )
    if unreachable:
        notes.append(
            f"{', '.join(unreachable)} cannot be reached from the start region "
            f"{playbook.start}: no threshold is needed there"
        )
    return FuelThresholds(
        playbook=playbook.name,
        source=playbook.source,
        sensor=sensor,
        charging_region=home,
        charging_behavior=contingency.behavior,
        contingency=contingency.label,
        model=model,
        dt=dt,
        arguments=tuple(arguments),
        problems=tuple(problems),
        notes=tuple(notes),
        unreachable=unreachable,
    )
