"""The console's HTTP and WebSocket API, tested directly (Starlette's TestClient).

Against the embedded console fleet (three ISR UAVs simulated in this process, three
times faster than real time): sign-in and roles, play calls (attributed in the mission
log), fault injection, alerts, the WebSocket feed, the design view's data, OpenAPI, and
the refusals: bad JSON, unknown vehicle/team/play/sensor, not signed in, observers,
cross-origin requests and foreign Host headers.
"""

from __future__ import annotations

import json
import math
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from starlette.routing import Mount, Route, WebSocketRoute
from starlette.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from playcall.console.app import Console
from playcall.console.auth import (
    FREE_FAILURES,
    LOCKOUT_BASE_S,
    MAX_OPERATOR_SESSIONS,
    OBSERVER_BURST,
)
from playcall.console.backend import ConsoleBackend, EmbeddedBackend
from playcall.fleet.agent import VehicleAgent
from playcall.fleet.bus import EmbeddedNetwork
from playcall.fleet.loader import load_fleet
from playcall.fleet.missionlog import read_records
from playcall.fleet.model import Fleet
from playcall.fleet.operator import FleetMonitor
from playcall.playbook import load_playbook
from tests.test_console_helpers import KEY, UNREALIZABLE, console_fleet, eventually, start
from tests.test_fleet_helpers import isr_controller

BASE = "http://127.0.0.1"
WS = "ws://127.0.0.1/api/ws"


@pytest.fixture
def console(tmp_path: Path) -> Iterator[tuple[EmbeddedBackend, Console]]:
    backend, console = start(
        tmp_path,
        design=[load_playbook(UNREALIZABLE)],
        allowed_hosts=["127.0.0.1", "localhost"],
        ack_timeout=3.0,
    )
    try:
        yield backend, console
    finally:
        backend.close()


@pytest.fixture
def client(console: tuple[EmbeddedBackend, Console]) -> Iterator[TestClient]:
    with TestClient(console[1].app, base_url=BASE) as client:
        yield client


def sign_in(client: TestClient, role: str = "operator", name: str = "alice") -> dict[str, Any]:
    body: dict[str, Any] = {"role": role, "name": name}
    if role == "operator":
        body["key"] = KEY
    response = client.post("/api/login", json=body)
    assert response.status_code == 200, response.text
    data: dict[str, Any] = response.json()
    return data


def vehicle(client: TestClient, vid: str) -> dict[str, Any]:
    response = client.get(f"/api/vehicles/{vid}")
    assert response.status_code == 200
    data: dict[str, Any] = response.json()
    return data


def records(backend: EmbeddedBackend, kind: str) -> list[dict[str, Any]]:
    assert backend.log is not None
    return [dict(r.data) for r in read_records([backend.log.path]) if r.kind == kind]


def error_of(response: Any, status: int) -> str:
    assert response.status_code == status, response.text
    message = response.json()["error"]
    assert isinstance(message, str) and message
    return message


# --- pages, description, documentation ------------------------------------------------


def test_index_and_assets_are_served_with_security_headers(client: TestClient) -> None:
    page = client.get("/")
    assert page.status_code == 200
    assert page.headers["content-type"].startswith("text/html")
    assert '<script src="/static/console.js"' in page.text
    assert "http://" not in page.text.replace('xmlns="http://', "")  # nothing from outside
    csp = page.headers["content-security-policy"]
    assert "default-src 'self'" in csp and "script-src 'self'" in csp
    assert page.headers["x-frame-options"] == "DENY"
    assert page.headers["x-content-type-options"] == "nosniff"
    for asset in ("console.js", "console.css"):
        response = client.get(f"/static/{asset}")
        assert response.status_code == 200
        assert "https://" not in response.text  # no CDN, nothing fetched at run time
    assert client.get("/api/health").json()["ok"] is True
    assert client.get("/api/health").headers["cache-control"] == "no-store"


def test_fleet_description(client: TestClient) -> None:
    fleet = client.get("/api/fleet").json()
    assert fleet["fleet"] == "console-test"
    assert fleet["mode"] == "embedded"
    assert fleet["time_scale"] == 3.0
    vehicles = {v["vehicle"]: v for v in fleet["vehicles"]}
    assert list(vehicles) == ["uav-1", "uav-2", "uav-3"]
    uav = vehicles["uav-1"]
    assert uav["plays"] == ["TrackTargetBC", "SearchForest", "SearchForestPerimeter"]
    assert uav["health_sensors"] == ["Fuel", "Sensor"]
    assert uav["mission_sensors"] == ["Target", "DataOut"]
    assert uav["teams"] == ["bc-team", "all"]
    assert uav["contingencies"][0]["behavior"] == "Refuel"
    teams = {t["team"]: t for t in fleet["teams"]}
    assert teams["bc-team"]["members"] == ["uav-1", "uav-2"]
    assert "TrackTargetBC" in teams["bc-team"]["plays"]
    (layer,) = fleet["map"]["layers"]
    regions = {r["name"]: r for r in layer["regions"]}
    assert set(regions) == {"R_o", "R_CS", "R_BC", "R_F"}
    assert regions["R_o"]["hub"] is True and regions["R_BC"]["hub"] is False
    assert fleet["map"]["bounds"] == [0.0, 0.0, 20.0, 12.0]


def test_openapi_documents_every_route(console: tuple[EmbeddedBackend, Console]) -> None:
    app = console[1].app
    with TestClient(app, base_url=BASE) as client:
        document = client.get("/api/openapi.json").json()
    assert document["openapi"].startswith("3.1")
    paths = document["paths"]
    for route in app.routes:
        if isinstance(route, Mount):
            continue
        assert isinstance(route, Route | WebSocketRoute)
        if route.path.startswith("/api/"):
            assert route.path in paths, f"{route.path} is not documented"
    call = paths["/api/vehicles/{vehicle}/call"]["post"]
    assert {"400", "401", "403", "404"} <= set(call["responses"])
    schemas = document["components"]["schemas"]
    assert schemas["CallRequest"]["required"] == ["play"]
    json.dumps(document)  # serializable


# --- sign-in and roles ---------------------------------------------------------------------


def test_unauthenticated_calls_are_refused(
    client: TestClient, console: tuple[EmbeddedBackend, Console]
) -> None:
    message = error_of(client.post("/api/vehicles/uav-1/call", json={"play": "SearchForest"}), 401)
    assert "sign in" in message
    error_of(
        client.post("/api/vehicles/uav-1/sensors", json={"sensor": "Fuel", "value": False}), 401
    )
    error_of(client.post("/api/teams/all/call", json={"play": None}), 401)
    bogus = {"Authorization": "Bearer not-a-token"}
    error_of(client.post("/api/vehicles/uav-1/call", json={"play": None}, headers=bogus), 401)
    assert client.get("/api/session").json() == {
        "signed_in": False,
        "role": "observer",
        "name": None,
    }
    assert records(console[0], "call-sent") == []
    assert vehicle(client, "uav-1")["play"] is None


def test_login_checks_the_key_and_slows_down_guessing(
    client: TestClient, console: tuple[EmbeddedBackend, Console]
) -> None:
    console[1].sessions.clock = lambda: 5000.0  # frozen: the lockout cannot run out
    assert "wrong operator key" in error_of(
        client.post("/api/login", json={"role": "operator", "key": KEY + "x"}), 401
    )
    error_of(client.post("/api/login", json={"role": "operator", "key": ""}), 400)
    error_of(client.post("/api/login", json={"role": "operator"}), 400)
    for _ in range(FREE_FAILURES - 1):
        error_of(client.post("/api/login", json={"role": "operator", "key": "guess"}), 401)
    response = client.post("/api/login", json={"role": "operator", "key": KEY})
    assert "too many" in error_of(response, 429)
    assert response.headers["retry-after"] == str(math.ceil(LOCKOUT_BASE_S))
    # observers need no key and are not locked out by wrong operator keys
    assert sign_in(client, "observer", "bob")["role"] == "observer"


def test_an_observer_flood_does_not_sign_the_operator_out(client: TestClient) -> None:
    """The repro of the eviction: 1001 observer sign-ins in a few seconds, then the
    operator calls a play."""
    token = sign_in(client, name="alice")["token"]
    operator = {"Authorization": f"Bearer {token}"}
    statuses: dict[int, int] = {}
    retry_after: set[str] = set()
    for _ in range(MAX_OPERATOR_SESSIONS + 1):
        response = client.post("/api/login", json={"role": "observer"})
        statuses[response.status_code] = statuses.get(response.status_code, 0) + 1
        if response.status_code == 429:
            retry_after.add(response.headers["retry-after"])
    assert set(statuses) == {200, 429}
    assert statuses[200] <= OBSERVER_BURST + 2  # the bucket refills a little meanwhile
    assert retry_after and all(int(value) >= 1 for value in retry_after)
    response = client.post("/api/vehicles/uav-2/call", json={"play": None}, headers=operator)
    assert response.status_code in (200, 202), response.text
    assert response.json()["by"]["user"] == "alice"


def test_login_validates_its_input(client: TestClient) -> None:
    post = client.post
    assert "role" in error_of(post("/api/login", json={"name": "x"}), 400)
    error_of(post("/api/login", json={"role": "admin"}), 400)
    error_of(post("/api/login", json={"role": "observer", "name": "x" * 65}), 400)
    error_of(post("/api/login", json={"role": "observer", "name": 5}), 400)
    assert "unknown field" in error_of(post("/api/login", json={"role": "observer", "x": 1}), 400)
    assert "JSON object" in error_of(post("/api/login", json=["observer"]), 400)
    headers = {"content-type": "application/json"}
    message = error_of(post("/api/login", content=b'{"role": ', headers=headers), 400)
    assert "not valid JSON" in message
    error_of(post("/api/login", content=b"\xff\xfe", headers=headers), 400)
    error_of(post("/api/login", content=b"role=operator"), 415)
    deep = b'{"role": ' + b"[" * 5000 + b"]" * 5000 + b"}"
    assert "nested deeper" in error_of(post("/api/login", content=deep, headers=headers), 400)
    twice = b'{"role": "observer", "role": "operator"}'
    assert "given twice" in error_of(post("/api/login", content=twice, headers=headers), 400)
    error_of(post("/api/login", content=b"{" + b" " * 20_000 + b"}", headers=headers), 413)


def test_observers_see_everything_and_can_call_nothing(
    client: TestClient, console: tuple[EmbeddedBackend, Console]
) -> None:
    session = sign_in(client, "observer", "olga")
    assert session == {**session, "signed_in": True, "role": "observer", "name": "olga"}
    assert client.get("/api/session").json()["role"] == "observer"
    message = error_of(client.post("/api/vehicles/uav-1/call", json={"play": "SearchForest"}), 403)
    assert "observer" in message
    error_of(client.post("/api/teams/bc-team/call", json={"play": "TrackTargetBC"}), 403)
    error_of(
        client.post("/api/vehicles/uav-1/sensors", json={"sensor": "Fuel", "value": False}), 403
    )
    assert client.get("/api/state").status_code == 200
    assert client.get("/api/vehicles").status_code == 200
    assert client.get("/api/playbooks/isr-demo").status_code == 200
    assert records(console[0], "call-sent") == [] and records(console[0], "sensors-sent") == []
    assert vehicle(client, "uav-1")["play"] is None


def test_bearer_token_and_sign_out(console: tuple[EmbeddedBackend, Console]) -> None:
    app = console[1].app
    with TestClient(app, base_url=BASE) as first, TestClient(app, base_url=BASE) as second:
        token = sign_in(first)["token"]
        headers = {"Authorization": f"Bearer {token}"}
        response = second.post("/api/vehicles/uav-2/call", json={"play": None}, headers=headers)
        assert response.status_code in (200, 202)
        assert second.get("/api/session", headers=headers).json()["name"] == "alice"
        assert first.post("/api/logout").json()["signed_in"] is False
        error_of(second.post("/api/vehicles/uav-2/call", json={"play": None}, headers=headers), 401)


ALICE = "alice-key-0123456789abcdef"
BOB = "bob-key-0123456789abcdef00"


def test_listed_operators_sign_in_with_their_own_keys_and_their_calls_carry_their_names(
    tmp_path: Path,
) -> None:
    path = console_fleet(tmp_path)
    path.write_text(
        path.read_text(encoding="utf-8")
        + f'operators:\n  - {{name: alice, key: "{ALICE}"}}\n  - {{name: bob, key: "{BOB}"}}\n',
        encoding="utf-8",
    )
    fleet = load_fleet(path)
    controller = isr_controller()
    backend = EmbeddedBackend(
        fleet,
        log_path=tmp_path / "mission.db",
        controllers={v: controller for v in fleet.vehicle_ids},
        time_scale=3.0,
    )
    backend.start()
    try:
        assert backend.wait_ready(10.0)
        console = Console(backend, allowed_hosts=["127.0.0.1"], ack_timeout=3.0)
        login = "/api/login"
        with (
            TestClient(console.app, base_url=BASE) as alice,
            TestClient(console.app, base_url=BASE) as bob,
        ):
            # the name says who signs in; the fleet key is nobody's operator key now
            assert "name" in error_of(alice.post(login, json={"role": "operator", "key": KEY}), 400)
            for name, key in (("operator", KEY), ("alice", BOB), ("carol", ALICE)):
                body = {"role": "operator", "key": key, "name": name}
                assert "wrong operator key" in error_of(alice.post(login, json=body), 401)
            body = {"role": "operator", "key": ALICE, "name": "alice"}
            assert alice.post(login, json=body).json()["name"] == "alice"
            body = {"role": "operator", "key": BOB, "name": "bob"}
            assert bob.post(login, json=body).status_code == 200
            call = alice.post("/api/vehicles/uav-1/call", json={"play": "TrackTargetBC"})
            assert call.status_code == 200, call.text
            assert call.json()["by"]["operator"] == "alice"
            sensors = {"sensor": "Fuel", "value": False}
            injected = bob.post("/api/vehicles/uav-2/sensors", json=sensors)
            assert injected.status_code == 200, injected.text
            assert injected.json()["by"]["operator"] == "bob"
            assert eventually(lambda: "Refuel" in vehicle(bob, "uav-2")["behaviors"])
    finally:
        backend.close()
    (sent,) = records(backend, "call-sent")
    assert sent["operator"] == "alice" and sent["console"]["user"] == "alice"
    (accepted,) = [r for r in records(backend, "call") if r["call_id"] == call.json()["call_id"]]
    assert accepted["operator"] == "alice"  # the vehicle's own record
    (sensor,) = [r for r in records(backend, "sensors") if r["source"] == "message"]
    assert sensor["operator"] == "bob"
    assert records(backend, "rejected") == []


# --- calls ------------------------------------------------------------------------------


def test_operator_call_reaches_the_vehicle_and_is_attributed(
    client: TestClient, console: tuple[EmbeddedBackend, Console]
) -> None:
    backend, _ = console
    sign_in(client, name="alice")
    response = client.post("/api/vehicles/uav-1/call", json={"play": "TrackTargetBC"})
    assert response.status_code == 200, response.text
    result = response.json()
    assert result["acknowledged"] == {"uav-1": True}
    assert result["by"] == {
        "user": "alice",
        "role": "operator",
        "operator": "operator",  # the fleet lists no operators: the fleet key's operator
        "remote": "testclient",
    }
    assert eventually(
        lambda: (
            (v := vehicle(client, "uav-1"))["region"] == "R_BC" and "SearchArea" in v["behaviors"]
        )
    ), vehicle(client, "uav-1")
    status = vehicle(client, "uav-1")
    assert status["play"] == "TrackTargetBC" and status["last_call"] == result["call_id"]
    assert vehicle(client, "uav-2")["play"] is None  # only the named vehicle
    (sent,) = [r for r in records(backend, "call-sent") if r["call_id"] == result["call_id"]]
    assert sent["console"] == result["by"]
    assert sent["operator"] == "operator"
    assert sent["play"] == "TrackTargetBC" and sent["target"] == {"vehicle": "uav-1"}
    accepted = [r for r in records(backend, "call") if r["call_id"] == result["call_id"]]
    assert len(accepted) == 1  # the vehicle applied it once
    activity = client.get("/api/activity").json()
    assert any("alice (operator) called TrackTargetBC on uav-1" in a["message"] for a in activity)
    timeline = client.get("/api/vehicles/uav-1/timeline").json()
    assert timeline["lanes"]["plays"][0] == "TrackTargetBC"
    assert any(s["play"] == "TrackTargetBC" and s["region"] == "R_BC" for s in timeline["samples"])
    assert len(timeline["trail"]) > 1
    later = client.get("/api/vehicles/uav-1/timeline", params={"after": 10_000}).json()
    assert later["samples"] == []


def test_team_call_and_cancel(client: TestClient) -> None:
    sign_in(client)
    result = client.post("/api/teams/bc-team/call", json={"play": "TrackTargetBC"}).json()
    assert result["members"] == ["uav-1", "uav-2"]
    assert result["acknowledged"] == {"uav-1": True, "uav-2": True}
    assert eventually(lambda: vehicle(client, "uav-2")["play"] == "TrackTargetBC")
    assert vehicle(client, "uav-3")["play"] != "TrackTargetBC"
    cancel = client.post("/api/vehicles/uav-2/call", json={"play": None})
    assert cancel.status_code == 200
    assert eventually(lambda: vehicle(client, "uav-2")["play"] is None)


def test_call_validation(client: TestClient) -> None:
    sign_in(client)
    post = client.post
    assert "uav-1, uav-2, uav-3" in error_of(
        post("/api/vehicles/uav-9/call", json={"play": None}), 404
    )
    assert "bc-team, all" in error_of(post("/api/teams/nobody/call", json={"play": None}), 404)
    message = error_of(post("/api/vehicles/uav-1/call", json={"play": "Dance"}), 400)
    assert "no play 'Dance'" in message and "TrackTargetBC" in message
    error_of(post("/api/teams/all/call", json={"play": "Dance"}), 400)
    assert "must be" in error_of(post("/api/vehicles/uav-1/call", json={"play": 3}), 400)
    assert "missing field play" in error_of(post("/api/vehicles/uav-1/call", json={}), 400)
    error_of(post("/api/vehicles/uav-1/call", json={"play": None, "vehicle": "uav-2"}), 400)
    headers = {"content-type": "application/json"}
    error_of(post("/api/vehicles/uav-1/call", content=b"{play: 1}", headers=headers), 400)
    error_of(post("/api/vehicles/uav-1/call", content=b'"TrackTargetBC"', headers=headers), 400)
    assert "no such resource" in error_of(client.get("/api/nothing"), 404)
    error_of(client.get("/api/vehicles/uav-1/call"), 405)
    error_of(client.get("/api/vehicles/uav-1/timeline", params={"after": "x"}), 400)
    error_of(client.get("/api/alerts", params={"after": "-1"}), 400)
    error_of(client.get("/api/vehicles/uav-9"), 404)
    error_of(client.get("/api/vehicles/uav-9/timeline"), 404)


def test_cross_origin_and_foreign_hosts_are_refused(client: TestClient) -> None:
    evil = {"Origin": "http://evil.example"}
    body = {"role": "operator", "key": KEY}
    assert "cross-origin" in error_of(client.post("/api/login", json=body, headers=evil), 403)
    same = {"Origin": BASE}
    assert client.post("/api/login", json=body, headers=same).status_code == 200
    error_of(client.post("/api/vehicles/uav-1/call", json={"play": None}, headers=evil), 403)
    response = client.get("/api/state", headers={"Host": "evil.example"})
    assert response.status_code == 400  # DNS rebinding: the Host header is checked
    with (
        pytest.raises(WebSocketDisconnect) as closed,
        client.websocket_connect(WS, headers=evil) as ws,
    ):
        ws.receive_json()
    assert closed.value.code == 1008  # policy violation (uvicorn answers HTTP 403)


# --- fault injection and alerts ----------------------------------------------------------


def test_fuel_failure_triggers_the_refuel_contingency_and_alerts(
    client: TestClient, console: tuple[EmbeddedBackend, Console]
) -> None:
    backend, _ = console
    sign_in(client, name="trainer")
    client.post("/api/vehicles/uav-1/call", json={"play": "TrackTargetBC"})
    assert eventually(lambda: vehicle(client, "uav-1")["region"] == "R_BC")
    response = client.post("/api/vehicles/uav-1/sensors", json={"sensor": "Fuel", "value": False})
    assert response.status_code == 200, response.text
    assert eventually(
        lambda: (
            "Refuel" in (v := vehicle(client, "uav-1"))["behaviors"]
            and v["contingency"] == "refuel"
        )
    ), vehicle(client, "uav-1")
    assert vehicle(client, "uav-1")["failed"] == ["Fuel"]
    kinds = [a["kind"] for a in client.get("/api/alerts").json()]
    assert "health-failed" in kinds and "contingency" in kinds
    contingency = next(a for a in client.get("/api/alerts").json() if a["kind"] == "contingency")
    assert "Refuel" in contingency["message"] and contingency["vehicle"] == "uav-1"
    # refuelling in R_CS restores the fuel; the play resumes
    assert eventually(lambda: vehicle(client, "uav-1")["region"] == "R_BC", timeout=20)
    kinds = [a["kind"] for a in client.get("/api/alerts").json()]
    assert "health-restored" in kinds and "contingency-over" in kinds
    (sent,) = records(backend, "sensors-sent")
    assert sent["values"] == {"Fuel": False} and sent["console"]["user"] == "trainer"
    activity = client.get("/api/activity").json()
    assert any("trainer (operator) failed Fuel on uav-1" in a["message"] for a in activity)


def test_sensor_injection_validation_and_mission_sensors(client: TestClient) -> None:
    sign_in(client)
    post = client.post
    message = error_of(
        post("/api/vehicles/uav-1/sensors", json={"sensor": "Rain", "value": True}), 400
    )
    assert "no sensor 'Rain'" in message and "Fuel" in message
    error_of(post("/api/vehicles/uav-1/sensors", json={"sensor": "Fuel", "value": "no"}), 400)
    error_of(post("/api/vehicles/uav-1/sensors", json={"sensor": "Fuel", "value": 0}), 400)
    error_of(post("/api/vehicles/uav-1/sensors", json={"sensor": "Fuel"}), 400)
    error_of(post("/api/vehicles/uav-7/sensors", json={"sensor": "Fuel", "value": False}), 404)
    # raising Target in R_BC: the play's second behavior, TrackTarget
    post("/api/vehicles/uav-1/call", json={"play": "TrackTargetBC"})
    assert eventually(lambda: vehicle(client, "uav-1")["region"] == "R_BC")
    assert post("/api/vehicles/uav-1/sensors", json={"sensor": "Target", "value": True}).is_success
    assert eventually(lambda: vehicle(client, "uav-1")["behaviors"] == ["TrackTarget"])
    assert post("/api/vehicles/uav-1/sensors", json={"sensor": "Target", "value": None}).is_success
    assert eventually(lambda: vehicle(client, "uav-1")["behaviors"] == ["SearchArea"])


def test_an_assumption_violation_is_alerted(client: TestClient) -> None:
    sign_in(client)
    # G((DataOut & !DeliverData) -> X DataOut): storage may not empty by itself
    url = "/api/vehicles/uav-2/sensors"
    assert client.post(url, json={"sensor": "DataOut", "value": True}).is_success
    assert eventually(lambda: vehicle(client, "uav-2")["sensors"]["DataOut"] is True)
    assert client.post(url, json={"sensor": "DataOut", "value": False}).is_success
    alerts = eventually(
        lambda: [a for a in client.get("/api/alerts").json() if a["kind"] == "assumption"]
    )
    assert alerts and alerts[0]["vehicle"] == "uav-2" and alerts[0]["level"] == "danger"


def test_a_lost_vehicle_is_alerted_and_found_again(
    client: TestClient, console: tuple[EmbeddedBackend, Console]
) -> None:
    backend, _ = console
    backend.runner.kill("uav-3")
    assert eventually(lambda: vehicle(client, "uav-3")["link"] == "lost")
    alerts = client.get("/api/alerts").json()
    assert any(a["kind"] == "lost" and a["vehicle"] == "uav-3" for a in alerts)
    sign_in(client)
    backend.runner.restart("uav-3")
    assert eventually(lambda: vehicle(client, "uav-3")["link"] == "up")
    assert eventually(lambda: vehicle(client, "uav-3")["boots"] == 2)
    assert any(a["kind"] == "found" for a in client.get("/api/alerts").json())


def test_a_restarted_vehicle_gets_its_play_back_from_the_console(
    client: TestClient, console: tuple[EmbeddedBackend, Console]
) -> None:
    """A play called in the console is called again when its vehicle comes back from a
    restart with no play, and the activity feed says so."""
    backend, _ = console
    sign_in(client)
    answer = client.post("/api/vehicles/uav-3/call", json={"play": "SearchForest"})
    assert answer.is_success, answer.text
    assert eventually(lambda: vehicle(client, "uav-3")["play"] == "SearchForest")
    backend.runner.kill("uav-3")
    assert eventually(lambda: vehicle(client, "uav-3")["link"] == "lost")
    backend.runner.restart("uav-3")
    assert eventually(lambda: vehicle(client, "uav-3")["boots"] == 2)
    assert eventually(lambda: vehicle(client, "uav-3")["play"] == "SearchForest")
    activity = client.get("/api/activity").json()
    assert any("uav-3 restarted: its play SearchForest" in a["message"] for a in activity)


class FieldBackend(ConsoleBackend):
    """A fleet whose uav-1 is a real (not simulated) vehicle and whose other vehicles
    have not been seen: what the console meets over Zenoh."""

    mode = "zenoh"

    def __init__(self, fleet: Fleet) -> None:
        super().__init__(fleet, fleet.key())
        network = EmbeddedNetwork()
        self.bus = network.bus()
        self.log = None
        self.monitor = FleetMonitor(fleet, self.bus, key=self.key)
        self.operator = self._make_operator(self.bus)
        self.agent = VehicleAgent(
            fleet, "uav-1", isr_controller(), network.bus(), key=self.key, simulate=False
        )
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.agent.run, kwargs={"stop": self.stop})

    def start(self) -> FieldBackend:
        self.monitor.start()
        self.agent.start()
        self.thread.start()
        return self

    def close(self) -> None:
        self.stop.set()
        self.thread.join(timeout=5)
        self.agent.stop()
        self.monitor.close()
        self.bus.close()

    def describe(self) -> str:
        return "a field test"


def test_real_and_unseen_vehicles(tmp_path: Path) -> None:
    backend = FieldBackend(load_fleet(console_fleet(tmp_path))).start()
    try:
        console = Console(backend, ack_timeout=0.5)
        with TestClient(console.app, base_url=BASE) as client:
            assert eventually(lambda: vehicle(client, "uav-1")["link"] == "up")
            sign_in(client)
            status = vehicle(client, "uav-1")
            assert status["simulated"] is False and status["position"] is None
            url = "/api/vehicles/uav-1/sensors"
            body = {"sensor": "Fuel", "value": False}
            assert "not simulated" in error_of(client.post(url, json=body), 409)
            url = "/api/vehicles/uav-2/sensors"
            assert "not been seen" in error_of(client.post(url, json=body), 409)
            assert vehicle(client, "uav-2")["link"] == "unseen"
            # a call that nobody acknowledges: 202
            response = client.post("/api/vehicles/uav-2/call", json={"play": "SearchForest"})
            assert response.status_code == 202
            assert response.json()["acknowledged"] == {"uav-2": False}
            response = client.post("/api/vehicles/uav-1/call", json={"play": "SearchForest"})
            assert response.status_code == 200
            assert eventually(lambda: vehicle(client, "uav-1")["play"] == "SearchForest")
            assert client.get("/api/fleet").json()["mode"] == "zenoh"
    finally:
        backend.close()


# --- the WebSocket -------------------------------------------------------------------------


def test_websocket_feed(client: TestClient) -> None:
    with client.websocket_connect(WS) as ws:
        hello = ws.receive_json()
        assert hello["type"] == "hello" and hello["session"]["role"] == "observer"
        snapshot = ws.receive_json()
        assert snapshot["type"] == "snapshot"
        assert [v["vehicle"] for v in snapshot["vehicles"]] == ["uav-1", "uav-2", "uav-3"]
        assert set(snapshot["timelines"]) == {"uav-1", "uav-2", "uav-3"}
        sign_in(client)
        client.post("/api/vehicles/uav-1/call", json={"play": "TrackTargetBC"})
        seen: dict[str, Any] = {}
        for _ in range(400):  # bounded: messages arrive at least every few seconds
            message = ws.receive_json()
            if message["type"] == "vehicle" and message["vehicle"]["vehicle"] == "uav-1":
                seen.setdefault("samples", []).extend(message["samples"])
                if message["vehicle"]["region"] == "R_BC":
                    seen["vehicle"] = message["vehicle"]
            if message["type"] == "activity":
                seen["activity"] = message["activity"]
            if "vehicle" in seen and "activity" in seen:
                break
        assert seen["vehicle"]["play"] == "TrackTargetBC"
        assert "called TrackTargetBC" in seen["activity"]["message"]
        numbers = [s["n"] for s in seen["samples"]]
        assert numbers == sorted(set(numbers))  # each sample once, in order
        ws.send_text("not json")
        assert _next(ws, "error")["message"].startswith("not valid JSON")
        ws.send_text('{"type": ' + "[" * 2000 + "]" * 2000 + "}")
        assert "nested deeper" in _next(ws, "error")["message"]  # and the socket stays open
        ws.send_json({"type": "call", "play": "SearchForest"})
        assert "over HTTP" in _next(ws, "error")["message"]
        ws.send_json({"type": "ping"})
        assert isinstance(_next(ws, "pong")["time"], float)
        ws.send_bytes(b"\x00")
        assert _next(ws, "error")["type"] == "error"
        ws.send_json({"type": "snapshot"})
        assert len(_next(ws, "snapshot")["vehicles"]) == 3


def _next(ws: Any, kind: str) -> dict[str, Any]:
    for _ in range(500):
        message: dict[str, Any] = ws.receive_json()
        if message["type"] == kind:
            return message
    raise AssertionError(f"no {kind} message")


# --- the design view ------------------------------------------------------------------------


def test_design_of_the_fleet_playbook(client: TestClient) -> None:
    listing = client.get("/api/playbooks").json()
    ids = [p["id"] for p in listing]
    assert ids == ["isr-demo", "far-mission-sensor"]
    assert listing[0]["vehicles"] == ["uav-1", "uav-2", "uav-3"] and listing[0]["in_fleet"]
    assert listing[1]["in_fleet"] is False
    data = client.get("/api/playbooks/isr-demo").json()
    assert data["realizable"] is True and data["explanation"] is None
    assert data["controller"]["kind"] == "symbolic" and data["controller"]["bdd_nodes"] > 0
    tables = data["tables"]
    assert tables["play_columns"] == [
        "Command",
        "Behavior 1",
        "Region 1",
        "Mission Sensor",
        "Behavior 2",
        "Region 2",
        "Health Sensors",
    ]
    row = tables["plays"][0]
    assert row["Command"] == "TrackTargetBC" and row["Region 1"] == "R_BC"
    assert row["Mission Sensor"] == "Target" and row["Health Sensors"] == "Fuel, Sensor"
    assert tables["contingency_columns"][1:] == [
        "Health False",
        "Health True",
        "Contingency Behavior",
        "Region",
    ]
    (contingency,) = tables["contingencies"]
    assert contingency["Health False"] == "Fuel" and contingency["Region"] == "R_CS"
    spec = data["spec"]
    assert spec["format"] == "playcall-spec"
    liveness = spec["parts"]["sys_liveness"]
    assert any(p["kind"] == "play" for f in liveness for p in f["provenance"])
    error_of(client.get("/api/playbooks/nothing"), 404)


def test_design_of_an_unrealizable_playbook(client: TestClient) -> None:
    data = client.get("/api/playbooks/far-mission-sensor").json()
    assert data["realizable"] is False
    explanation = data["explanation"]
    assert explanation["core"] and explanation["minimal"]
    assert explanation["counterplay"]["steps"]
    assert explanation["suggestions"]
    assert data["fleet_vehicles"] == []


def test_checking_a_draft(client: TestClient) -> None:
    text = UNREALIZABLE.read_text(encoding="utf-8")
    data = client.post("/api/playbooks/check", json={"yaml": text}).json()
    assert data["realizable"] is False and data["explanation"]["counterplay"]
    assert data["source"] == "<draft>"
    broken = text.replace("region_1: A", "region_1: Nowhere")
    response = client.post("/api/playbooks/check", json={"yaml": broken})
    message = error_of(response, 400)
    assert "error" in message
    diagnostics = response.json()["diagnostics"]
    assert diagnostics and "Nowhere" in diagnostics[0]["text"]
    error_of(client.post("/api/playbooks/check", json={"yaml": "x" * 300_000}), 400)
    error_of(client.post("/api/playbooks/check", json={"text": "playbook: x"}), 400)


def test_state_snapshot(client: TestClient, console: tuple[EmbeddedBackend, Console]) -> None:
    snapshot = client.get("/api/state").json()
    assert {"vehicles", "timelines", "trails", "alerts", "activity", "time"} <= set(snapshot)
    uav = snapshot["vehicles"][0]
    assert uav["link"] == "up" and uav["simulated"] is True
    assert uav["fsa_state"] is not None and uav["position"] == [5.0, 6.0]
    assert uav["sensors"] == {"DataOut": False, "Fuel": True, "Sensor": True, "Target": False}
    assert client.get("/api/vehicles").json()[2]["vehicle"] == "uav-3"
    assert console[0].mission_time() > 0
