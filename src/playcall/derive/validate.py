"""Check derived fuel thresholds in the continuous simulator: a Monte Carlo of random
play calls and faults (docs/derive.md, "Validation").

Each run flies every vehicle for ``duration`` simulated seconds; the operator calls a
random play (or cancels) on each vehicle at random intervals, and faults strike at
random: the fuel sensor fails (with per-region thresholds the tank drops to the
threshold in force, where the vehicle is: the case a threshold must survive) and the
other health sensors fail for a while. Everything is seeded: the same arguments give the
same flights. The result records, per vehicle and run, the lowest fuel and whether and
when the tank ran dry.
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from dataclasses import dataclass, replace

from playcall.controller.symbolic import AnyController
from playcall.playbook.model import Playbook, VehicleModel
from playcall.sim.continuous import (
    ContinuousVehicle,
    RandomFaults,
    RegionMap,
    WorldSettings,
)

__all__ = ["Flight", "MonteCarlo", "monte_carlo"]

Point = tuple[float, float]

DRY = 1e-9
"""A tank at or below this is empty."""


@dataclass(frozen=True, slots=True)
class Flight:
    """One vehicle in one run: its lowest fuel (when, where), how often the fuel sensor
    turned false, and when the tank first ran dry (None: never)."""

    run: int
    vehicle: str
    lowest: float
    lowest_time: float
    lowest_position: Point
    lowest_region: str | None
    trips: int
    dry_at: float | None

    @property
    def dry(self) -> bool:
        return self.dry_at is not None


@dataclass(frozen=True, slots=True)
class MonteCarlo:
    """Every flight of a Monte Carlo, with its parameters and the number of calls and
    faults it made."""

    runs: int
    duration: float
    dt: float
    seed: int
    flights: tuple[Flight, ...]
    calls: int
    faults: int

    @property
    def dry(self) -> tuple[Flight, ...]:
        """The flights whose tank ran dry."""
        return tuple(f for f in self.flights if f.dry)

    @property
    def lowest(self) -> Flight:
        """The flight that came closest to running dry."""
        return min(self.flights, key=lambda f: (f.lowest, f.run, f.vehicle))

    @property
    def trips(self) -> int:
        return sum(f.trips for f in self.flights)


def monte_carlo(
    playbook: Playbook,
    controller: AnyController,
    vehicles: Sequence[tuple[str, Point, VehicleModel | None]],
    *,
    world: WorldSettings | None = None,
    runs: int = 10,
    duration: float = 300.0,
    seed: int = 0,
    call_every: tuple[float, float] = (10.0, 40.0),
    fault_rate: float = 1 / 40,
    fault_kinds: Sequence[str] | None = None,
    fault_for: float = 15.0,
) -> MonteCarlo:
    """Fly ``vehicles`` (id, start, model; None: the playbook's ``vehicle:`` section over
    ``world``'s parameters, as a fleet flies it) with ``controller`` in ``playbook``'s map for
    ``runs`` runs of ``duration`` seconds. Calls come every ``call_every`` seconds (a
    uniform draw) per vehicle; each vehicle gets a fault with probability ``fault_rate``
    per second, one of ``fault_kinds`` (default: every health sensor), lasting
    ``fault_for`` seconds (a fuel fault lasts until the vehicle refuels). ``world``
    gives the time step, targets and roles (its scheduled faults are dropped)."""
    base = world or WorldSettings()
    regions = RegionMap.from_playbook(playbook)
    tasks = {b.name: b.task for b in playbook.behaviors}
    kinds = tuple(fault_kinds) if fault_kinds is not None else tuple(
        s.name for s in playbook.health_sensors
    )
    plays: list[str | None] = [*playbook.commands, None]
    flights: list[Flight] = []
    calls = faults = 0
    for run in range(runs):
        rng = random.Random(f"{seed}/{run}")
        settings = replace(
            base,
            faults=(),
            seed=seed * 1000 + run,
            random_faults=RandomFaults(
                rate=fault_rate,
                kinds=kinds,
                duration=fault_for,
                seed=seed * 1000 + run,
            )
            if kinds and fault_rate > 0
            else None,
        )
        fleet = [
            ContinuousVehicle(
                vid, controller, regions, settings, start, behaviors_tasks=tasks, model=model
            )
            for vid, start, model in vehicles
        ]
        schedule: list[tuple[float, int, str | None]] = []
        for index, _vehicle in enumerate(fleet):
            at = rng.uniform(0.0, call_every[0])
            while at < duration:
                schedule.append((round(at, 1), index, rng.choice(plays)))
                at += rng.uniform(*call_every)
        schedule.sort(key=lambda c: (c[0], c[1]))
        calls += len(schedule)
        for vehicle in fleet:
            vehicle.reset()
        lowest = [(v.body.fuel, 0.0, v.body.position, v.region) for v in fleet]
        trips = [0] * len(fleet)
        dry: list[float | None] = [None] * len(fleet)
        ok = [v.body.fuel_ok for v in fleet]
        ticks = round(duration / settings.dt)
        pending = 0
        for tick in range(ticks):
            now = round(tick * settings.dt, 9)
            while pending < len(schedule) and schedule[pending][0] <= now + 1e-9:
                _, index, play = schedule[pending]
                pending += 1
                fleet[index].call(play)
            for index, vehicle in enumerate(fleet):
                result = vehicle.tick()
                faults += len(result.faults)
                body = vehicle.body
                if body.fuel < lowest[index][0]:
                    lowest[index] = (body.fuel, vehicle.time, body.position, vehicle.region)
                if ok[index] and not body.fuel_ok:
                    trips[index] += 1
                ok[index] = body.fuel_ok
                if body.fuel <= DRY and dry[index] is None:
                    dry[index] = vehicle.time
        for index, vehicle in enumerate(fleet):
            fuel, when, where, region = lowest[index]
            flights.append(
                Flight(
                    run,
                    vehicle.vehicle,
                    fuel,
                    when,
                    (round(where[0], 4), round(where[1], 4)),
                    region,
                    trips[index],
                    dry[index],
                )
            )
    return MonteCarlo(runs, duration, base.dt, seed, tuple(flights), calls, faults)
