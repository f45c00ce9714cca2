"""The console against vehicles running elsewhere, over real Zenoh on loopback.

* as a client of another operator's peer (``--zenoh --connect``): a
  :class:`~playcall.fleet.runner.ProcessFleet` runs three vehicle processes and
  listens; the console connects to it;
* as the operator (``--zenoh``): the console listens and a ``playcall vehicle``
  process connects to it;
* joined to a constrained team's fleet (examples/isr/team.yaml run by a
  :class:`~playcall.fleet.runner.ProcessFleet`, as ``playcall fleet --zenoh`` does): the
  coordinator runs there and publishes its status; the console shows the constraints,
  the holders and the coordinator's alerts from it, and rejects forged statuses.
"""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("zenoh")

from starlette.testclient import TestClient

from playcall.console.app import Console
from playcall.console.backend import ZenohBackend
from playcall.fleet.loader import load_fleet
from playcall.fleet.messages import Keys, TeamStatus, encode, new_nonce, sign
from playcall.fleet.missionlog import read_records
from playcall.fleet.runner import ProcessFleet
from playcall.fleet.teamfeed import TeamStatusFeed
from tests.test_console_helpers import KEY, console_fleet, eventually
from tests.test_fleet_helpers import controller_file, free_port, isr_controller
from tests.test_team_runtime import team_fleet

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


# --- a constrained team's fleet, run elsewhere -------------------------------------------


@pytest.fixture(scope="module")
def team_field(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ProcessFleet]:
    """examples/isr/team.yaml as `playcall fleet --zenoh` runs it: three vehicle
    processes and the team's coordinator in the operator's process (slow refuel: a UAV
    low on fuel holds R_CS for about 45 s)."""
    directory = tmp_path_factory.mktemp("console-zenoh-team")
    fleet = load_fleet(team_fleet(directory, refuel_rate=2.0, port=free_port()))
    runner = ProcessFleet(fleet, workdir=directory / "work", log_path=directory / "fleet.db")
    try:
        runner.start()
        up = runner.monitor.wait_until(
            lambda m: all(s.alive and s.state is not None for s in m.snapshot()), UP
        )
        assert up, "\n".join(runner.stderr_of(v) for v in fleet.vehicle_ids)
        assert runner.team is not None
        assert eventually(lambda: runner.team is not None and runner.team.status()["started"], UP)
        yield runner
    finally:
        runner.close()


def _team(client: TestClient) -> dict[str, Any]:
    response = client.get("/api/team")
    assert response.status_code == 200, response.text
    data: dict[str, Any] = response.json()
    return data


def _holders(status: dict[str, Any] | None) -> list[str] | None:
    if status is None:
        return None
    at_cs = next(c for c in status["constraints"] if c["name"] == "one-at-cs")
    regions = at_cs.get("regions")
    return list(regions[0]["holders"]) if regions else None


@pytest.mark.slow
def test_a_connected_console_shows_the_team_constraints(
    team_field: ProcessFleet, tmp_path: Path
) -> None:
    endpoint = team_field.listen[0]
    coordinator = team_field.team
    assert coordinator is not None
    backend = ZenohBackend(team_field.fleet, connect=[endpoint], log_path=tmp_path / "c.db")
    assert isinstance(backend.team, TeamStatusFeed)  # the coordinator runs in the fleet
    backend.start()
    try:
        assert backend.wait_ready(UP)
        with TestClient(Console(backend).app, base_url=BASE) as client:
            assert eventually(lambda: _team(client)["remote"]["received"], UP)
            status = _team(client)
            assert status["remote"]["coordinator"] == coordinator.sender
            assert status["remote"]["stale"] is False and status["remote"]["rejected"] == {}
            assert status["team"] == "isr-team/team"
            assert status["vehicles"] == ["uav-1", "uav-2", "uav-3"]
            names = [c["name"] for c in status["constraints"]]
            assert names == ["one-at-cs", "bc-watched", "refuel-to-full", "refuelling-ends"]
            cover = next(c for c in status["constraints"] if c["name"] == "bc-watched")
            assert cover["indicator"] == "not-called" and cover["region"] == "R_BC"
            assert _holders(status) == []
            # uav-3 low on fuel goes to the station: the console sees it hold R_CS
            _sign_in(client)
            body = {"sensor": "Fuel", "value": False}
            assert client.post("/api/vehicles/uav-3/sensors", json=body).status_code == 200
            assert eventually(lambda: _holders(_team(client)) == ["uav-3"], UP)
            assert _holders(client.get("/api/state").json()["team"]) == ["uav-3"]
            with client.websocket_connect("ws://127.0.0.1/api/ws") as ws:
                snapshot = ws.receive_json()
                while snapshot["type"] != "snapshot":
                    snapshot = ws.receive_json()
                assert _holders(snapshot["team"]) == ["uav-3"]
                assert snapshot["team"]["remote"]["received"] is True
            # lost at the station: the coordinator's alert reaches the connected console
            team_field.kill("uav-3")

            def lost() -> list[dict[str, Any]]:
                alerts: list[dict[str, Any]] = client.get("/api/alerts").json()
                return [a for a in alerts if a["kind"] == "team-lost"]

            assert eventually(lambda: bool(lost()), UP)
            (alert,) = lost()
            assert alert["level"] == "danger" and alert["vehicle"] == "uav-3"
            assert "uav-3 lost while holding R_CS (one-at-cs)" in alert["message"]
            status = _team(client)
            assert status["fallback"] and status["lost"] == {"uav-3": ["R_CS"]}
            at_cs = next(c for c in status["constraints"] if c["name"] == "one-at-cs")
            assert at_cs["regions"][0]["reserved"] == ["uav-3"]
            team_field.restart("uav-3")
            assert eventually(lambda: not _team(client)["fallback"], UP)
            kinds = [a["kind"] for a in client.get("/api/alerts").json()]
            assert kinds.count("team-lost") == 1 and "team-found" in kinds
    finally:
        backend.close()


@pytest.mark.slow
def test_a_forged_team_status_is_rejected_and_counted(
    team_field: ProcessFleet, tmp_path: Path
) -> None:
    endpoint = team_field.listen[0]
    fleet = team_field.fleet
    coordinator = team_field.team
    assert coordinator is not None
    backend = ZenohBackend(fleet, connect=[endpoint], log_path=tmp_path / "console.db")
    backend.start()
    try:
        with TestClient(Console(backend).app, base_url=BASE) as client:
            assert eventually(lambda: _team(client)["remote"]["received"], UP)
            # a picture with an intruder at the station, sent on the coordinator's key
            fake = coordinator.status()
            for c in fake["constraints"]:
                if c["name"] == "one-at-cs":
                    c["regions"][0]["holders"] = ["intruder"]
            now = int(time.time() * 1000)
            message = TeamStatus(fleet.name, coordinator.sender, 10**6, now, new_nonce(), fake)
            bus, key = team_field.bus, Keys(fleet.name).team_status
            bus.publish(key, encode(message.body()))  # unsigned
            bus.publish(key, encode(sign(b"not-the-fleet-key-0123456789", message.body())))
            malformed = {**message.body(), "nonce": new_nonce(), "status": {"team": 3}}
            bus.publish(key, encode(sign(team_field.key, malformed)))  # signed, but wrong
            expected = {"unauthenticated": 1, "forged": 1, "malformed": 1}
            assert eventually(lambda: _team(client)["remote"]["rejected"] == expected, UP)
            for reason, count in expected.items():
                assert backend.monitor.rejected.get(reason) == count
            status = _team(client)
            assert "intruder" not in (_holders(status) or [])
            assert status["remote"]["coordinator"] == coordinator.sender
            # the real coordinator's statuses are still taken (the forged seq did not count)
            heard = status["remote"]["messages"]
            assert eventually(lambda: _team(client)["remote"]["messages"] > heard, UP)
    finally:
        backend.close()
    records = read_records([tmp_path / "console.db"])
    rejected = [r.data for r in records if r.kind == "rejected"]
    assert {r["reason"] for r in rejected if r["channel"] == "team-status"} == set(expected)
