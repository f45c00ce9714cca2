"""The derived fuel thresholds, validated in the continuous simulator (docs/derive.md,
"Validation"): a seeded, bounded Monte Carlo of random play calls and faults over the ISR
fleet. With the thresholds ``playcall derive`` wrote, read through the playbook's
``vehicle: {fuel_thresholds: FILE}`` as a fleet reads them, no vehicle ever runs dry;
with thresholds below the bound the argument calls necessary, vehicles do run dry, so
the first result is not vacuous."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from playcall.derive.model import FuelThresholds
from playcall.derive.validate import MonteCarlo, monte_carlo
from playcall.fleet.loader import load_fleet
from playcall.fleet.model import Fleet
from playcall.pipeline import synthesized_controller
from playcall.playbook.model import Playbook, VehicleModel
from playcall.sim.continuous import ContinuousVehicle, RegionMap
from playcall.spec.compiler import compile_playbook

ROOT = Path(__file__).resolve().parent.parent
ISR = ROOT / "examples" / "isr"
PLAYCALL = Path(sys.executable).with_name("playcall")

RUNS = 12
DURATION = 300.0  # seconds of flight per run: longer than a full tank lasts (200 s)
SEED = 0


@pytest.fixture(scope="module")
def mission(
    tmp_path_factory: pytest.TempPathFactory,
) -> tuple[Fleet, Playbook, FuelThresholds]:
    """The ISR fleet in a temporary folder whose playbook reads the thresholds file the
    real ``playcall derive --fleet ... -o`` wrote, and that file."""
    folder = tmp_path_factory.mktemp("isr")
    for name in ("playbook.yaml", "fleet.yaml"):
        shutil.copy(ISR / name, folder / name)
    done = subprocess.run(
        [str(PLAYCALL), "derive", "playbook.yaml", "--fleet", "fleet.yaml", "-o", "fuel.json"],
        cwd=folder,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    playbook = folder / "playbook.yaml"
    text = playbook.read_text(encoding="utf-8")
    section = "\nvehicle: {fuel_thresholds: fuel.json}\n\ncontingencies:"
    playbook.write_text(text.replace("\ncontingencies:", section), encoding="utf-8")
    fleet = load_fleet(folder / "fleet.yaml")
    loaded = fleet.playbook_of("uav-1")
    assert loaded is not None and loaded.vehicle is not None
    derived = FuelThresholds.from_json(json.loads((folder / "fuel.json").read_text("utf-8")))
    return fleet, loaded, derived


def _fly(fleet: Fleet, playbook: Playbook, model: VehicleModel | None) -> MonteCarlo:
    controller = synthesized_controller(compile_playbook(playbook))
    vehicles = [(v.id, v.start, model) for v in fleet.vehicles if v.start is not None]
    assert len(vehicles) == 3
    return monte_carlo(
        playbook,
        controller,
        vehicles,
        world=fleet.world,
        runs=RUNS,
        duration=DURATION,
        seed=SEED,
    )


def test_the_fleet_flies_with_the_thresholds_of_the_file(
    mission: tuple[Fleet, Playbook, FuelThresholds],
) -> None:
    fleet, playbook, derived = mission
    assert derived.ok and derived.vehicles == ("uav-1", "uav-2", "uav-3")
    controller = synthesized_controller(compile_playbook(playbook))
    vehicle = ContinuousVehicle(
        "uav-1", controller, RegionMap.from_playbook(playbook), fleet.world, (5.0, 6.0)
    )
    assert dict(vehicle.model.fuel_thresholds) == derived.thresholds
    assert vehicle.model.thresholds_source == "fuel.json"
    vehicle.reset()
    assert vehicle.region == "R_o"
    assert vehicle.reserve() == pytest.approx(derived.thresholds["R_o"])


def test_with_the_derived_thresholds_no_vehicle_runs_dry(
    mission: tuple[Fleet, Playbook, FuelThresholds],
) -> None:
    fleet, playbook, _derived = mission
    result = _fly(fleet, playbook, None)  # the model the fleet's vehicles fly
    assert len(result.flights) == 3 * RUNS
    assert result.dry == ()
    # not idle: plays were called, faults struck and the fuel sensor tripped in every run
    assert result.calls > 10 * RUNS and result.faults > 5 * RUNS
    tripped = {f.run for f in result.flights if f.trips}
    assert tripped == set(range(RUNS))
    # the tank fell all the way to the thresholds (a fuel failure drains it to the
    # threshold in force), so the flights home really ran on them
    assert result.lowest.lowest < 1.0


def test_with_thresholds_below_the_necessary_bound_vehicles_run_dry(
    mission: tuple[Fleet, Playbook, FuelThresholds],
) -> None:
    fleet, playbook, derived = mission
    model = fleet.world.vehicle_model()
    # 90 % of the fuel of the straight line home from the region's farthest corner (the
    # charging region keeps its threshold: the vehicle is home there)
    lowered = tuple(
        (a.region, a.threshold if a.region == derived.charging_region else 0.9 * a.necessary)
        for a in derived.arguments
    )
    assert all(low < derived.thresholds[region] for region, low in lowered if region != "R_CS")
    result = _fly(fleet, playbook, replace(model, fuel_thresholds=lowered))
    assert len(result.dry) >= RUNS  # most flights run dry
    assert {f.lowest_region for f in result.dry} <= {"R_o", "R_BC", "R_F"}  # on the way home
    assert all(f.lowest == 0.0 for f in result.dry)
