"""The console against vehicles running elsewhere, over real Zenoh on loopback.

* as a client of another operator's peer (``--zenoh --connect``): a
  :class:`~playcall.fleet.runner.ProcessFleet` runs three vehicle processes and
  listens; the console connects to it;
* as the operator (``--zenoh``): the console listens and a ``playcall vehicle``
  process connects to it.
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("zenoh")

from starlette.testclient import TestClient

from playcall.console.app import Console
from playcall.console.backend import ZenohBackend
from playcall.fleet.loader import load_fleet
from playcall.fleet.runner import ProcessFleet
from tests.test_console_helpers import KEY, console_fleet, eventually
from tests.test_fleet_helpers import controller_file, free_port, isr_controller

UP = 30.0
BASE = "http://127.0.0.1"


def _vehicle(client: TestClient, vid: str) -> dict[str, Any]:
    data: dict[str, Any] = client.get(f"/api/vehicles/{vid}").json()
    return data


def _sign_in(client: TestClient) -> None:
    response = client.post("/api/login", json={"role": "operator", "key": KEY, "name": "zed"})
    assert response.status_code == 200


@pytest.fixture(scope="module")
def field(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ProcessFleet]:
    directory = tmp_path_factory.mktemp("console-zenoh")
    fleet = load_fleet(console_fleet(directory, port=free_port()))
    controller = isr_controller()
    runner = ProcessFleet(
        fleet,
        workdir=directory / "work",
        controllers={v: controller for v in fleet.vehicle_ids},
    )
    try:
        runner.start()
        up = runner.monitor.wait_until(
            lambda m: all(s.alive and s.state is not None for s in m.snapshot()), UP
        )
        assert up, "\n".join(runner.stderr_of(v) for v in fleet.vehicle_ids)
        yield runner
    finally:
        runner.close()


@pytest.mark.slow
def test_console_as_a_client_of_a_running_fleet(field: ProcessFleet, tmp_path: Path) -> None:
    endpoint = field.listen[0]
    backend = ZenohBackend(field.fleet, connect=[endpoint], log_path=tmp_path / "console.db")
    backend.start()
    try:
        assert backend.wait_ready(UP)
        assert backend.describe() == f"zenoh: connected to {endpoint}"
        with TestClient(Console(backend).app, base_url=BASE) as client:
            fleet = client.get("/api/fleet").json()
            assert fleet["mode"] == "zenoh" and fleet["time_scale"] == 1.0
            assert _vehicle(client, "uav-2")["simulated"] is True, _vehicle(client, "uav-2")
            _sign_in(client)
            response = client.post("/api/vehicles/uav-2/call", json={"play": "TrackTargetBC"})
            assert response.status_code == 200, response.text
            assert response.json()["acknowledged"] == {"uav-2": True}
            assert eventually(lambda: _vehicle(client, "uav-2")["region"] == "R_BC", UP)
            body = {"sensor": "Fuel", "value": False}
            assert client.post("/api/vehicles/uav-2/sensors", json=body).status_code == 200
            assert eventually(lambda: "Refuel" in _vehicle(client, "uav-2")["behaviors"], UP)
            kinds = {a["kind"] for a in client.get("/api/alerts").json()}
            assert {"health-failed", "contingency"} <= kinds
            field.kill("uav-3")
            assert eventually(lambda: _vehicle(client, "uav-3")["link"] == "lost", UP)
            field.restart("uav-3")
            assert eventually(lambda: _vehicle(client, "uav-3")["link"] == "up", UP)
    finally:
        backend.close()


@pytest.mark.slow
def test_console_as_the_operator(tmp_path: Path) -> None:
    port = free_port()
    fleet_file = console_fleet(tmp_path, port=port)
    fleet = load_fleet(fleet_file)
    backend = ZenohBackend(fleet)
    backend.start()
    stderr = (tmp_path / "uav-1.stderr").open("wb")
    vehicle = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "playcall.cli.vehicle",
            "--id",
            "uav-1",
            "--fleet",
            str(fleet_file),
            "--simulate",
            "--controller",
            str(controller_file(tmp_path)),
        ],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=stderr,
    )
    try:
        assert backend.describe() == f"zenoh: listening on tcp/127.0.0.1:{port}"
        with TestClient(Console(backend).app, base_url=BASE) as client:
            up = eventually(lambda: _vehicle(client, "uav-1")["link"] == "up", UP)
            assert up, (tmp_path / "uav-1.stderr").read_text(errors="replace")
            assert _vehicle(client, "uav-2")["link"] == "unseen"
            _sign_in(client)
            response = client.post("/api/vehicles/uav-1/call", json={"play": "SearchForest"})
            assert response.status_code == 200, response.text
            assert eventually(lambda: _vehicle(client, "uav-1")["region"] == "R_F", UP)
    finally:
        vehicle.terminate()
        try:
            vehicle.wait(timeout=10)
        except subprocess.TimeoutExpired:
            vehicle.kill()
            vehicle.wait(timeout=10)
        stderr.close()
        backend.close()
