"""What the fleet's tables and messages say: counts in the right number ("1 vehicle"),
and a vehicle's tank called by its own sensor (a UGV's Battery is not "fuel")."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from playcall.cli import main
from playcall.console.live import fleet_kits, kit_from_controller
from playcall.errors import plural
from playcall.fleet.loader import load_fleet
from playcall.fleet.operator import VehicleStatus, render_table
from playcall.sim.continuous import Roles, energy_sensor
from tests.test_fleet_helpers import ISR_PLAYBOOK, KEY, ROOT, UGV_PLAYBOOK, controller_file

MIXED = ROOT / "examples" / "mixed" / "fleet.yaml"


def test_plural() -> None:
    assert plural(1, "vehicle") == "1 vehicle"
    assert [plural(n, "vehicle") for n in (0, 2)] == ["0 vehicles", "2 vehicles"]
    assert plural(1, "bus", "buses") == "1 bus" and plural(3, "bus", "buses") == "3 buses"
    assert plural(12345, "state", grouped=True) == "12,345 states"


def _row(table: str, vehicle: str) -> str:
    return next(line for line in table.splitlines() if line.startswith(vehicle))


def _status(vehicle: str, sensors: dict[str, bool], fuel: float) -> VehicleStatus:
    sim = {"position": [2.0, 9.0], "fuel": fuel, "storage": 0.0, "time": 1.0}
    state = {"region": "Depot", "sensors": sensors, "step": 1, "sim": sim, "behaviors": []}
    return VehicleStatus(vehicle, alive=True, state=state)


def test_the_status_table_calls_the_tank_by_the_vehicles_sensor() -> None:
    statuses = [
        _status("uav-1", {"Fuel": True, "Sensor": True, "Target": False}, 97.0),
        _status("ugv-1", {"Battery": True, "Intruder": False}, 81.0),
        _status("rover", {"Sensor": True}, 55.0),
    ]
    table = render_table(statuses)
    assert "Fuel 97" in _row(table, "uav-1")
    ugv = _row(table, "ugv-1")
    assert "Battery 81" in ugv and "fuel" not in ugv.lower()
    assert "energy 55" in _row(table, "rover")
    # the fleet's own roles decide: a tank sensor named Charge
    roles = Roles(fuel=("Charge",))
    charged = render_table([_status("bot", {"Charge": True}, 40.0)], roles=roles)
    assert "Charge 40" in _row(charged, "bot")
    assert energy_sensor(["Sensor", "Battery"]) == "Battery"
    assert energy_sensor(["Sensor"]) is None


def test_the_console_kit_names_the_tank(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PLAYCALL_FLEET_KEY", KEY)
    kits = fleet_kits(load_fleet(MIXED))
    assert kits["uav-1"].energy == "Fuel"
    assert kits["ugv-1"].energy == "Battery" and kits["ugv-1"].to_json()["energy"] == "Battery"
    fleet = load_fleet(MIXED)
    from_controller = kit_from_controller(fleet, "ugv-2", controller_file(tmp_path, UGV_PLAYBOOK))
    assert from_controller.energy == "Battery"


def _one_vehicle_fleet(directory: Path) -> Path:
    controller = controller_file(directory, ISR_PLAYBOOK)
    path = directory / "solo.yaml"
    path.write_text(
        f"""\
fleet: solo
key: "{KEY}"
vehicles:
  uav-1: {{playbook: {ISR_PLAYBOOK}, controller: {controller}, start: [5, 6]}}
world: {{dt: 0.05, speed: 20}}
script:
  - {{at: 0.1, call: SearchForest, vehicle: uav-1}}
""",
        encoding="utf-8",
    )
    return path


def test_counts_of_one_are_singular(tmp_path: Path) -> None:
    log = tmp_path / "solo.db"
    runner = CliRunner()
    ran = runner.invoke(
        main, ["fleet", str(_one_vehicle_fleet(tmp_path)), "--duration", "1", "--log", str(log)]
    )
    assert ran.exit_code == 0, ran.output
    assert "fleet solo: 1 vehicle (embedded)" in ran.output
    assert "Fuel " in _row(ran.output.split("final\n", 1)[1], "uav-1")
    replayed = runner.invoke(main, ["replay", str(log)])
    assert replayed.exit_code == 0, replayed.output
    assert " of 1 vehicle in 1 run reproduced exactly" in replayed.output
    assert "(s)" not in replayed.output
