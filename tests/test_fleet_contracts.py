"""Contracts mode in the fleet (docs/team.md, "Contracts mode in the fleet"): every
vehicle runs its own contract controller and passes the tokens of shared regions to its
ring neighbours over the bus; the operator's side only watches.

Real agents on a real bus throughout: the in-process bus driven turn by turn (so that a
vehicle can be lost at a chosen moment), the embedded fleet on its clock, and one
process per vehicle over Zenoh on loopback. Every run is checked on its mission log: no
two bodies in R_CS at any time, tokens passed around the ring, every pass taken once."""

from __future__ import annotations

import json
import sqlite3
import subprocess
import sys
import time
from collections.abc import Iterable, Sequence
from pathlib import Path

import pytest

from playcall.controller.jsonio import load_controller, save_controller
from playcall.fleet.agent import VehicleAgent
from playcall.fleet.bus import EmbeddedNetwork
from playcall.fleet.contractrun import ContractsRuntime, contract_controllers, fleet_team_mode
from playcall.fleet.loader import load_fleet
from playcall.fleet.messages import Keys, encode, sign
from playcall.fleet.missionlog import MissionLog
from playcall.fleet.model import FleetError
from playcall.fleet.operator import FleetMonitor
from playcall.fleet.rings import RingLink
from playcall.fleet.runner import EmbeddedFleet, ProcessFleet
from playcall.fleet.teamrun import render_team
from playcall.team.contracts import ContractError, RingEnd, ring_ends
from playcall.team.product import TeamError

ROOT = Path(__file__).resolve().parent.parent
ISR = ROOT / "examples" / "isr" / "playbook.yaml"
PLAYCALL = Path(sys.executable).with_name("playcall")
UAVS = ("uav-1", "uav-2", "uav-3")
RING = "one-at-cs"


def _fleet_file(tmp: Path, *, coverage: bool = False, port: int | None = None) -> Path:
    """Three ISR UAVs sharing R_CS (at most one at a time); two run low on fuel at 12 s."""
    extra = (
        "  - name: bc-watched\n    coverage: {team: bc-team, region: R_BC, while: TrackTargetBC}\n"
        if coverage
        else ""
    )
    zenoh = f"zenoh:\n  listen: [tcp/127.0.0.1:{port}]\n" if port is not None else ""
    path = tmp / "team-contracts.yaml"
    path.write_text(
        "fleet: isr-contracts\n"
        'key: "isr-demo-key-change-me-0123456789abcdef"\n'
        f"{zenoh}"
        "vehicles:\n"
        f"  uav-1: {{playbook: {ISR}, start: [5, 6]}}\n"
        f"  uav-2: {{playbook: {ISR}, start: [5, 8]}}\n"
        f"  uav-3: {{playbook: {ISR}, start: [11, 6]}}\n"
        "teams:\n  bc-team: [uav-1, uav-2]\n"
        "constraints:\n"
        f"  - name: {RING}\n    at_most: {{count: 1, in: R_CS}}\n"
        f"{extra}"
        "world:\n"
        "  seed: 7\n"
        "  targets:\n    - {name: truck, at: [8, 2]}\n"
        "  faults:\n"
        "    - {at: 12, vehicle: uav-1, fail: Fuel}\n"
        "    - {at: 12, vehicle: uav-2, fail: Fuel}\n"
        "script:\n"
        "  - {at: 2, call: TrackTargetBC, team: bc-team}\n"
        "  - {at: 4, call: SearchForest, vehicle: uav-3}\n",
        encoding="utf-8",
    )
    return path


@pytest.fixture(scope="module")
def fleet_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _fleet_file(tmp_path_factory.mktemp("contracts"))


@pytest.fixture(scope="module")
def contracts(fleet_path: Path) -> tuple[object, dict[str, object]]:
    return contract_controllers(load_fleet(fleet_path))


def _events(db: Path, kinds: Iterable[str]) -> list[tuple[str | None, str, dict]]:
    marks = ",".join("?" for _ in kinds)
    with sqlite3.connect(db) as conn:
        rows = conn.execute(
            f"SELECT vehicle, kind, data FROM events WHERE kind IN ({marks}) ORDER BY id",
            tuple(kinds),
        ).fetchall()
    return [(v, k, json.loads(d)) for v, k, d in rows]


def _refuelled(db: Path) -> set[str]:
    """The vehicles whose fuel sensor read true again after a fuel fault."""
    faulted: set[str] = set()
    out: set[str] = set()
    for vehicle, kind, data in _events(db, ("fault", "sensors")):
        assert vehicle is not None
        if kind == "fault" and "Fuel" in data["fault"]:
            faulted.add(vehicle)
        elif kind == "sensors" and vehicle in faulted and data["values"].get("Fuel") is True:
            out.add(vehicle)
    return out


def _most_in(db: Path, region: str) -> tuple[int, dict[str, int]]:
    """The most bodies in ``region`` at once, from the region records in log order (one
    log, written as it happens), and how often each vehicle entered it."""
    where: dict[str, str] = {}
    most = 0
    entries: dict[str, int] = {}
    for vehicle, _kind, data in _events(db, ("region",)):
        assert vehicle is not None
        where[vehicle] = data["to"]
        if data["to"] == region:
            entries[vehicle] = entries.get(vehicle, 0) + 1
        most = max(most, sum(1 for r in where.values() if r == region))
    return most, entries


# --- the controllers carry their rings ---------------------------------------------------


def test_a_contract_controller_file_carries_its_ring(
    contracts: tuple[object, dict[str, object]], tmp_path: Path
) -> None:
    """The ring plan rides in the spec's options; names the formula grammar cannot spell
    (uav-1.one-at-cs.tok) survive the controller file."""
    _decomposition, controllers = contracts
    for vid in UAVS:
        controller = controllers[vid]
        path = tmp_path / f"{vid}.json"
        save_controller(controller, path)  # type: ignore[arg-type]
        loaded = load_controller(path)
        assert loaded.spec == controller.spec  # type: ignore[attr-defined]
        (end,) = ring_ends(loaded.spec)
        assert (end.key, end.region, end.vehicles, end.holder) == (RING, "R_CS", UAVS, "uav-1")
        assert end.vehicle == vid
        assert end.seen == f"{end.predecessor}.{RING}.tok"
        assert end.initial == int(end.predecessor == "uav-1")


def test_mode_choice_and_refusals(fleet_path: Path, tmp_path: Path) -> None:
    fleet = load_fleet(fleet_path)
    assert fleet_team_mode(fleet, None)[0] == "joint"  # three UAVs: joint by default
    assert fleet_team_mode(fleet, "contracts")[:2] == ("contracts", "asked")
    with pytest.raises(ContractError, match="--team joint"):
        contract_controllers(load_fleet(_fleet_file(tmp_path, coverage=True)))
    plain = tmp_path / "plain.yaml"
    plain.write_text(
        fleet_path.read_text(encoding="utf-8").split("constraints:")[0] + "world: {seed: 1}\n",
        encoding="utf-8",
    )
    with pytest.raises(TeamError, match="no team constraints"):
        fleet_team_mode(load_fleet(plain), "contracts")


# --- the ring link on its own ------------------------------------------------------------


def _end(vehicle: str) -> RingEnd:
    return RingEnd(RING, RING, "R_CS", UAVS, "uav-1", vehicle)


def _state(boot: str, seq: int, tok: int, made: int, reason: str = "change") -> dict:
    return {"boot": boot, "seq": seq, "reason": reason, "ring": {RING: {"tok": tok, "made": made}}}


def test_every_pass_is_shown_once_as_one_then_zero() -> None:
    link = RingLink("uav-2", [_end("uav-2")])
    assert link.initial_inputs() == {"uav-1.one-at-cs.tok": 1}  # uav-1 starts with it
    # uav-1 passed twice before uav-2 heard of it (it was starting): each pass is shown
    link.receive("uav-1", _state("b1", 5, 0, 2))
    shown = [link.advance()["uav-1.one-at-cs.tok"] for _ in range(5)]
    assert shown == [0, 1, 0, 0, 0]
    assert link.rings[RING].taken == 2
    # an old message changes nothing; the input never falls without a pass
    link.receive("uav-1", _state("b1", 4, 1, 0))
    assert link.advance()["uav-1.one-at-cs.tok"] == 0
    link.receive("uav-1", _state("b1", 6, 1, 2))
    assert [link.advance()["uav-1.one-at-cs.tok"] for _ in range(3)] == [1, 1, 1]
    # a restarted predecessor breaks the assumption: no pass from it is taken
    events = link.receive("uav-1", _state("b2", 0, 0, 3))
    assert events and "restarted" in events[0]
    link.receive("uav-1", _state("b2", 1, 0, 9))
    assert [link.advance()["uav-1.one-at-cs.tok"] for _ in range(3)] == [1, 1, 1]
    assert link.rings[RING].taken == 2


def test_published_token_covers_the_body_in_the_region() -> None:
    link = RingLink("uav-2", [_end("uav-2")])
    assert link.rings[RING].published == 0
    assert link.publish({"one-at-cs.tok": 1}, "R_o")
    assert not link.publish({"one-at-cs.tok": 0}, "R_CS")  # let go, but still inside
    assert link.rings[RING].made == 0
    assert link.publish({"one-at-cs.tok": 0}, "R_o")  # out: now it is passed
    assert link.rings[RING].made == 1


def test_a_restart_into_a_running_ring_is_refused() -> None:
    link = RingLink("uav-1", [_end("uav-1")])
    fresh = {"uav-2": {"ring": {RING: {"pred": "uav-1", "heard": None}}}}
    assert link.rejoin_refusal("new", fresh) is None
    running = {"uav-2": {"ring": {RING: {"pred": "uav-1", "heard": "old-boot"}}}}
    why = link.rejoin_refusal("new", running)
    assert why is not None and "cannot rejoin" in why and "--team joint" in why


# --- agents on the in-process bus, turn by turn ------------------------------------------


class _Team:
    """Three contract agents, the monitor and the contracts station on one in-process
    bus, driven turn by turn (no threads, no clock)."""

    def __init__(self, fleet_path: Path, controllers: dict[str, object], log: Path) -> None:
        self.fleet = load_fleet(fleet_path)
        self.network = EmbeddedNetwork()
        self.log = MissionLog(log)
        self.key = self.fleet.key()
        self.operator_bus = self.network.bus()
        self.monitor = FleetMonitor(self.fleet, self.operator_bus, key=self.key, log=self.log)
        self.monitor.start()
        self.station = ContractsRuntime(
            self.fleet, self.operator_bus, self.monitor, key=self.key, log=self.log
        )
        self.controllers = controllers
        self.agents: dict[str, VehicleAgent] = {}
        self.buses: dict[str, object] = {}
        for vid in UAVS:
            self.start(vid)

    def start(self, vid: str) -> VehicleAgent:
        bus = self.network.bus()
        agent = VehicleAgent(
            self.fleet,
            vid,
            self.controllers[vid],  # type: ignore[arg-type]
            bus,
            key=self.key,
            log=self.log,
            publish_log=False,
            close_bus=True,
        )
        agent.start()
        self.agents[vid], self.buses[vid] = agent, bus
        return agent

    def turn(self, skip: Sequence[str] = ()) -> None:
        for vid, agent in self.agents.items():
            if vid not in skip:
                agent.step_once()
        self.station.tick()

    def kill(self, vid: str) -> None:
        self.buses[vid].close()  # type: ignore[attr-defined]

    def close(self) -> None:
        self.monitor.close()
        self.log.close()


def test_agents_pass_the_token_round_the_ring(
    fleet_path: Path, contracts: tuple[object, dict[str, object]], tmp_path: Path
) -> None:
    db = tmp_path / "turns.db"
    team = _Team(fleet_path, contracts[1], db)
    try:
        for _ in range(1500):
            team.turn()
        sections = {v: a.ring.section()[RING] for v, a in team.agents.items()}  # type: ignore[union-attr]
        status = team.station.status()
    finally:
        team.close()
    for vid in UAVS:
        pred = sections[vid]["pred"]
        assert sections[vid]["taken"] >= 3, sections  # the token went round
        # every pass made is taken once by the successor (at most one still on its way)
        assert 0 <= sections[pred]["made"] - sections[vid]["taken"] <= 1, sections
    most, entries = _most_in(db, "R_CS")
    assert most <= 1
    # the two UAVs low on fuel from 12 s were both served, one after the other: each
    # waited in R_CS with the token until its tank was full
    assert {"uav-1", "uav-2"} <= set(entries), entries
    assert _refuelled(db) >= {"uav-1", "uav-2"}
    assert not [a for a in status["alerts"] if a["kind"] == "team-broken"]
    assert "contracts of uav-1, uav-2, uav-3" in render_team(status)


def test_a_vehicle_lost_with_the_token_keeps_the_region_reserved(
    fleet_path: Path, contracts: tuple[object, dict[str, object]], tmp_path: Path
) -> None:
    db = tmp_path / "lost.db"
    team = _Team(fleet_path, contracts[1], db)
    try:
        holder = None
        for _ in range(3000):
            team.turn()
            holding = [
                v
                for v, a in team.agents.items()
                if a.ring is not None and a.ring.rings[RING].published == 1 and v != "uav-1"
            ]
            if holding and team.monitor.snapshot():
                holder = holding[0]
                break
        assert holder is not None
        team.turn()  # its state (holding) is out
        team.kill(holder)
        successor = team.agents[holder].ring.rings[RING].end.successor  # type: ignore[union-attr]
        entered_before = _most_in(db, "R_CS")[1]
        for _ in range(600):
            team.turn(skip=(holder,))
        status = team.station.status()
        entered_after = _most_in(db, "R_CS")[1]
    finally:
        team.close()
    alerts = status["alerts"]
    lost = [a for a in alerts if a["kind"] == "team-lost"]
    assert lost and lost[0]["vehicle"] == holder
    assert "while holding the token of R_CS" in lost[0]["message"]
    (region,) = status["constraints"][0]["regions"]
    assert region["reserved"] == [holder] and region["ok"]
    assert status["fallback"] and status["lost"] == {holder: ["R_CS"]}
    # the successor's own log: its assumption about the lost vehicle broken, safe fallback
    own = [d for v, k, d in _events(db, ("team-alert", "team-fallback")) if v == successor]
    assert any(d.get("kind") == "neighbour-lost" for d in own)
    assert any(d.get("event") == "start" and "Safe fallback" in d["description"] for d in own)
    # nobody entered R_CS after it was lost holding the token
    others = [v for v in UAVS if v != holder]
    assert all(entered_after.get(v, 0) == entered_before.get(v, 0) for v in others)
    assert "reserved for" in render_team(status)


def test_a_restarted_agent_is_refused_and_a_forged_token_ignored(
    fleet_path: Path, contracts: tuple[object, dict[str, object]], tmp_path: Path
) -> None:
    team = _Team(fleet_path, contracts[1], tmp_path / "restart.db")
    try:
        for _ in range(200):
            team.turn()
        team.agents["uav-2"].stop()
        with pytest.raises(FleetError, match="cannot rejoin the token ring of R_CS"):
            team.start("uav-2")
        # a state on uav-1's key under another key: uav-3 ... uav-2's successor takes
        # nothing from it (uav-3 listens to uav-2)
        listener = team.agents["uav-3"]
        taken = listener.ring.rings[RING].taken  # type: ignore[union-attr]
        forged = sign(
            b"not-the-fleet-key-0123456789abcdef",
            _state("x", 99, 0, 50)
            | {
                "type": "state",
                "fleet": "isr-contracts",
                "vehicle": "uav-2",
                "ts_ms": 1,
                "behaviors": [],
            },
        )
        team.operator_bus.publish(Keys("isr-contracts").state("uav-2"), encode(forged))
        for _ in range(20):
            team.turn(skip=("uav-2",))
        assert listener.ring.rings[RING].taken == taken  # type: ignore[union-attr]
        assert listener.counters.get("rejected-forged", 0) >= 1, listener.counters
    finally:
        team.close()


# --- the embedded fleet and the command -------------------------------------------------


def test_embedded_fleet_in_contracts_mode(fleet_path: Path, tmp_path: Path) -> None:
    db = tmp_path / "embedded.db"
    runner = EmbeddedFleet(
        load_fleet(fleet_path), log_path=db, time_scale=50, team_mode="contracts"
    )
    assert runner.team_mode == "contracts" and isinstance(runner.team, ContractsRuntime)
    assert not any(
        a
        for a in runner.controllers.values()
        if "contracts" not in str(dict(a.spec.options).get("team"))
    )
    with runner:
        end = time.monotonic() + 2.5  # about two minutes of mission time
        while time.monotonic() < end:
            runner.step_script()
            time.sleep(0.05)
        assert not any(a.directed for a in runner.agents.values())
        with pytest.raises(FleetError, match="cannot be restarted"):
            runner.restart("uav-1")
    most, entries = _most_in(db, "R_CS")
    assert most <= 1 and {"uav-1", "uav-2"} <= set(entries), entries
    assert _refuelled(db) >= {"uav-1", "uav-2"}
    faults = [v for v, _k, d in _events(db, ("fault",))]
    assert sorted(faults) == ["uav-1", "uav-2"]


def test_fleet_command_runs_contracts(fleet_path: Path, tmp_path: Path) -> None:
    db = tmp_path / "cli.db"
    result = subprocess.run(
        [
            str(PLAYCALL),
            "fleet",
            str(fleet_path),
            "--team",
            "contracts",
            "--duration",
            "3",
            "--time-scale",
            "20",
            "--log",
            str(db),
            "--status-every",
            "1",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert result.returncode == 0, result.stderr
    assert (
        "team contracts (asked): uav-1, uav-2, uav-3 each run their own contract" in result.stdout
    )
    assert "team isr-contracts/team: contracts of uav-1, uav-2, uav-3" in result.stdout
    assert "Traceback" not in result.stderr
    assert _most_in(db, "R_CS")[0] <= 1
    replay = subprocess.run(
        [str(PLAYCALL), "replay", str(db)], capture_output=True, text=True, timeout=120
    )
    assert replay.returncode == 0, replay.stdout + replay.stderr
    refused = subprocess.run(
        [
            str(PLAYCALL),
            "fleet",
            str(_fleet_file(tmp_path, coverage=True)),
            "--team",
            "contracts",
            "--duration",
            "1",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert refused.returncode == 2, refused.stdout + refused.stderr
    assert "coverage bc-watched" in refused.stderr and "--team joint" in refused.stderr
    assert "Traceback" not in refused.stderr


# --- over Zenoh: one process per vehicle ---------------------------------------------------


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_contracts_over_zenoh(tmp_path: Path) -> None:
    pytest.importorskip("zenoh")
    path = _fleet_file(tmp_path, port=_free_port())
    db = tmp_path / "zenoh.db"
    runner = ProcessFleet(
        load_fleet(path), workdir=tmp_path / "work", log_path=db, team_mode="contracts"
    )
    try:
        runner.start()
        deadline = time.monotonic() + 60
        sections: dict[str, dict] = {}
        while time.monotonic() < deadline:
            runner.step_script()
            sections = {
                s.vehicle: (s.state or {}).get("ring", {}).get(RING, {})
                for s in runner.monitor.snapshot()
            }
            if all(sections.get(v, {}).get("taken", 0) >= 2 for v in UAVS):
                break
            time.sleep(0.1)
        assert all(sections.get(v, {}).get("taken", 0) >= 2 for v in UAVS), (
            sections,
            {v: runner.stderr_of(v)[-2000:] for v in UAVS},
        )
        runner.kill("uav-3")
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            if any(a["kind"] == "team-lost" for a in runner.team.alerts):  # type: ignore[union-attr]
                break
            time.sleep(0.1)
        lost = [a for a in runner.team.alerts if a["kind"] == "team-lost"]  # type: ignore[union-attr]
        assert lost and lost[0]["vehicle"] == "uav-3"
        with pytest.raises(FleetError, match="cannot be restarted"):
            runner.restart("uav-3")
        time.sleep(1.0)
    finally:
        runner.close()
    assert _most_in(db, "R_CS")[0] <= 1
    own = [d for v, k, d in _events(db, ("team-alert",)) if v == "uav-1"]
    assert any(d.get("kind") == "neighbour-lost" and d.get("vehicle") == "uav-3" for d in own)


def test_the_station_tells_a_late_state_from_two_holders(
    fleet_path: Path, contracts: tuple[object, dict[str, object]], tmp_path: Path
) -> None:
    """States of two vehicles reach the operator in no particular order: a holder's old
    state next to its successor's new one is not two holders (the successor has taken
    more passes than the old state made); the same state with the pass count it would
    need to be current is, and raises team-broken."""
    team = _Team(fleet_path, contracts[1], tmp_path / "late.db")
    try:
        for _ in range(400):
            team.turn()
        taken = team.agents["uav-2"].ring.rings[RING].taken  # type: ignore[union-attr]
        assert taken >= 1
        current = team.monitor.status("uav-1")
        keys = Keys("isr-contracts")

        def claim(made: int, seq: int) -> None:
            state = dict(current.state or {})
            state.update(seq=seq, physical_region="R_CS", ring={RING: {"tok": 1, "made": made}})
            team.operator_bus.publish(keys.state("uav-1"), encode(sign(team.key, state)))
            team.station.tick()

        def broken() -> list[dict]:
            return [a for a in team.station.alerts if a["kind"] == "team-broken"]

        # make uav-2 hold the token, so that a claim by uav-1 is a double holding
        for _ in range(2000):
            team.turn(skip=("uav-1",))
            if team.agents["uav-2"].ring.rings[RING].published == 1:  # type: ignore[union-attr]
                break
        assert team.agents["uav-2"].ring.rings[RING].published == 1  # type: ignore[union-attr]
        taken = team.agents["uav-2"].ring.rings[RING].taken  # type: ignore[union-attr]
        claim(made=taken - 1, seq=current.seq + 1000)  # older than what uav-2 took
        assert broken() == []
        claim(made=taken, seq=current.seq + 2000)  # current: two holders
        assert broken() and "uav-1, uav-2 all publish the token of R_CS" in broken()[0]["message"]
    finally:
        team.close()
