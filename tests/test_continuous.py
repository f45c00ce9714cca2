"""The continuous simulator: regions, routes that stay in the allowed regions, the
stepping rule of the discrete abstraction, fuel/storage/targets/faults, determinism."""

from __future__ import annotations

import itertools
import math

import pytest

from playcall.playbook import load_playbook
from playcall.runtime.symbolic import make_executor
from playcall.sim.continuous import (
    ContinuousVehicle,
    FaultSpec,
    RandomFaults,
    RegionMap,
    SimulationError,
    Stepper,
    StepRecord,
    TargetSpec,
    TimedCall,
    WorldSettings,
    run_fleet,
)
from tests.test_fleet_helpers import ISR_PLAYBOOK, UGV_PLAYBOOK, controller_for, isr_controller


@pytest.fixture(scope="module")
def isr_map() -> RegionMap:
    return RegionMap.from_playbook(load_playbook(ISR_PLAYBOOK))


def _vehicle(world: WorldSettings, start: tuple[float, float] = (5, 6)) -> ContinuousVehicle:
    playbook = load_playbook(ISR_PLAYBOOK)
    tasks = {b.name: b.task for b in playbook.behaviors}
    return ContinuousVehicle(
        "uav-1",
        isr_controller(),
        RegionMap.from_playbook(playbook),
        world,
        start,
        behaviors_tasks=tasks,
    )


def test_region_at_hub_is_everything_else(isr_map: RegionMap) -> None:
    assert isr_map.region_at((2, 2)) == "R_CS"
    assert isr_map.region_at((8, 2)) == "R_BC"
    assert isr_map.region_at((16, 8)) == "R_F"
    assert isr_map.region_at((5, 6)) == "R_o"
    assert isr_map.region_at((30, 30)) is None  # outside the hub's polygon
    for name in isr_map.names:
        assert isr_map.region_at(isr_map.interior(name)) == name


def _sample(
    points: list[tuple[float, float]], start: tuple[float, float]
) -> list[tuple[float, float]]:
    out = []
    previous = start
    for point in points:
        steps = max(2, int(math.dist(previous, point) / 0.02))
        out += [
            (
                previous[0] + (point[0] - previous[0]) * k / steps,
                previous[1] + (point[1] - previous[1]) * k / steps,
            )
            for k in range(steps + 1)
        ]
        previous = point
    return out


@pytest.mark.parametrize(
    ("start", "here", "goal", "allowed"),
    [
        ((2.5, 2.5), "R_CS", "R_F", {"R_CS", "R_o", "R_F"}),  # around R_BC, never into it
        ((8, 2.5), "R_BC", "R_CS", {"R_BC", "R_o", "R_CS"}),
        ((15, 7), "R_F", "R_BC", {"R_F", "R_o", "R_BC"}),
        ((5, 6), "R_o", "R_o", {"R_o"}),
    ],
)
def test_routes_stay_in_the_allowed_regions(
    isr_map: RegionMap,
    start: tuple[float, float],
    here: str,
    goal: str,
    allowed: set[str],
) -> None:
    route = isr_map.route(start, here, goal)
    assert route, "a route has at least one waypoint"
    visited = [isr_map.region_at(p) for p in _sample(route, start)]
    assert set(visited) <= allowed, set(visited) - allowed
    assert visited[-1] == goal
    # the regions are visited along the chain, each once
    collapsed = [r for k, r in enumerate(visited) if k == 0 or visited[k - 1] != r]
    assert collapsed == isr_map.region_path(here, goal)


def test_geometry_adjacency_routes_through_neighbours() -> None:
    playbook = load_playbook(UGV_PLAYBOOK)
    regions = RegionMap.from_playbook(playbook)
    assert regions.region_path("Road", "Compound") in (
        ["Road", "Gate", "Compound"],
        ["Road", "Field", "Compound"],
    )
    route = regions.route((8, 9.5), "Road", "Compound")
    visited = {regions.region_at(p) for p in _sample(route, (8, 9.5))}
    assert "Depot" not in visited


def test_region_without_polygon_cannot_be_simulated() -> None:
    with pytest.raises(SimulationError, match="no polygon"):
        RegionMap({"H": None, "A": None}, "H", {"H": ("A",)})


def test_stepper_steps_on_inputs_arrival_and_settles() -> None:
    stepper = Stepper(isr_controller())
    reset = stepper.reset()
    assert reset.region == "R_o" and reset.step == 0
    assert stepper.due("R_o") is None
    assert stepper.set_play("SearchForest")
    assert stepper.due("R_o") == "inputs"
    first = stepper.step("call", physical="R_o")
    # SearchForest from the hub: the controller may take steps in place before moving
    reasons = [first.reason]
    record = first
    while record.region == "R_o" and stepper.due("R_o") == "settle":
        record = stepper.step("settle", physical="R_o")
        reasons.append(record.reason)
    assert record.region == "R_F"
    assert stepper.due("R_o") is None  # still flying: nothing to do
    assert stepper.due("R_F") == "arrival"
    arrived = stepper.step("arrival", physical="R_F")
    assert arrived.behaviors == ("SearchArea",)
    assert stepper.due("R_F") in (None, "settle")
    with pytest.raises(SimulationError, match="unknown play"):
        stepper.set_play("Nope")


def test_track_target_and_refuel_contingency() -> None:
    world = WorldSettings(
        speed=5,
        targets=(TargetSpec("truck", (8, 2)),),
        faults=(FaultSpec(10, "uav-1", "fail", "Fuel"),),
        refuel_rate=50,
    )
    vehicle = _vehicle(world)
    steps = run_fleet([vehicle], 20, [TimedCall(1, "uav-1", "TrackTargetBC")])["uav-1"]
    before = [s for s in steps if s.time < 10]
    assert before[-1].region == "R_BC" and before[-1].behaviors == ("TrackTarget",)
    assert dict(before[-1].inputs)["Target"] == 1
    refuel = [s for s in steps if "Refuel" in s.behaviors]
    assert refuel and refuel[0].region == "R_CS"
    assert all(dict(s.inputs)["Fuel"] == 0 for s in refuel)
    # refuelled, it goes back to the building complex and tracks again
    assert steps[-1].region == "R_BC" and dict(steps[-1].inputs)["Fuel"] == 1
    # every region change of the controller is to a neighbour (star map: through R_o)
    regions = [s.region for s in steps]
    for a, b in itertools.pairwise(regions):
        assert a == b or "R_o" in (a, b)


def test_storage_fills_while_searching_and_is_delivered() -> None:
    world = WorldSettings(speed=8, storage_fill=0.5, deliver_rate=1.0)
    vehicle = _vehicle(world)
    steps = run_fleet([vehicle], 20, [TimedCall(0.5, "uav-1", "SearchForest")])["uav-1"]
    full = [s for s in steps if dict(s.inputs)["DataOut"]]
    assert full, "the storage filled up while searching the forest"
    deliver = [s for s in steps if "DeliverData" in s.behaviors]
    assert deliver and deliver[0].region == "R_CS"
    # the storage sensor stays true until data is delivered (the playbook's assumption)
    first_full = steps.index(full[0])
    for s in steps[first_full:]:
        if not dict(s.inputs)["DataOut"]:
            assert any("DeliverData" in p.behaviors for p in steps[first_full : steps.index(s)])
            break
    # and the controller never left the environment assumptions
    assert all(not s.fallback for s in steps)


def test_sensor_failure_and_leak_faults() -> None:
    world = WorldSettings(
        speed=6,
        faults=(
            FaultSpec(2, "uav-1", "fail", "Sensor", duration=3),
            FaultSpec(8, "uav-1", "leak", None, rate=40.0),
        ),
    )
    vehicle = _vehicle(world)
    seen: list[tuple[float, dict[str, bool]]] = []
    vehicle.reset()
    faults: list[str] = []
    for _ in range(200):
        result = vehicle.tick()
        faults.extend(result.faults)
        seen.append((result.time, vehicle.readings))
    assert faults == ["fail Sensor", "leak 40/s"]
    sensor = {round(t, 1): r["Sensor"] for t, r in seen}
    assert sensor[1.9] and not sensor[2.5] and sensor[5.5]
    assert any(not r["Fuel"] for t, r in seen if t > 8)


def _signature(steps: list[StepRecord]) -> list[tuple[object, ...]]:
    return [(s.time, s.reason, s.state, s.inputs) for s in steps]


def test_deterministic_with_random_faults() -> None:
    world = WorldSettings(
        speed=4,
        targets=(TargetSpec("truck", (8, 2)),),
        random_faults=RandomFaults(rate=0.2, kinds=("Sensor", "leak", "Fuel"), duration=2, seed=9),
    )
    calls = [TimedCall(1, "uav-1", "TrackTargetBC"), TimedCall(12, "uav-1", "SearchForest")]
    first = run_fleet([_vehicle(world)], 30, calls)["uav-1"]
    second = run_fleet([_vehicle(world)], 30, calls)["uav-1"]
    assert _signature(first) == _signature(second)
    other = WorldSettings(
        speed=4,
        targets=world.targets,
        random_faults=RandomFaults(rate=0.2, kinds=("Sensor", "leak", "Fuel"), duration=2, seed=10),
    )
    assert _signature(run_fleet([_vehicle(other)], 30, calls)["uav-1"]) != _signature(first)


def test_the_log_of_steps_replays_on_a_fresh_executor() -> None:
    world = WorldSettings(speed=6, targets=(TargetSpec("truck", (8, 2)),))
    steps = run_fleet(
        [_vehicle(world)], 15, [TimedCall(1, "uav-1", "TrackTargetBC"), TimedCall(8, "uav-1", None)]
    )["uav-1"]
    executor = make_executor(isr_controller())
    for record in steps:
        inputs = dict(record.inputs)
        result = executor.reset(inputs) if record.reason == "reset" else executor.step(inputs)
        assert result.state == record.state
        assert tuple(sorted(result.values.items())) == record.values


def test_ugv_playbook_in_the_continuous_world() -> None:
    playbook = load_playbook(UGV_PLAYBOOK)
    world = WorldSettings(speed=3, targets=(TargetSpec("intruder", (16, 9), ("Intruder",)),))
    vehicle = ContinuousVehicle(
        "ugv-1",
        controller_for(UGV_PLAYBOOK),
        RegionMap.from_playbook(playbook),
        world,
        (2, 9),
        behaviors_tasks={b.name: b.task for b in playbook.behaviors},
    )
    steps = run_fleet([vehicle], 20, [TimedCall(1, "ugv-1", "PatrolCompound")])["ugv-1"]
    assert steps[-1].region == "Compound"
    assert steps[-1].behaviors == ("Intercept",)
    vehicle.inject({"Battery": False})
    assert vehicle.stepper.last.region in ("Compound", "Field", "Gate")
    for _ in range(400):
        vehicle.tick()
    assert "Recharge" in vehicle.stepper.last.behaviors or vehicle.readings["Battery"]
