"""The team coordinator in the real fleet (docs/team.md, "In the fleet").

The demo (`playcall fleet examples/isr/team.yaml`, a real process, faster than real time)
is read back from its mission log: the bodies' region records say that no two UAVs were
ever in R_CS, that the two trackers low on fuel at once refuelled one after the other,
and that R_BC stayed covered from the moment it was first covered; the log replays.
A vehicle killed while it holds R_CS: the coordinator alerts, the safe fallback keeps
R_CS reserved (a third UAV that needs it waits), the console's API shows it, and it ends
when the vehicle is back. Directives are signed messages: forged ones are refused.
The coordinator's status is published on the bus (signed): another station's feed
follows it, and refuses forged, malformed, foreign and stale statuses.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml
from starlette.testclient import TestClient

from playcall.console.app import Console
from playcall.console.backend import EmbeddedBackend
from playcall.fleet.directed import DirectedStepper, directed_vehicles
from playcall.fleet.loader import load_fleet
from playcall.fleet.messages import (
    Directive,
    Keys,
    Rejected,
    TeamStatus,
    decode,
    encode,
    new_nonce,
    parse_directive,
    parse_team_status,
    sign,
)
from playcall.fleet.missionlog import Record, read_records, replay
from playcall.fleet.operator import FleetMonitor
from playcall.fleet.runner import EmbeddedFleet
from playcall.fleet.teamfeed import TeamStatusFeed
from playcall.fleet.teamrun import STATUS_STALE_S
from tests.conftest import ROOT
from tests.test_fleet_helpers import KEY

TEAM = ROOT / "examples" / "isr" / "team.yaml"
PLAYCALL = Path(sys.executable).with_name("playcall")
BC_TEAM = ("uav-1", "uav-2")
SCALE = 5.0
WAIT = 15.0


def eventually(predicate: Callable[[], bool], timeout: float = WAIT) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return predicate()


def _occupancy(records: list[Record]) -> Iterator[tuple[Record, dict[str, str | None]]]:
    """Where every body is after each record (commit order), from the region records."""
    where: dict[str, str | None] = {}
    for record in records:
        if record.kind == "region" and record.vehicle is not None:
            where[record.vehicle] = record.data.get("to")
        yield record, dict(where)


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> tuple[str, list[Record], Path]:
    """`playcall fleet examples/isr/team.yaml` for 50 mission seconds (10 s of wall
    time at --time-scale 5)."""
    work = tmp_path_factory.mktemp("demo")
    log = work / "demo.db"
    done = subprocess.run(
        [
            str(PLAYCALL),
            "fleet",
            str(TEAM),
            "--duration",
            "10",
            "--time-scale",
            str(SCALE),
            "--status-every",
            "2",
            "--log",
            str(log),
        ],
        capture_output=True,
        text=True,
        cwd=work,
        timeout=120,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
        check=False,
    )
    assert done.returncode == 0, done.stderr
    return done.stdout, read_records([log]), log


def test_the_demo_never_has_two_uavs_at_the_station(
    demo: tuple[str, list[Record], Path],
) -> None:
    _, records, _ = demo
    entries = [r for r in records if r.kind == "region" and r.data.get("to") == "R_CS"]
    assert {r.vehicle for r in entries} >= set(BC_TEAM)  # both trackers went to refuel
    for record, where in _occupancy(records):
        inside = [v for v, region in where.items() if region == "R_CS"]
        assert len(inside) <= 1, (record.id, inside)


def test_the_demo_refuels_one_after_the_other_while_rbc_stays_covered(
    demo: tuple[str, list[Record], Path],
) -> None:
    _, records, _ = demo
    faults = [r for r in records if r.kind == "fault" and r.vehicle in BC_TEAM]
    assert {r.vehicle for r in faults} == set(BC_TEAM)  # low on fuel at once
    after = max(r.id or 0 for r in faults)
    # each tracker's refuel: from entering R_CS to its tank reading full again
    refuels: dict[str, tuple[int, int]] = {}
    for vid in BC_TEAM:
        enter = next(
            r.id
            for r in records
            if (r.id or 0) > after
            and r.kind == "region"
            and r.vehicle == vid
            and r.data.get("to") == "R_CS"
        )
        full = next(
            r.id
            for r in records
            if (r.id or 0) > (enter or 0)
            and r.kind == "sensors"
            and r.vehicle == vid
            and r.data.get("values", {}).get("Fuel") is True
        )
        assert enter is not None and full is not None
        refuels[vid] = (enter, full)
    first, second = sorted(refuels.values())
    assert first[1] < second[0], refuels  # serialized: the second starts after the first
    # R_BC covered from the first arrival of a tracker to the end (the call never ends)
    covered_from = next(
        r.id
        for r, where in _occupancy(records)
        if any(where.get(v) == "R_BC" for v in BC_TEAM)
    )
    for record, where in _occupancy(records):
        if (record.id or 0) >= (covered_from or 0):
            assert any(where.get(v) == "R_BC" for v in BC_TEAM), record.id
    # the swaps were gated: a tracker leaving R_BC waited for its relief
    holds = [r.data for r in records if r.kind == "team-hold"]
    assert any(h["constraint"] == "bc-watched" for h in holds)


def test_the_demo_prints_the_constraints_and_its_log_replays(
    demo: tuple[str, list[Record], Path],
) -> None:
    out, records, log = demo
    assert "team coordinator: the joint controller of uav-1, uav-2, uav-3" in out
    assert "one-at-cs: R_CS held by" in out
    assert "bc-watched: R_BC covered by" in out
    boots = [r for r in records if r.kind == "boot" and r.source.startswith("coordinator:")]
    assert len(boots) == 1 and boots[0].data["vehicles"] == ["uav-1", "uav-2", "uav-3"]
    assert any(r.kind == "directed" for r in records)
    result = replay([log])
    assert result.ok, result.summary()
    assert "coordinator:isr-team" in result.vehicles and result.transitions > 5


# --- a vehicle lost while it holds the station ------------------------------------------


def _lost_fleet(tmp_path: Path) -> Path:
    """The demo fleet with uav-1 alone low on fuel (it goes to R_CS), nothing scripted
    for uav-3."""
    text = TEAM.read_text(encoding="utf-8")
    text = text.replace("playbook: playbook.yaml", f"playbook: {TEAM.parent / 'playbook.yaml'}")
    text = text.replace("    - {at: 12, vehicle: uav-2, fail: Fuel}\n", "")
    text = text.replace(
        "    - {at: 12, vehicle: uav-1, fail: Fuel}", "    - {at: 6, vehicle: uav-1, fail: Fuel}"
    )
    text = text.replace("  - {at: 4, call: SearchForest, vehicle: uav-3}\n", "")
    path = tmp_path / "lost.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def team_fleet(
    directory: Path,
    *,
    refuel_rate: float | None = None,
    port: int | None = None,
    source: Path = TEAM,
) -> Path:
    """examples/isr/team.yaml (or ``source``) for the tests that make the calls and
    faults themselves:
    its playbook by absolute path, the test key, no faults and no script; optionally a
    slow refuel (a UAV low on fuel holds R_CS for long) and a Zenoh endpoint on
    loopback (``port``: listen there, and connect there)."""
    data = yaml.safe_load(source.read_text(encoding="utf-8"))
    for spec in data["vehicles"].values():
        spec["playbook"] = str(source.parent / spec["playbook"])
    data["key"] = KEY
    data["world"].pop("faults", None)
    data.pop("script", None)
    if refuel_rate is not None:
        data["world"]["refuel_rate"] = refuel_rate
    if port is not None:
        endpoint = f"tcp/127.0.0.1:{port}"
        data["zenoh"] = {"listen": [endpoint], "connect": [endpoint]}
    path = directory / f"{source.stem}-test.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def _where(runner: EmbeddedFleet, vehicle: str) -> Any:
    return (runner.monitor.status(vehicle).state or {}).get("physical_region")


def test_a_vehicle_lost_at_the_station_runs_the_safe_fallback(tmp_path: Path) -> None:
    fleet = load_fleet(_lost_fleet(tmp_path))
    assert directed_vehicles(fleet) == ("uav-1", "uav-2", "uav-3")
    runner = EmbeddedFleet(fleet, log_path=tmp_path / "lost.db", time_scale=SCALE)
    team = runner.team
    assert team is not None
    runner.start()
    try:
        assert eventually(lambda: not runner.step_script() and _where(runner, "uav-1") == "R_CS")
        runner.kill("uav-1")
        assert eventually(lambda: team.status()["fallback"])
        status = team.status()
        assert status["lost"] == {"uav-1": ["R_CS"]} or "R_CS" in status["lost"]["uav-1"]
        (alert,) = [a for a in team.alerts if a["kind"] == "team-lost"]
        assert alert["level"] == "danger" and alert["vehicle"] == "uav-1"
        assert "while holding R_CS (one-at-cs)" in alert["message"]
        assert "Safe fallback: " in alert["message"]
        at_cs = next(c for c in status["constraints"] if c["name"] == "one-at-cs")
        assert at_cs["regions"][0]["reserved"] == ["uav-1"]
        # uav-3 now needs the station (to refuel): it waits while R_CS is reserved
        runner.operator.inject("uav-3", {"Fuel": False})
        assert eventually(lambda: team.status()["step"] > status["step"])
        time.sleep(2.0)  # 10 mission seconds: time enough to fly there
        assert _where(runner, "uav-3") != "R_CS"
        # uav-1 is back (at its start): the reservation is lifted, uav-3 may refuel
        runner.restart("uav-1")
        assert eventually(lambda: not team.status()["fallback"])
        assert eventually(lambda: _where(runner, "uav-3") == "R_CS", 30.0)
    finally:
        runner.close()
    records = read_records([tmp_path / "lost.db"])
    fallback = [r.data for r in records if r.kind == "team-fallback"]
    assert [f["event"] for f in fallback] == ["start", "end"]
    assert fallback[0]["vehicle"] == "uav-1" and "R_CS" in fallback[0]["reserved"]
    assert any(r.kind == "team-alert" and r.data["kind"] == "team-lost" for r in records)
    for record, where in _occupancy(records):  # uav-1 was in R_CS when it was killed
        inside = [v for v, region in where.items() if region == "R_CS" and v != "uav-1"]
        assert len(inside) <= 1, record.id
    assert replay([tmp_path / "lost.db"]).ok


def test_the_console_shows_the_constraints_and_the_lost_vehicle_alert(tmp_path: Path) -> None:
    fleet = load_fleet(_lost_fleet(tmp_path))
    backend = EmbeddedBackend(fleet, log_path=tmp_path / "console.db", time_scale=SCALE)
    console = Console(backend, allowed_hosts=["127.0.0.1", "localhost"], play_script=True)
    backend.start()
    try:
        with TestClient(console.app, base_url="http://127.0.0.1") as client:
            described = client.get("/api/fleet").json()
            assert [c["name"] for c in described["constraints"]][:2] == ["one-at-cs", "bc-watched"]

            def team() -> dict[str, Any]:
                response = client.get("/api/team")
                assert response.status_code == 200, response.text
                data: dict[str, Any] = response.json()
                return data

            def coverage() -> str:
                c = next(c for c in team()["constraints"] if c["name"] == "bc-watched")
                return str(c["indicator"])

            assert eventually(lambda: coverage() == "covered")
            assert eventually(lambda: _where(backend.runner, "uav-1") == "R_CS")
            at_cs = next(c for c in team()["constraints"] if c["name"] == "one-at-cs")
            assert at_cs["regions"][0]["holders"] == ["uav-1"]
            assert client.get("/api/state").json()["team"]["team"] == "isr-team/team"
            backend.runner.kill("uav-1")
            assert eventually(lambda: team()["fallback"])
            alerts = client.get("/api/alerts").json()
            lost = [a for a in alerts if a["kind"] == "team-lost"]
            assert lost and "R_CS" in lost[0]["message"] and lost[0]["level"] == "danger"
            with client.websocket_connect("ws://127.0.0.1/api/ws") as ws:
                snapshot = ws.receive_json()
                while snapshot["type"] != "snapshot":
                    snapshot = ws.receive_json()
                assert snapshot["team"]["fallback"]
    finally:
        backend.close()


def test_fleets_without_constraints_have_no_coordinator(tmp_path: Path) -> None:
    fleet = load_fleet(ROOT / "examples" / "isr" / "fleet.yaml")
    assert directed_vehicles(fleet) == ()
    backend = EmbeddedBackend(fleet, log_path=tmp_path / "plain.db")
    console = Console(backend, allowed_hosts=["127.0.0.1"])
    assert backend.team is None
    with TestClient(console.app, base_url="http://127.0.0.1") as client:
        response = client.get("/api/team")
        assert response.status_code == 404 and "no team constraints" in response.json()["error"]


# --- directives: the messages -----------------------------------------------------------


def test_directives_are_parsed_strictly_and_signed() -> None:
    directive = Directive("isr", "uav-1", "coordinator-x", 0, 1, "n", 3, 7, (("region", 1),))
    assert parse_directive(directive.body()) == directive
    for bad in (
        {**directive.body(), "type": "call"},
        {**directive.body(), "values": {"region": -1}},
        {**directive.body(), "values": {"region": True}},
        {**directive.body(), "state": "seven"},
        {**directive.body(), "events": [3]},
        {**directive.body(), "step": -2},
    ):
        with pytest.raises(Rejected):
            parse_directive(bad)
    assert Keys("isr").directive("uav-1") == "playcall/isr/uav-1/directive"


def test_a_directed_vehicle_refuses_forged_and_wrong_directives(tmp_path: Path) -> None:
    fleet = load_fleet(TEAM)
    runner = EmbeddedFleet(fleet, log_path=tmp_path / "forged.db")
    runner.start()
    try:
        assert eventually(lambda: runner.team is not None and runner.team.status()["started"])
        agent = runner.agents["uav-3"]
        team_sender = runner.team.sender if runner.team is not None else ""
        assert isinstance(agent.stepper, DirectedStepper)
        keys = Keys(fleet.name)
        now = int(time.time() * 1000)
        good = Directive(fleet.name, "uav-3", "intruder", 0, now, "n1", 1, 0, (("region", 2),))
        agent.handle("directive", keys.directive("uav-3"), encode(sign(b"x" * 32, good.body())))
        other = Directive(fleet.name, "uav-3", "intruder", 1, now, "n2", 1, 0, (("nope", 1),))
        key = runner.key
        agent.handle("directive", keys.directive("uav-3"), encode(sign(key, other.body())))
        wrong = Directive(fleet.name, "uav-2", "intruder", 2, now, "n3", 1, 0, (("region", 2),))
        agent.handle("directive", keys.directive("uav-3"), encode(sign(key, wrong.body())))
        counters = agent.counters
        assert counters.get("rejected-forged") == 1
        assert counters.get("rejected-malformed") == 1
        assert counters.get("rejected-wrong-target") == 1
        time.sleep(0.3)
        applied = agent.stepper.applied
        assert applied is None or applied.sender == team_sender
    finally:
        runner.close()


# --- the coordinator's status on the bus -------------------------------------------------


def test_team_statuses_are_parsed_strictly(tmp_path: Path) -> None:
    runner = EmbeddedFleet(load_fleet(TEAM), log_path=tmp_path / "status.db")
    try:
        team = runner.team
        assert team is not None
        message = parse_team_status(decode(team.status_message()))
        assert message.sender == team.sender and message.fleet == "isr-team"
        assert message.status == team.status()
        assert Keys("isr-team").team_status == "playcall/isr-team/team/status"
        body = message.body()
        constraints = body["status"]["constraints"]
        at_cs, cover = constraints[0], constraints[1]
        for bad in (
            {**body, "type": "state"},
            {**body, "status": []},
            {**body, "seq": -1},
            {**body, "status": {**body["status"], "team": None}},
            {**body, "status": {**body["status"], "step": "one"}},
            {**body, "status": {**body["status"], "fallback": "no"}},
            {**body, "status": {**body["status"], "lost": {"uav-1": "R_CS"}}},
            {**body, "status": {**body["status"], "constraints": [{**at_cs, "kind": "most"}]}},
            {**body, "status": {**body["status"], "constraints": [{**at_cs, "regions": [{}]}]}},
            {**body, "status": {**body["status"], "constraints": [{**cover, "indicator": "?"}]}},
            {**body, "status": {**body["status"], "alerts": [{"id": 0}]}},
        ):
            with pytest.raises(Rejected) as error:
                parse_team_status(bad)
            assert error.value.reason == "malformed"
    finally:
        runner.close()


def test_another_station_follows_the_coordinator_status(tmp_path: Path) -> None:
    fleet = load_fleet(_lost_fleet(tmp_path))
    runner = EmbeddedFleet(fleet, log_path=tmp_path / "feed.db", time_scale=SCALE)
    team = runner.team
    assert team is not None
    now = [0.0]
    bus = runner.network.bus()  # another station on the same network
    monitor = FleetMonitor(fleet, bus, key=runner.key, log=runner.log)
    feed = TeamStatusFeed(fleet, bus, monitor, key=runner.key, clock=lambda: now[0])
    placeholder = feed.status()
    assert placeholder["remote"]["received"] is False and placeholder["step"] is None
    assert [c["name"] for c in placeholder["constraints"]] == [
        c.name for c in fleet.constraints
    ]
    runner.start()
    monitor.start()
    feed.start()
    try:
        assert eventually(lambda: runner.step_script() == [] and team.status()["started"])
        assert eventually(lambda: feed.status()["remote"]["received"])
        # it shows what the coordinator shows (within a publication)
        assert eventually(lambda: {**feed.status(), "remote": 0} == {**team.status(), "remote": 0})
        assert eventually(lambda: _where(runner, "uav-1") == "R_CS")
        runner.kill("uav-1")
        assert eventually(lambda: any(a["kind"] == "team-lost" for a in feed.alerts))
        assert [a["kind"] for a in feed.alerts].count("team-lost") == 1  # once per alert
        assert feed.status()["fallback"]
        # the coordinator stops: silent for long, its last status is stale
        team.close()
        assert feed.status()["remote"]["stale"] is False
        now[0] += STATUS_STALE_S + 1
        assert feed.status()["remote"]["stale"] is True
        # an older status of the same coordinator is dropped; stale and foreign ones
        # are refused and counted with the monitor's rejections
        keys = Keys(fleet.name)
        fake = {**team.status(), "step": 10**6}
        wall = int(time.time() * 1000)
        before = feed.received
        for message in (
            TeamStatus(fleet.name, team.sender, 0, wall, new_nonce(), fake),
            TeamStatus(fleet.name, "x", 0, wall - 10**6, new_nonce(), fake),
            TeamStatus("other", "x", 0, wall, new_nonce(), fake),
        ):
            bus.publish(keys.team_status, encode(message.signed(runner.key)))
        assert feed.rejected == {"stale": 1, "wrong-fleet": 1}
        assert monitor.rejected == {"stale": 1, "wrong-fleet": 1}
        assert feed.received == before and feed.status()["step"] != 10**6
        assert feed.status()["fallback"]
    finally:
        feed.close()
        monitor.close()
        runner.close()


def test_time_scale_is_for_the_embedded_fleet_only() -> None:
    done = subprocess.run(
        [str(PLAYCALL), "fleet", str(TEAM), "--zenoh", "--time-scale", "3"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 2 and "--time-scale" in done.stderr
