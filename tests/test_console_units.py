"""The console's parts on their own: sessions, the live picture's alerts and bounds,
the time-scaled fleet, the design data, and serving over real HTTP and WebSocket."""

from __future__ import annotations

import itertools
import json
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import httpx2
import pytest
from websockets.sync.client import connect

from playcall.console.auth import MAX_SESSIONS, AuthError, Sessions, clean_name
from playcall.console.backend import EmbeddedBackend
from playcall.console.design import DesignLibrary, DraftError, analyse_text, playbook_tables
from playcall.console.live import MAX_TRAIL, LiveState, fleet_kits, kit_from_controller
from playcall.console.server import (
    ConsoleError,
    ConsoleServer,
    allowed_hosts,
    bind,
    is_loopback,
    ws_protocol,
)
from playcall.fleet.loader import load_fleet
from playcall.fleet.model import Fleet, FleetError
from playcall.fleet.operator import VehicleStatus
from playcall.playbook import load_playbook
from tests.test_console_helpers import KEY, UNREALIZABLE, console_fleet, eventually, start
from tests.test_fleet_helpers import ISR_PLAYBOOK, controller_file

# --- sessions ------------------------------------------------------------------------------


class Clock:
    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


def test_sessions_expire_and_sign_out() -> None:
    clock = Clock()
    sessions = Sessions(KEY.encode(), ttl=60, clock=clock)
    token, session = sessions.login("operator", KEY, " Alice   Smith ", "127.0.0.1")
    assert session.name == "Alice Smith" and session.may_act
    assert sessions.get(token) == session
    assert sessions.get("nope") is None and sessions.get(None) is None
    clock.now += 61
    assert sessions.get(token) is None
    token, _ = sessions.login("observer", None, None, "127.0.0.1")
    assert sessions.get(token) is not None and not sessions.get(token).may_act  # type: ignore[union-attr]
    assert sessions.logout(token) and not sessions.logout(token)
    assert sessions.get(token) is None


def test_sessions_are_bounded_and_keys_checked() -> None:
    sessions = Sessions(KEY.encode())
    for _ in range(MAX_SESSIONS + 5):
        sessions.login("observer", None, "x", "r")
    assert len(sessions) == MAX_SESSIONS
    assert (
        sessions.check_key(KEY) and not sessions.check_key(KEY[:-1]) and not sessions.check_key("")
    )
    with pytest.raises(AuthError) as error:
        sessions.login("root", None, None, "r")
    assert error.value.status == 400
    assert clean_name(None, "observer") == "observer"
    with pytest.raises(AuthError):
        clean_name("bell\x07", "observer")


# --- the live picture ------------------------------------------------------------------------


def _fleet(tmp_path: Path) -> Fleet:
    return load_fleet(console_fleet(tmp_path))


def _state(step: int, **fields: Any) -> dict[str, Any]:
    state: dict[str, Any] = {
        "boot": "b1",
        "step": step,
        "play": None,
        "region": "R_o",
        "physical_region": "R_o",
        "behaviors": [],
        "sensors": {"Fuel": True, "Sensor": True, "Target": False, "DataOut": False},
        "fallback": False,
        "events": [],
        "fsa_state": step,
        "sim": {"position": [5.0, 6.0], "fuel": 100.0, "storage": 0.0, "time": step / 10},
    }
    state.update(fields)
    return state


def test_alerts_follow_the_vehicle(tmp_path: Path) -> None:
    fleet = _fleet(tmp_path)
    clock = Clock()
    live = LiveState(fleet, fleet_kits(fleet), mission_time=lambda: clock.now - 1000)
    woken: list[int] = []
    live.on_change(lambda: woken.append(1))
    status = VehicleStatus("uav-1", alive=True, boot="b1", seq=0, state=_state(0))
    live.update(status)
    assert live.alerts() == [] and woken
    failed = {"Fuel": False, "Sensor": True, "Target": False, "DataOut": False}
    clock.now += 1
    live.update(replace(status, seq=1, state=_state(1, play="TrackTargetBC", sensors=failed)))
    clock.now += 1
    live.update(
        replace(
            status,
            seq=2,
            state=_state(2, play="TrackTargetBC", sensors=failed, behaviors=["Refuel"]),
        )
    )
    live.update(
        replace(status, seq=3, state=_state(3, events=["assumption-violation"], fallback=True))
    )
    live.update(replace(status, seq=4, state=_state(3, events=["assumption-violation"])))
    live.update(replace(status, alive=False, state=_state(3)))
    live.update(replace(status, alive=True, state=_state(3)))
    kinds = [a["kind"] for a in live.alerts()]
    assert kinds == [
        "health-failed",
        "contingency",
        "health-restored",
        "contingency-over",
        "assumption",
        "fallback",
        "resynchronized",
        "lost",
        "found",
    ]
    alerts = live.alerts()
    assert alerts[0]["t"] == 1.0 and alerts[0]["level"] == "danger"
    assert "instead of TrackTargetBC: Refuel in R_CS (Fuel failed)" in alerts[1]["message"]
    assert [a["id"] for a in live.alerts(after=7)] == [7, 8]
    timeline = live.timeline("uav-1")
    assert [s["n"] for s in timeline] == list(range(len(timeline)))
    assert timeline[1]["sensors"]["Fuel"] is False and timeline[2]["behaviors"] == ["Refuel"]
    assert live.vehicle("uav-1")["link"] == "up"


def test_changes_bring_a_client_up_to_date(tmp_path: Path) -> None:
    fleet = _fleet(tmp_path)
    live = LiveState(fleet, fleet_kits(fleet), mission_time=lambda: 0.0)
    snapshot, cursor = live.snapshot_and_cursor()
    assert snapshot["vehicles"][0]["link"] == "unseen"
    assert live.changes(cursor) == []
    status = VehicleStatus("uav-2", alive=True, boot="b1", seq=0, state=_state(0))
    live.update(status)
    for k in range(1, MAX_TRAIL + 50):
        sim = {"position": [5.0 + k * 0.1, 6.0], "fuel": 90.0, "storage": 0.0, "time": k}
        live.update(replace(status, seq=k, state=_state(0, sim=sim)))
    live.add_activity({"kind": "call", "message": "x"})
    messages = live.changes(cursor)
    kinds = [m["type"] for m in messages]
    assert kinds == ["vehicle", "activity"]
    assert messages[0]["vehicle"]["vehicle"] == "uav-2"
    trail = messages[0]["trail"]
    assert len(trail) == MAX_TRAIL  # bounded, the newest kept
    assert trail[-1]["n"] == live.trail("uav-2")[-1]["n"]
    assert all(abs(b["x"] - a["x"]) >= 0.05 for a, b in itertools.pairwise(trail))
    assert live.changes(cursor) == []
    assert messages[0]["vehicle"]["fuel"] == pytest.approx(0.9)


def test_kits_from_a_controller_file(tmp_path: Path) -> None:
    fleet = _fleet(tmp_path)
    kit = kit_from_controller(fleet, "uav-1", controller_file(tmp_path))
    assert kit.plays == ("TrackTargetBC", "SearchForest", "SearchForestPerimeter")
    assert set(kit.health_sensors) == {"Fuel", "Sensor"}
    assert set(kit.mission_sensors) == {"Target", "DataOut"}
    assert "Refuel" in kit.behaviors and "R_BC" in kit.regions


# --- the time-scaled embedded fleet -------------------------------------------------------


def test_time_scale_runs_the_simulation_faster(tmp_path: Path) -> None:
    backend, _ = start(tmp_path, time_scale=4.0)
    try:
        began = time.monotonic()
        agent = backend.runner.agents["uav-1"]
        assert eventually(lambda: agent.sim is not None and agent.sim.time >= 4.0, timeout=5)
        elapsed = time.monotonic() - began
        assert elapsed < 3.5  # 4 simulated seconds in about one (slower on a busy machine)
        assert backend.mission_time() >= 4.0
        assert "time x4" in backend.describe()
    finally:
        backend.close()


def test_embedded_backend_refuses_what_it_cannot_simulate(tmp_path: Path) -> None:
    fleet = _fleet(tmp_path)
    with pytest.raises(FleetError, match="time scale"):
        EmbeddedBackend(fleet, time_scale=0)
    with pytest.raises(FleetError, match="time scale"):
        EmbeddedBackend(fleet, time_scale=1000)
    startless = replace(fleet, vehicles=(replace(fleet.vehicles[0], start=None),))
    with pytest.raises(FleetError, match="start position"):
        EmbeddedBackend(startless)


# --- design data ---------------------------------------------------------------------------


def test_design_tables_and_library() -> None:
    playbook = load_playbook(ISR_PLAYBOOK)
    tables = playbook_tables(playbook)
    assert [p["Command"] for p in tables["plays"]] == list(playbook.commands)
    assert tables["plays"][0]["line"] > 0
    hub = next(r for r in tables["regions"] if r["hub"])
    assert hub["name"] == "R_o" and set(hub["neighbours"]) == {"R_CS", "R_BC", "R_F"}
    library = DesignLibrary()
    first = library.add(playbook, ("uav-1",))
    assert library.add(playbook, ("uav-2",)) == first  # the same playbook once
    assert library.entries[first].vehicles == ("uav-1", "uav-2")
    other = library.add(load_playbook(UNREALIZABLE))
    assert other == "far-mission-sensor"
    assert library.analysis(other) is library.analysis(other)  # computed once
    with pytest.raises(DraftError) as error:
        analyse_text("playbook: [")
    assert error.value.diagnostics
    with pytest.raises(DraftError, match="larger than"):
        analyse_text("#" * 300_000)


# --- serving ---------------------------------------------------------------------------


def test_loopback_and_hosts() -> None:
    assert is_loopback("127.0.0.1") and is_loopback("localhost") and is_loopback("::1")
    assert not is_loopback("0.0.0.0") and not is_loopback("example.org")
    assert allowed_hosts("127.0.0.1") == ["127.0.0.1", "localhost", "[::1]"]
    assert allowed_hosts("0.0.0.0") is None
    assert ws_protocol() == "websockets-sansio"  # not the deprecated legacy API
    with pytest.raises(ConsoleError, match="cannot listen"):
        bind("no-such-host.invalid", 0)


def test_serving_over_real_http_and_websocket(tmp_path: Path) -> None:
    backend, console = start(tmp_path, allowed_hosts=["127.0.0.1"])
    try:
        with ConsoleServer(console.app) as server:
            with httpx2.Client(base_url=server.url, timeout=10) as client:
                assert client.get("/api/health").json()["ok"] is True
                login = client.post("/api/login", json={"role": "operator", "key": KEY})
                assert "httponly" in login.headers["set-cookie"].lower()
                assert "samesite=strict" in login.headers["set-cookie"].lower()
                call = client.post("/api/vehicles/uav-3/call", json={"play": "SearchForest"})
                assert call.json()["acknowledged"] == {"uav-3": True}
            url = server.url.replace("http://", "ws://") + "/api/ws"
            with connect(url, open_timeout=10) as ws:
                assert json.loads(ws.recv(timeout=10))["type"] == "hello"
                assert json.loads(ws.recv(timeout=10))["type"] == "snapshot"
                for _ in range(300):
                    message = json.loads(ws.recv(timeout=10))
                    if message["type"] == "vehicle" and message["vehicle"]["region"] == "R_F":
                        break
                else:
                    raise AssertionError("uav-3 did not reach R_F")
            evil = {"Origin": "http://evil.example"}
            with pytest.raises(Exception, match="403"):
                connect(url, open_timeout=10, additional_headers=evil).close()
    finally:
        backend.close()
