"""The console's parts on their own: sessions, the live picture's alerts and bounds,
the time-scaled fleet, the design data, and serving over real HTTP and WebSocket."""

from __future__ import annotations

import itertools
import json
import math
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import httpx2
import pytest
from websockets.sync.client import connect

from playcall.console.auth import (
    FREE_FAILURES,
    LOCKOUT_BASE_S,
    LOCKOUT_MAX_S,
    MAX_OBSERVER_SESSIONS,
    MAX_OPERATOR_SESSIONS,
    OBSERVER_BURST,
    OBSERVER_TOTAL_BURST,
    AuthError,
    Sessions,
    clean_name,
)
from playcall.console.backend import EmbeddedBackend
from playcall.console.design import DesignLibrary, DraftError, analyse_text, playbook_tables
from playcall.console.live import MAX_TRAIL, LiveState, fleet_kits, kit_from_controller
from playcall.console.server import (
    ConsoleError,
    ConsoleServer,
    allowed_hosts,
    bind,
    is_loopback,
    trusted_proxies,
    ws_protocol,
)
from playcall.fleet.loader import load_fleet
from playcall.fleet.missionlog import read_records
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
    clock = Clock()
    sessions = Sessions(KEY.encode(), clock=clock)
    for index in range(MAX_OBSERVER_SESSIONS + 5):
        clock.now += 1.0  # within the rate limits: one a second, each from its own address
        sessions.login("observer", None, "x", f"10.0.{index // 256}.{index % 256}")
    assert sessions.count("observer") == MAX_OBSERVER_SESSIONS
    assert (
        sessions.check_key(KEY) and not sessions.check_key(KEY[:-1]) and not sessions.check_key("")
    )
    with pytest.raises(AuthError) as error:
        sessions.login("root", None, None, "r")
    assert error.value.status == 400
    assert clean_name(None, "observer") == "observer"
    with pytest.raises(AuthError):
        clean_name("bell\x07", "observer")


def test_observer_sign_ins_never_end_an_operator_session() -> None:
    clock = Clock()
    sessions = Sessions(KEY.encode(), clock=clock)
    token, _ = sessions.login("operator", KEY, "alice", "127.0.0.1")
    refused = 0
    for index in range(2 * MAX_OBSERVER_SESSIONS + 1):
        clock.now += 0.5
        try:
            sessions.login("observer", None, None, f"10.1.{index // 256}.{index % 256}")
        except AuthError as error:
            assert error.status == 429 and error.retry_after_header is not None
            refused += 1
    assert refused > 0  # two a second is over the total rate
    assert sessions.count("observer") == MAX_OBSERVER_SESSIONS
    session = sessions.get(token)
    assert session is not None and session.may_act and session.operator == "operator"
    # operators evict only operators, the oldest first
    for _ in range(MAX_OPERATOR_SESSIONS):
        sessions.login("operator", KEY, "bob", "127.0.0.1")
    assert sessions.get(token) is None
    assert sessions.count("operator") == MAX_OPERATOR_SESSIONS


def test_observer_sign_ins_are_rate_limited_per_address_and_in_all() -> None:
    clock = Clock()
    sessions = Sessions(KEY.encode(), clock=clock)
    for _ in range(OBSERVER_BURST):
        sessions.login("observer", None, None, "10.0.0.1")
    with pytest.raises(AuthError) as error:
        sessions.login("observer", None, None, "10.0.0.1")
    assert error.value.status == 429
    wait = error.value.retry_after
    assert wait is not None and 0 < wait <= 60 / OBSERVER_BURST + 1e-9
    assert error.value.retry_after_header == str(math.ceil(wait))
    sessions.login("observer", None, None, "10.0.0.2")  # another address is not limited
    clock.now += wait
    sessions.login("observer", None, None, "10.0.0.1")  # a token came back
    # in all: a burst of distinct addresses runs dry too
    clock.now += 3600
    for index in range(OBSERVER_TOTAL_BURST):
        sessions.login("observer", None, None, f"10.2.0.{index}")
    with pytest.raises(AuthError) as error:
        sessions.login("observer", None, None, "10.3.0.1")
    assert error.value.status == 429 and error.value.retry_after is not None
    assert error.value.retry_after <= 1.0 + 1e-9


def test_wrong_keys_back_off_per_operator_and_address() -> None:
    clock = Clock()
    alice, bob = "alice-key-0123456789abcdef", "bob-key-0123456789abcdef00"
    sessions = Sessions({"alice": alice.encode(), "bob": bob.encode()}, clock=clock)

    def status(name: str | None, key: str, remote: str = "10.0.0.1") -> int:
        try:
            sessions.login("operator", key, name, remote)
        except AuthError as error:
            return error.status
        return 200

    assert status("alice", alice) == 200
    assert status(None, alice) == 400  # the name says who signs in
    assert status("mallory", alice) == 401  # no such operator, and never locked out
    assert [status("mallory", "guess") for _ in range(20)] == [401] * 20
    assert [status("alice", "guess") for _ in range(FREE_FAILURES)] == [401] * FREE_FAILURES
    assert status("alice", alice) == 429  # even the right key, while locked
    assert sessions.lockout("alice", "10.0.0.1") == pytest.approx(LOCKOUT_BASE_S)
    assert status("bob", bob) == 200  # another operator at that address
    assert status("alice", alice, "10.0.0.2") == 200  # alice at another address
    locks = []
    for _ in range(12):  # exponential backoff, capped
        clock.now += sessions.lockout("alice", "10.0.0.1")
        assert status("alice", "guess") == 401
        locks.append(sessions.lockout("alice", "10.0.0.1"))
    assert locks[:4] == [factor * LOCKOUT_BASE_S for factor in (2, 4, 8, 16)]
    assert max(locks) == LOCKOUT_MAX_S
    clock.now += LOCKOUT_MAX_S
    assert status("alice", alice) == 200  # the right key clears the count
    assert status("alice", "guess") == 401 and status("alice", alice) == 200
    token, session = sessions.login("operator", bob, "bob", "10.0.0.9")
    assert (session.name, session.operator) == ("bob", "bob")
    assert sessions.get(token) == session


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


def test_proxy_headers_are_believed_only_from_trusted_proxies(tmp_path: Path) -> None:
    """Through the real uvicorn server (the TestClient has no TCP peer): from loopback,
    X-Forwarded-For neither changes the address a call is attributed to nor gets round
    the wrong-key lockout, unless the console trusts that proxy."""
    assert trusted_proxies(["127.0.0.1, 10.0.0.0/24", "::1", "[::1]", "10.0.0.7/24"]) == (
        "127.0.0.1",
        "10.0.0.0/24",
        "::1",
    )
    with pytest.raises(ConsoleError, match="not an IP address or network"):
        trusted_proxies(["proxy.example"])
    backend, console = start(tmp_path, allowed_hosts=["127.0.0.1"], secure_cookie=True)
    login = {"role": "operator", "key": KEY, "name": "alice"}
    try:
        with (
            ConsoleServer(console.app) as server,
            httpx2.Client(base_url=server.url, timeout=10) as client,
        ):
            forged = {"X-Forwarded-For": "203.0.113.7", "X-Forwarded-Proto": "https"}
            signed_in = client.post("/api/login", json=login, headers=forged)
            assert signed_in.json()["remote"] == "127.0.0.1"
            assert "secure" in signed_in.headers["set-cookie"].lower()  # --cookie-secure
            token = {"Authorization": f"Bearer {signed_in.json()['token']}"}
            call = client.post(
                "/api/vehicles/uav-1/call", json={"play": None}, headers={**forged, **token}
            )
            assert call.json()["by"]["remote"] == "127.0.0.1"
            # a new forged address for every guess: still one address, locked out
            for index in range(FREE_FAILURES):
                guess = client.post(
                    "/api/login",
                    json={"role": "operator", "key": "guess"},
                    headers={"X-Forwarded-For": f"198.51.100.{index}"},
                )
                assert guess.status_code == 401
            locked = client.post(
                "/api/login", json=login, headers={"X-Forwarded-For": "198.51.100.99"}
            )
            assert locked.status_code == 429 and int(locked.headers["retry-after"]) >= 1
        with (
            ConsoleServer(console.app, trust_proxy=["127.0.0.1"]) as server,
            httpx2.Client(base_url=server.url, timeout=10) as client,
        ):
            signed_in = client.post("/api/login", json=login, headers=forged)
            assert signed_in.status_code == 200  # another client, behind the trusted proxy
            assert signed_in.json()["remote"] == "203.0.113.7"
            token = {"Authorization": f"Bearer {signed_in.json()['token']}"}
            call = client.post(
                "/api/vehicles/uav-1/call", json={"play": None}, headers={**forged, **token}
            )
            assert call.json()["by"]["remote"] == "203.0.113.7"
    finally:
        backend.close()
    assert backend.log is not None
    sent = [r.data for r in read_records([backend.log.path]) if r.kind == "call-sent"]
    assert [s["console"]["remote"] for s in sent] == ["127.0.0.1", "203.0.113.7"]
