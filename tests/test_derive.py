"""``playcall derive``: fuel thresholds by region from a vehicle model (docs/derive.md).

The arithmetic of every argument is checked against its own numbers; the real command
runs as a subprocess for the exit codes (0 thresholds, 1 a fuel sensor that cannot work,
2 invalid input naming file, line and field); the JSON document round-trips, and the
playbook reads it back with ``vehicle: {fuel_thresholds: FILE}``.
"""

from __future__ import annotations

import contextlib
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from playcall.cli import main
from playcall.derive.fuel import derive_fuel
from playcall.derive.model import FuelThresholds
from playcall.errors import InputError
from playcall.playbook import load_playbook, parse_playbook
from playcall.playbook.model import VehicleModel

ROOT = Path(__file__).resolve().parent.parent
ISR = ROOT / "examples" / "isr" / "playbook.yaml"
PLAYCALL = Path(sys.executable).with_name("playcall")
ISR_TEXT = ISR.read_text(encoding="utf-8")


def _with_vehicle(section: str, text: str = ISR_TEXT) -> str:
    """The ISR playbook with a ``vehicle:`` section before its contingencies."""
    return text.replace("\ncontingencies:", f"\nvehicle:\n{section}\n\ncontingencies:", 1)


def _line_of(text: str, needle: str) -> int:
    return next(n for n, line in enumerate(text.splitlines(), 1) if needle in line)


def _derive(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """The real command, as a process."""
    return subprocess.run(
        [str(PLAYCALL), "derive", *args], cwd=cwd, capture_output=True, text=True
    )


def _run(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """The same command in this process (click's runner), in the folder ``cwd``."""
    with contextlib.chdir(cwd):
        result = CliRunner().invoke(main, ["derive", *args])
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception
    return subprocess.CompletedProcess(args, result.exit_code, result.stdout, result.stderr)


def _flat(text: str) -> str:
    """``text`` with its line wrapping undone."""
    return " ".join(text.split())


@pytest.fixture(scope="module")
def isr() -> FuelThresholds:
    return derive_fuel(load_playbook(ISR))


# --- the derivation ---------------------------------------------------------------------


def test_every_isr_threshold_is_its_argument_s_arithmetic(isr: FuelThresholds) -> None:
    result = isr
    assert result.ok and result.sensor == "Fuel" and result.charging_region == "R_CS"
    thresholds = result.thresholds
    assert set(thresholds) == {"R_o", "R_CS", "R_BC", "R_F"}
    # the far forest needs the most, the charging region only the reaction lag
    assert thresholds["R_F"] > thresholds["R_o"] > thresholds["R_BC"] > thresholds["R_CS"]
    for a in result.arguments:
        assert a.route == pytest.approx(sum(leg.length + leg.hop for leg in a.legs))
        assert a.length == pytest.approx(a.route + a.band + a.sampling + a.allowance)
        assert a.flight == pytest.approx(a.length * (1 + a.margin) * a.burn / a.speed)
        assert a.threshold == pytest.approx(a.flight + a.lag)
        assert a.necessary == pytest.approx(a.shortest * a.burn / a.speed)
        assert a.necessary <= a.threshold
        assert a.chain[0] == a.region and a.chain[-1] == "R_CS"
        if a.region != "R_CS":
            # the legs join up: each ends where the next region is entered
            assert [leg.region for leg in a.legs] == list(a.chain[:-1])
            assert [leg.into for leg in a.legs] == list(a.chain[1:])
            # no route home is shorter than the straight line from the farthest corner
            assert a.length >= a.shortest
        assert f"{a.threshold:.2f}" in a.explain()


def test_a_longer_margin_and_a_slower_vehicle_raise_every_threshold(
    isr: FuelThresholds,
) -> None:
    playbook = load_playbook(ISR)
    base = isr.thresholds
    for model in (VehicleModel(margin=0.5), VehicleModel(speed=1.0)):
        raised = derive_fuel(playbook, model).thresholds
        assert all(raised[r] > base[r] for r in base if r != "R_CS"), model
        assert raised["R_CS"] >= base["R_CS"]  # at home only the reaction lag counts


def test_the_json_document_round_trips() -> None:
    text = _with_vehicle("  speed: 1.5\n  burn: {SearchArea: 0.8}\n  margin: 0.2")
    result = derive_fuel(parse_playbook(text, "isr.yaml"))
    document = json.loads(json.dumps(result.to_json()))
    again = FuelThresholds.from_json(document)
    assert again.to_json() == result.to_json()
    assert again.thresholds == result.thresholds
    assert again.model.speed == 1.5 and dict(again.model.burn) == {"SearchArea": 0.8}
    assert [a.explain() for a in again.arguments] == [a.explain() for a in result.arguments]
    with pytest.raises(ValueError, match="playcall-fuel-thresholds"):
        FuelThresholds.from_json({**document, "version": 99})


def test_a_tank_too_small_for_the_round_trip_is_a_problem_with_the_numbers() -> None:
    result = derive_fuel(load_playbook(ISR), VehicleModel(fuel_capacity=12))
    assert not result.ok
    codes = {(p.code, p.region) for p in result.problems}
    assert ("capacity-too-small", "R_F") in codes
    forest = next(p for p in result.problems if p.region == "R_F")
    argument = result.argument("R_F")
    assert f"{argument.threshold:.2f}" in forest.message and "12" in forest.message
    assert "fuel_capacity" in forest.fix
    assert math.isclose(argument.arrival, 12 - argument.outbound)


def test_a_play_that_ignores_the_fuel_sensor_is_a_problem() -> None:
    text = ISR_TEXT.replace("    health: [Fuel, Sensor]\n", "    health: [Sensor]\n", 1)
    result = derive_fuel(parse_playbook(text, "isr.yaml"))
    assert [p.code for p in result.problems] == ["play-ignores-sensor"]
    assert result.problems[0].location is not None
    assert result.problems[0].location.field.endswith("health")


def test_a_region_without_a_polygon_cannot_be_derived() -> None:
    text = ISR_TEXT.replace(
        "  R_BC: {polygon: [[6, 1], [10, 1], [10, 4], [6, 4]], description:",
        "  R_BC: {description:",
    )
    with pytest.raises(InputError) as caught:
        derive_fuel(parse_playbook(text, "isr.yaml"))
    assert caught.value.diagnostics[0].code == "missing-polygon"


# --- the command --------------------------------------------------------------------


@pytest.mark.parametrize(
    ("section", "field", "words"),
    [
        ("  speed: -2", "vehicle.speed", "must be above 0"),
        ("  fuel_capacity: 0", "vehicle.fuel_capacity", "must be above 0"),
        ("  charging_region: R_X", "vehicle.charging_region", "not a region"),
        ("  charging_region: R_BC", "vehicle.charging_region", "send the vehicle to R_CS"),
        ("  burn: {Hover: 1.0}", "vehicle.burn.Hover", "not a behavior"),
    ],
)
def test_a_bad_vehicle_model_is_exit_2_naming_the_field_and_line(
    tmp_path: Path, section: str, field: str, words: str
) -> None:
    text = _with_vehicle(section)
    (tmp_path / "playbook.yaml").write_text(text, encoding="utf-8")
    done = _derive("playbook.yaml", cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    line = _line_of(text, section.strip())
    assert f"playbook.yaml:{line}:" in done.stderr
    assert f"[{field}]" in done.stderr and words in done.stderr
    assert "fix:" in done.stderr and "Traceback" not in done.stderr


def test_no_charging_region_is_exit_2(tmp_path: Path) -> None:
    refuel = next(line for line in ISR_TEXT.splitlines(True) if "{name: refuel" in line)
    text = ISR_TEXT.replace(refuel, "").replace(
        "contingencies:                   # Table 4", "contingencies: []"
    )
    (tmp_path / "playbook.yaml").write_text(text, encoding="utf-8")
    done = _derive("playbook.yaml", cwd=tmp_path)
    assert done.returncode == 2
    assert f"playbook.yaml:{_line_of(text, 'contingencies: []')}:" in done.stderr
    assert "[contingencies]" in done.stderr and "no charging region" in done.stderr


def test_derive_prints_the_table_and_writes_the_file_the_json_format_prints(
    tmp_path: Path, isr: FuelThresholds
) -> None:
    (tmp_path / "playbook.yaml").write_text(ISR_TEXT, encoding="utf-8")
    text = _derive("playbook.yaml", "-o", "fuel.json", "--plot", "fuel.png", cwd=tmp_path)
    assert text.returncode == 0, text.stderr
    assert (tmp_path / "fuel.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    table = text.stdout.splitlines()
    assert any(row.split()[:2] == ["R_F", f"{isr.thresholds['R_F']:.2f}"] for row in table)
    assert "OK: every reachable region has a threshold" in text.stdout
    assert "vehicle: {fuel_thresholds: fuel.json}" in text.stderr
    as_json = _run("playbook.yaml", "--format", "json", cwd=tmp_path)
    assert as_json.returncode == 0
    assert json.loads(as_json.stdout) == json.loads((tmp_path / "fuel.json").read_text("utf-8"))
    loaded = FuelThresholds.from_json(json.loads(as_json.stdout))
    assert loaded.thresholds == isr.thresholds


def test_a_sensor_that_cannot_work_is_exit_1_and_writes_no_file(tmp_path: Path) -> None:
    text = _with_vehicle("  fuel_capacity: 12")
    (tmp_path / "playbook.yaml").write_text(text, encoding="utf-8")
    done = _run("playbook.yaml", "-o", "fuel.json", cwd=tmp_path)
    assert done.returncode == 1
    assert "Fuel cannot work in R_F" in _flat(done.stdout) and "fuel_capacity" in done.stdout
    assert f"playbook.yaml:{_line_of(text, 'fuel_capacity: 12')}:" in done.stdout
    assert not (tmp_path / "fuel.json").exists()


def test_the_fleet_s_world_is_the_model_and_its_vehicles_are_named(tmp_path: Path) -> None:
    fleet = ROOT / "examples" / "isr" / "fleet.yaml"
    done = _run(str(ISR), "--fleet", str(fleet), "--format", "json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    document = json.loads(done.stdout)
    assert document["vehicles"] == ["uav-1", "uav-2", "uav-3"]
    assert document["model"]["speed"] == 2.0 and document["dt"] == 0.1
    other = tmp_path / "other.yaml"
    other.write_text(ISR_TEXT, encoding="utf-8")
    wrong = _run(str(other), "--fleet", str(fleet), cwd=tmp_path)
    assert wrong.returncode == 2 and "no vehicle of" in wrong.stderr


# --- the file the runtime reads -------------------------------------------------------


def test_the_playbook_reads_the_thresholds_file_and_warns_when_it_is_stale(
    tmp_path: Path,
) -> None:
    base = _with_vehicle("  fuel_burn: 0.5")
    (tmp_path / "playbook.yaml").write_text(base, encoding="utf-8")
    assert _run("playbook.yaml", "-o", "fuel.json", cwd=tmp_path).returncode == 0
    derived = json.loads((tmp_path / "fuel.json").read_text("utf-8"))["thresholds"]
    text = _with_vehicle("  fuel_burn: 0.5\n  fuel_thresholds: fuel.json")
    (tmp_path / "playbook.yaml").write_text(text, encoding="utf-8")
    playbook = load_playbook(tmp_path / "playbook.yaml")
    assert playbook.vehicle is not None
    assert dict(playbook.vehicle.fuel_thresholds) == derived
    assert playbook.warnings == ()
    again = _run("playbook.yaml", cwd=tmp_path)  # in use and as derived: fine
    assert again.returncode == 0, again.stdout
    stale = text.replace("fuel_burn: 0.5", "fuel_burn: 0.6")
    (tmp_path / "playbook.yaml").write_text(stale, encoding="utf-8")
    warned = load_playbook(tmp_path / "playbook.yaml").warnings
    assert [w.code for w in warned] == ["stale-fuel-thresholds"]
    assert "fuel_burn 0.5 (now 0.6)" in warned[0].message
    done = _run("playbook.yaml", cwd=tmp_path)  # the file's thresholds are now too low
    assert done.returncode == 1
    assert "derived for fuel_burn 0.5 (now 0.6)" in done.stderr
    assert "below the derived ones" in _flat(done.stdout)


def test_inline_thresholds_below_the_derived_ones_are_exit_1(tmp_path: Path) -> None:
    text = _with_vehicle("  fuel_thresholds: {R_o: 2, R_CS: 0.2, R_BC: 6, R_F: 10}")
    (tmp_path / "playbook.yaml").write_text(text, encoding="utf-8")
    done = _run("playbook.yaml", cwd=tmp_path)
    assert done.returncode == 1
    assert "R_o 2.00 < 7.17" in _flat(done.stdout)
    assert f"playbook.yaml:{_line_of(text, 'fuel_thresholds:')}:" in done.stdout


@pytest.mark.parametrize(
    ("value", "words"),
    [
        ("missing.json", "missing.json"),
        ("bad.json", "is not JSON"),
        ("other.json", "derived for playbook other"),
    ],
)
def test_a_bad_thresholds_file_is_exit_2(
    tmp_path: Path, value: str, words: str, isr: FuelThresholds
) -> None:
    (tmp_path / "bad.json").write_text("{", encoding="utf-8")
    document = isr.to_json()
    (tmp_path / "other.json").write_text(
        json.dumps({**document, "playbook": "other"}), encoding="utf-8"
    )
    text = _with_vehicle(f"  fuel_thresholds: {value}")
    (tmp_path / "playbook.yaml").write_text(text, encoding="utf-8")
    done = _run("playbook.yaml", cwd=tmp_path)
    assert done.returncode == 2
    line = _line_of(text, "fuel_thresholds:")
    assert f"playbook.yaml:{line}:" in done.stderr and "[vehicle.fuel_thresholds]" in done.stderr
    assert words in done.stderr and "playcall derive" in done.stderr
