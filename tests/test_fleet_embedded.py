"""The fleet on the embedded bus: the same semantics as over Zenoh, fast.

Calls reach exactly the named vehicle or team; a fuel fault triggers the refuel
contingency on that vehicle only; a killed vehicle is lost at once and restarts in its
initial state; forged, malformed, duplicated, replayed and reordered messages are
ignored and logged; the mission log replays exactly.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterator
from dataclasses import replace
from pathlib import Path

import pytest

from playcall.controller.jsonio import explicit_of
from playcall.fleet.agent import VehicleAgent, check_controller
from playcall.fleet.bus import EmbeddedNetwork, matches
from playcall.fleet.loader import load_fleet
from playcall.fleet.messages import Call, Keys, canonical, sign
from playcall.fleet.missionlog import read_records, replay
from playcall.fleet.model import Fleet, FleetError
from playcall.fleet.operator import FleetMonitor, Operator
from playcall.fleet.runner import EmbeddedFleet
from tests.test_fleet_helpers import KEY, eventually, isr_controller, write_fleet

WAIT = 5.0


@pytest.fixture
def fleet_file(tmp_path: Path) -> Path:
    return write_fleet(tmp_path)


@pytest.fixture
def running(fleet_file: Path, tmp_path: Path) -> Iterator[EmbeddedFleet]:
    fleet = load_fleet(fleet_file)
    controller = isr_controller()
    runner = EmbeddedFleet(
        fleet,
        log_path=tmp_path / "mission.db",
        controllers={v: controller for v in fleet.vehicle_ids},
    )
    runner.start()
    try:
        assert runner.monitor.wait_until(
            lambda m: all(s.alive and s.state is not None for s in m.snapshot()), WAIT
        )
        yield runner
    finally:
        runner.close()


def _records(
    runner: EmbeddedFleet, kind: str, vehicle: str | None = None
) -> list[dict[str, object]]:
    assert runner.log is not None
    return [
        dict(r.data)
        for r in read_records([runner.log.path])
        if r.kind == kind and (vehicle is None or r.vehicle == vehicle)
    ]


def test_key_expression_matching() -> None:
    assert matches("playcall/f/*/state", "playcall/f/uav-1/state")
    assert not matches("playcall/f/*/state", "playcall/f/team/t/state")
    assert matches("playcall/**", "playcall/f/team/t/call")
    assert matches("playcall/f/**/call", "playcall/f/uav-1/call")
    assert not matches("playcall/f/uav-1/call", "playcall/f/uav-2/call")


def test_call_reaches_exactly_the_named_vehicle(running: EmbeddedFleet) -> None:
    call = running.operator.call("SearchForest", vehicle="uav-3")
    monitor = running.monitor
    assert monitor.wait_until(lambda m: m.acknowledged(call, ["uav-3"])["uav-3"], WAIT)
    assert monitor.status("uav-3").play == "SearchForest"
    time.sleep(0.2)
    for other in ("uav-1", "uav-2"):
        assert monitor.status(other).play is None
        assert (monitor.status(other).state or {}).get("last_call") is None
    calls = _records(running, "call")
    assert [c["call_id"] for c in calls] == [call.call_id]


def test_team_call_reaches_every_member(running: EmbeddedFleet) -> None:
    call = running.operator.call("TrackTargetBC", team="bc-team")
    monitor = running.monitor
    assert monitor.wait_until(
        lambda m: all(m.acknowledged(call, ["uav-1", "uav-2"]).values()), WAIT
    )
    time.sleep(0.1)
    assert monitor.status("uav-3").play is None
    # they fly to the building complex, find the truck and track it
    assert monitor.wait_until(
        lambda m: all(m.status(v).behaviors == ("TrackTarget",) for v in ("uav-1", "uav-2")),
        WAIT,
    )
    tasks = [t for t in monitor.tasks if t["vehicle"] == "uav-1"]
    assert [t["action"] for t in tasks][:1] == ["start"]
    assert {t["behavior"] for t in tasks} >= {"SearchArea", "TrackTarget"}


def test_fuel_fault_triggers_the_contingency_on_that_vehicle_only(
    running: EmbeddedFleet,
) -> None:
    monitor = running.monitor
    call = running.operator.call("TrackTargetBC", team="all")
    assert monitor.wait_until(
        lambda m: all(m.acknowledged(call, m.fleet.vehicle_ids).values()), WAIT
    )
    running.operator.inject("uav-2", {"Fuel": False})
    assert monitor.wait_for("uav-2", lambda s: "Refuel" in s.behaviors, WAIT)
    assert monitor.status("uav-2").region == "R_CS"
    for other in ("uav-1", "uav-3"):
        assert "Refuel" not in monitor.status(other).behaviors
    # refuelled (fast in this world), uav-2 goes back to its play
    assert monitor.wait_for(
        "uav-2", lambda s: (s.state or {}).get("sensors", {}).get("Fuel") is True, WAIT
    )
    assert all(
        "Refuel" not in (t.get("behavior") or "") for t in monitor.tasks if t["vehicle"] != "uav-2"
    )


def test_killed_vehicle_is_lost_at_once_and_restarts_in_its_initial_state(
    running: EmbeddedFleet,
) -> None:
    monitor = running.monitor
    call = running.operator.call("TrackTargetBC", vehicle="uav-1")
    assert monitor.wait_until(lambda m: m.acknowledged(call, ["uav-1"])["uav-1"], WAIT)
    assert monitor.wait_for("uav-1", lambda s: s.region == "R_BC", WAIT)
    killed = time.monotonic()
    running.kill("uav-1")
    assert monitor.wait_for("uav-1", lambda s: s.alive is False, 1.0)
    lost_at = monitor.status("uav-1").lost_at
    assert lost_at is not None and lost_at - killed < 1.0
    first_boot = monitor.status("uav-1").boot
    running.restart("uav-1")
    assert monitor.wait_for("uav-1", lambda s: bool(s.alive) and s.boot != first_boot, WAIT)
    state = monitor.status("uav-1").state or {}
    assert state["play"] is None
    assert state["region"] == "R_o"
    machine = explicit_of(isr_controller())
    assert machine is not None and state["fsa_state"] in machine.initial
    assert state["sim"]["position"] == [5.0, 6.0]
    kinds = [k for k in (r.kind for r in read_records([running.log.path]))]  # type: ignore[union-attr]
    assert "vehicle-lost" in kinds and kinds.count("boot") == 4


def _sent(running: EmbeddedFleet, body: dict[str, object], key: str, *, secret: str = KEY) -> None:
    running.bus.publish(key, canonical(sign(secret.encode(), body)))


def test_forged_malformed_duplicated_and_replayed_calls_are_ignored_and_logged(
    running: EmbeddedFleet,
) -> None:
    keys = Keys(running.fleet.name)
    operator = running.operator
    monitor = running.monitor
    target = keys.call("uav-1")
    good = operator.make_call("TrackTargetBC", vehicle="uav-1")
    operator.send(good)
    assert monitor.wait_until(lambda m: m.acknowledged(good, ["uav-1"])["uav-1"], WAIT)
    # a duplicate: the same signed call again
    operator.send(good)
    # forged: signed with another key
    forged = operator.make_call("SearchForest", vehicle="uav-1")
    running.bus.publish(target, canonical(sign(b"not-the-fleet-key-000000", forged.body())))
    # unauthenticated: no mac
    running.bus.publish(
        target, canonical(operator.make_call("SearchForest", vehicle="uav-1").body())
    )
    # malformed: not JSON, not an object, a signed object without the fields
    running.bus.publish(target, b"\xff\xfe not json")
    running.bus.publish(target, b"[1, 2, 3]")
    _sent(running, {"type": "call", "play": "SearchForest"}, target)
    # replayed: an old call (captured a minute ago) signed with the right key
    old = replace(
        operator.make_call("SearchForest", vehicle="uav-1"), ts_ms=int((time.time() - 60) * 1000)
    )
    operator.send(old)
    # tampered: a captured call whose target was changed after signing
    tampered = good.signed(operator.key)
    tampered["target"] = {"vehicle": "uav-2"}
    running.bus.publish(keys.call("uav-2"), canonical(tampered))
    # a call for another vehicle published on uav-1's key (correctly signed)
    misrouted = operator.make_call("SearchForest", vehicle="uav-2")
    running.bus.publish(target, canonical(misrouted.signed(operator.key)))
    # an unknown play, correctly signed
    operator.send(operator.make_call("Nope", vehicle="uav-1"))
    # another fleet's call
    _sent(
        running,
        {**operator.make_call("SearchForest", vehicle="uav-1").body(), "fleet": "x"},
        target,
    )

    def counted() -> int:
        return sum(
            n
            for agent in running.agents.values()
            for name, n in agent.counters.items()
            if name.startswith("rejected-")
        )

    assert eventually(lambda: counted() == 11, WAIT), counted()
    time.sleep(0.1)
    for vehicle in ("uav-1", "uav-2"):
        state = monitor.status(vehicle).state or {}
        assert state["play"] == ("TrackTargetBC" if vehicle == "uav-1" else None)
    running.close()  # the agents write the counts of their aggregated rejections
    # a row per (sender, reason) at first, then summaries with a count (the three
    # malformed messages name no sender: one row, then one summary of two)
    reasons = sorted(
        str(r["reason"])
        for r in _records(running, "rejected")
        for _ in range(int(str(r["count"])))
    )
    expected = sorted(
        [
            "duplicate",
            "forged",
            "unauthenticated",
            "malformed",
            "malformed",
            "malformed",
            "stale",
            "forged",
            "wrong-target",
            "unknown-play",
            "wrong-fleet",
        ]
    )
    assert reasons == expected
    malformed = [r for r in _records(running, "rejected") if r["reason"] == "malformed"]
    assert [(r["sender"], r["count"], r.get("summary", False)) for r in malformed] == [
        ("unknown", 1, False),
        ("unknown", 2, True),
    ]
    assert [c["call_id"] for c in _records(running, "call")] == [good.call_id]
    rejected = _records(running, "rejected", "uav-1")
    assert all(r["key"] == target for r in rejected)
    assert any("not json" in str(r["message"]) for r in rejected)


def test_reordered_calls_keep_the_latest(running: EmbeddedFleet) -> None:
    operator = running.operator
    monitor = running.monitor
    earlier = operator.make_call("SearchForest", vehicle="uav-3")
    later = operator.make_call("TrackTargetBC", vehicle="uav-3")
    operator.send(later)
    operator.send(earlier)  # arrives second: older seq and timestamp
    assert monitor.wait_until(lambda m: m.acknowledged(later, ["uav-3"])["uav-3"], WAIT)
    assert eventually(
        lambda: any(r["reason"] == "out-of-order" for r in _records(running, "rejected", "uav-3")),
        WAIT,
    )
    assert monitor.status("uav-3").play == "TrackTargetBC"
    # a call from another operator with a newer timestamp still applies
    other = Operator(running.fleet, running.bus, key=operator.key, sender="second-station")
    cancel = other.call(None, vehicle="uav-3")
    assert monitor.wait_until(lambda m: m.acknowledged(cancel, ["uav-3"])["uav-3"], WAIT)
    assert monitor.status("uav-3").play is None


def test_duplicated_and_forged_states_are_dropped_by_the_monitor(running: EmbeddedFleet) -> None:
    monitor = running.monitor
    keys = Keys(running.fleet.name)
    assert monitor.wait_for("uav-1", lambda s: s.state is not None, WAIT)
    status = monitor.status("uav-1")
    state = dict(status.state or {})
    # an older state again, and a forged one
    running.bus.publish(keys.state("uav-1"), canonical(sign(KEY.encode(), {**state, "seq": 0})))
    running.bus.publish(keys.state("uav-1"), canonical(sign(b"x" * 20, {**state, "seq": 10**9})))
    time.sleep(0.05)
    assert monitor.status("uav-1").seq >= status.seq
    assert monitor.status("uav-1").seq < 10**9
    assert monitor.rejected.get("forged", 0) >= 1


def test_sensor_injections_are_authenticated_too(running: EmbeddedFleet) -> None:
    keys = Keys(running.fleet.name)
    body = {
        "type": "sensors",
        "fleet": running.fleet.name,
        "vehicle": "uav-1",
        "sender": "intruder",
        "seq": 0,
        "ts_ms": int(time.time() * 1000),
        "nonce": "n1",
        "values": {"Fuel": False},
    }
    running.bus.publish(keys.sensors("uav-1"), canonical(sign(b"y" * 20, body)))
    assert eventually(
        lambda: any(r["reason"] == "forged" for r in _records(running, "rejected", "uav-1")), WAIT
    )
    time.sleep(0.1)
    assert (running.monitor.status("uav-1").state or {})["sensors"]["Fuel"] is True


def test_mission_log_replays_exactly_and_detects_tampering(
    running: EmbeddedFleet, tmp_path: Path
) -> None:
    monitor = running.monitor
    call = running.operator.call("TrackTargetBC", team="all")
    assert monitor.wait_until(
        lambda m: all(m.acknowledged(call, m.fleet.vehicle_ids).values()), WAIT
    )
    running.operator.inject("uav-2", {"Fuel": False})
    assert monitor.wait_for("uav-2", lambda s: "Refuel" in s.behaviors, WAIT)
    running.kill("uav-3")
    running.restart("uav-3")
    assert monitor.wait_for("uav-3", lambda s: s.boots == 2, WAIT)
    running.close()
    assert running.log is not None
    path = running.log.path
    result = replay([path])
    assert result.ok, result.summary()
    assert result.boots == 4 and result.transitions >= 4
    assert set(result.vehicles) == {"uav-1", "uav-2", "uav-3"}
    kinds = {r.kind for r in read_records([path])}
    assert kinds >= {
        "boot",
        "reset",
        "transition",
        "call",
        "call-sent",
        "sensors",
        "task",
        "connection",
        "vehicle-lost",
        "vehicle-found",
        "stop",
    }
    # tamper with one transition's state: the replay names the first divergence
    import sqlite3

    copy = tmp_path / "tampered.db"
    with sqlite3.connect(path) as src, sqlite3.connect(copy) as dst:
        src.backup(dst)
    src.close()
    dst.close()
    with sqlite3.connect(copy) as conn:
        row = conn.execute(
            "SELECT id, data FROM events WHERE kind = 'transition' AND vehicle = 'uav-2' "
            "ORDER BY id LIMIT 1 OFFSET 1"
        ).fetchone()
        data = json.loads(row[1])
        data["state"] = (data["state"] or 0) + 1
        conn.execute("UPDATE events SET data = ? WHERE id = ?", (json.dumps(data), row[0]))
    conn.close()
    diverged = replay([copy])
    assert not diverged.ok
    assert diverged.divergence is not None
    assert diverged.divergence.vehicle == "uav-2"
    assert "state" in diverged.divergence.what
    # a missing record is detected too
    with sqlite3.connect(copy) as conn:
        conn.execute("DELETE FROM events WHERE id = ?", (row[0],))
    conn.close()
    incomplete = replay([copy])
    assert incomplete.divergence is not None and "incomplete" in incomplete.divergence.what


def test_agent_refuses_a_controller_for_other_vehicles(fleet_file: Path) -> None:
    fleet = load_fleet(fleet_file)
    controller = replace(isr_controller(), vehicles=("uav-7",))
    with pytest.raises(FleetError, match="not for vehicle uav-1: it lists uav-7"):
        check_controller(controller, "uav-1", "c.json")
    network = EmbeddedNetwork()
    with pytest.raises(FleetError, match="not for vehicle uav-1"):
        VehicleAgent(fleet, "uav-1", controller, network.bus(), key=KEY.encode())
    with pytest.raises(FleetError, match="no vehicle at all"):
        check_controller(replace(controller, vehicles=()), "uav-1", "c.json")


def test_unsimulated_agent_steps_on_sensor_messages_and_region_reports(fleet_file: Path) -> None:
    fleet: Fleet = load_fleet(fleet_file)
    network = EmbeddedNetwork()
    key = KEY.encode()
    agent = VehicleAgent(fleet, "uav-1", isr_controller(), network.bus(), key=key, simulate=False)
    bus = network.bus()
    monitor = FleetMonitor(fleet, bus, key=key).start()
    operator = Operator(fleet, bus, key=key)
    agent.start()
    keys = Keys(fleet.name)
    handle = bus.subscribe(keys.sensors("uav-1"), lambda k, p: agent.handle("sensors", k, p))
    call_handle = bus.subscribe(keys.call("uav-1"), lambda k, p: agent.handle("call", k, p))
    try:
        operator.inject("uav-1", {}, region="R_o")  # the vehicle reports where it is
        call = operator.call("TrackTargetBC", vehicle="uav-1")
        assert agent.last is not None and agent.last.region == "R_BC"
        assert agent.last.step == 1
        agent.tick()  # still in the hub: the step to R_BC is not complete
        assert agent.last.step == 1
        operator.inject("uav-1", {}, region="R_BC")  # arrived
        assert agent.last.step == 2 and agent.last.reason == "arrival"
        assert agent.last.behaviors == ("SearchArea",)
        operator.inject("uav-1", {"Target": True})
        assert agent.last.behaviors == ("TrackTarget",)
        assert agent.state()["last_call"] == call.call_id
        assert monitor.refresh() == 1
    finally:
        handle.close()
        call_handle.close()
        agent.stop()
        monitor.close()


def test_scripted_calls(tmp_path: Path) -> None:
    extra = (
        "script:\n"
        "  - {at: 0, call: SearchForest, vehicle: uav-3}\n"
        "  - {at: 0, call: TrackTargetBC, team: bc-team}\n"
    )
    fleet = load_fleet(write_fleet(tmp_path, extra=extra))
    controller = isr_controller()
    with EmbeddedFleet(fleet, controllers={v: controller for v in fleet.vehicle_ids}) as runner:
        sent = runner.step_script()
        assert [(c.play, c.vehicle, c.team) for c in sent] == [
            ("SearchForest", "uav-3", None),
            ("TrackTargetBC", None, "bc-team"),
        ]
        assert runner.monitor.wait_until(
            lambda m: (
                [s.play for s in m.snapshot()] == ["TrackTargetBC", "TrackTargetBC", "SearchForest"]
            ),
            WAIT,
        )
        assert runner.step_script() == []


def test_call_message_schema() -> None:
    call = Call("f", "call-1", "op", 3, 1000, "n", "P", team="t")
    body = call.body()
    assert body == {
        "type": "call",
        "fleet": "f",
        "call_id": "call-1",
        "sender": "op",
        "seq": 3,
        "ts_ms": 1000,
        "nonce": "n",
        "target": {"team": "t"},
        "play": "P",
        "operator": "operator",
    }
    signed = call.signed(b"k" * 16)
    assert len(signed["mac"]) == 64
    assert canonical(signed).startswith(b'{"call_id":"call-1","fleet":"f"')


def test_the_log_feed_lets_a_remote_operator_record_a_replayable_log(
    fleet_file: Path, tmp_path: Path
) -> None:
    """Vehicles that log nothing locally publish every record on playcall/<fleet>/log; a
    monitor recording the feed gets a complete, replayable mission log."""
    from playcall.fleet.missionlog import MissionLog

    fleet = load_fleet(fleet_file)
    network = EmbeddedNetwork()
    key = KEY.encode()
    recorded = MissionLog(tmp_path / "remote.db")
    monitor = FleetMonitor(fleet, network.bus(), key=key, log=recorded, record_feed=True).start()
    operator = Operator(fleet, network.bus(), key=key, log=recorded)
    agent = VehicleAgent(fleet, "uav-1", isr_controller(), network.bus(), key=key)
    agent.start()
    try:
        call = operator.call("TrackTargetBC", vehicle="uav-1")
        agent.handle("call", Keys(fleet.name).call("uav-1"), canonical(call.signed(key)))
        for _ in range(40):
            agent.tick()
        # a forged feed record is refused
        network.bus().publish(
            Keys(fleet.name).log, canonical(sign(b"z" * 20, {"type": "log", "record": {}}))
        )
    finally:
        agent.stop()
        monitor.close()
        recorded.close()
    result = replay([recorded.path])
    assert result.ok and result.boots == 1 and result.transitions >= 2, result.summary()
    kinds = [r.kind for r in read_records([recorded.path])]
    assert kinds.count("boot") == 1 and "call-sent" in kinds and "rejected" in kinds


def _script_fleet(tmp_path: Path) -> EmbeddedFleet:
    extra = "script:\n  - {at: 0, call: TrackTargetBC, vehicle: uav-1}\n"
    fleet = load_fleet(write_fleet(tmp_path, extra=extra))
    controller = isr_controller()
    return EmbeddedFleet(fleet, controllers={v: controller for v in fleet.vehicle_ids})


def _play(runner: EmbeddedFleet, vehicle: str) -> str | None:
    return runner.monitor.status(vehicle).play


def _tick_until(runner: EmbeddedFleet, predicate: Callable[[], bool], timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        runner.step_script()
        if predicate():
            return True
        time.sleep(0.05)
    return predicate()


def test_mission_time_starts_when_the_fleet_is_up(tmp_path: Path) -> None:
    runner = _script_fleet(tmp_path)
    try:
        runner.monitor.start()
        for vehicle in ("uav-2", "uav-3"):
            runner.start_vehicle(vehicle)
        assert runner.step_script() == [] and runner.script.mission_time is None
        time.sleep(0.3)
        assert runner.step_script() == []  # uav-1 is late: the script waits for it
        runner.start_vehicle("uav-1")
        sent = runner.step_script()
        assert [(c.play, c.vehicle) for c in sent] == [("TrackTargetBC", "uav-1")]
        assert runner.monitor.wait_for("uav-1", lambda s: s.play == "TrackTargetBC", WAIT)
    finally:
        runner.close()


def test_a_call_sent_before_its_vehicle_is_up_is_sent_again(tmp_path: Path) -> None:
    runner = _script_fleet(tmp_path)
    runner.script.start_within = 0.0  # start at once, as after a long wait
    try:
        runner.monitor.start()
        sent = runner.step_script()  # uav-1 is not there: the message is lost
        assert [c.vehicle for c in sent] == ["uav-1"] and runner.script.outstanding == ["uav-1"]
        runner.start_vehicle("uav-1")
        assert _tick_until(runner, lambda: _play(runner, "uav-1") == "TrackTargetBC", WAIT)
        assert _tick_until(runner, lambda: not runner.script.outstanding, WAIT)
    finally:
        runner.close()


def test_a_restarted_vehicle_gets_its_play_back(tmp_path: Path) -> None:
    runner = _script_fleet(tmp_path)
    with runner:
        assert _tick_until(runner, lambda: _play(runner, "uav-1") == "TrackTargetBC", WAIT)
        first_boot = runner.monitor.status("uav-1").boot
        runner.kill("uav-1")
        runner.restart("uav-1")
        assert _tick_until(
            runner,
            lambda: runner.monitor.status("uav-1").boot != first_boot
            and runner.monitor.status("uav-1").play == "TrackTargetBC",
            WAIT,
        )


def test_a_restarted_vehicle_gets_back_a_play_called_by_hand(tmp_path: Path) -> None:
    """Not only scripted plays: a play called by an operator (as `playcall call` or the
    console do) is restored on a restart too; a cancelled one is not."""
    runner = _script_fleet(tmp_path)
    with runner:
        assert _tick_until(runner, lambda: _play(runner, "uav-1") == "TrackTargetBC", WAIT)
        call = runner.operator.call("SearchForest", vehicle="uav-1")
        assert _tick_until(
            runner, lambda: runner.monitor.acknowledged(call, ["uav-1"])["uav-1"], WAIT
        )
        first_boot = runner.monitor.status("uav-1").boot
        runner.kill("uav-1")
        runner.restart("uav-1")
        assert _tick_until(
            runner,
            lambda: runner.monitor.status("uav-1").boot != first_boot
            and runner.monitor.status("uav-1").play == "SearchForest",
            WAIT,
        )
        cancel = runner.operator.call(None, vehicle="uav-1")
        assert _tick_until(
            runner, lambda: runner.monitor.acknowledged(cancel, ["uav-1"])["uav-1"], WAIT
        )
        second_boot = runner.monitor.status("uav-1").boot
        runner.kill("uav-1")
        runner.restart("uav-1")
        assert _tick_until(
            runner, lambda: runner.monitor.status("uav-1").boot != second_boot, WAIT
        )
        for _ in range(20):  # a while of ticks: nothing is restored
            runner.step_script()
            time.sleep(0.05)
        assert runner.monitor.status("uav-1").play is None


# --- operators: per-operator keys, attribution, revocation ------------------------------

ALICE = "alice-key-0123456789abcdef"
BOB = "bob-key-0123456789abcdef00"


def _operators_fleet(directory: Path, names: tuple[str, ...] = ("alice", "bob")) -> Fleet:
    keys = {"alice": ALICE, "bob": BOB}
    block = "operators:\n" + "".join(f'  - {{name: {n}, key: "{keys[n]}"}}\n' for n in names)
    directory.mkdir(parents=True, exist_ok=True)
    return load_fleet(write_fleet(directory, extra=block))


def _rejections(runner: EmbeddedFleet, vehicle: str) -> dict[str, int]:
    """reason -> how many, from the counts of the (aggregated) rejected records."""
    out: dict[str, int] = {}
    for row in _records(runner, "rejected", vehicle):
        reason = str(row["reason"])
        out[reason] = out.get(reason, 0) + int(str(row["count"]))
    return out


def test_calls_are_signed_and_attributed_per_operator(tmp_path: Path) -> None:
    fleet = _operators_fleet(tmp_path)
    controller = isr_controller()
    runner = EmbeddedFleet(
        fleet,
        log_path=tmp_path / "mission.db",
        controllers={v: controller for v in fleet.vehicle_ids},
    )
    with runner:
        monitor = runner.monitor
        assert monitor.wait_until(lambda m: all(s.state for s in m.snapshot()), WAIT)
        alice = runner.operator  # the fleet's first operator signs what the runner sends
        assert (alice.name, alice.key) == ("alice", ALICE.encode())
        bob = Operator(fleet, runner.bus, key=BOB.encode(), name="bob", sender="bob-station")
        first = alice.call("TrackTargetBC", vehicle="uav-1")
        assert monitor.wait_until(lambda m: m.acknowledged(first, ["uav-1"])["uav-1"], WAIT)
        second = bob.call("SearchForest", vehicle="uav-1")
        assert monitor.wait_until(lambda m: m.acknowledged(second, ["uav-1"])["uav-1"], WAIT)
        bob.inject("uav-2", {"Fuel": False})
        assert monitor.wait_for("uav-2", lambda s: "Refuel" in s.behaviors, WAIT)
        # refused: bob's key in alice's name, the fleet key (no operator "operator" is
        # listed), an operator nobody listed, an injection signed with another's key
        impostor = Operator(fleet, runner.bus, key=BOB.encode(), name="alice", sender="x")
        impostor.call(None, vehicle="uav-1")
        Operator(fleet, runner.bus, key=KEY.encode(), sender="y").call(None, vehicle="uav-1")
        Operator(fleet, runner.bus, key=b"m" * 20, name="mallory").call(None, vehicle="uav-1")
        Operator(fleet, runner.bus, key=ALICE.encode(), name="bob", sender="z").inject(
            "uav-1", {"Fuel": False}
        )
        assert eventually(lambda: runner.agents["uav-1"].counters.get("rejected-forged") == 2, WAIT)
        assert eventually(
            lambda: runner.agents["uav-1"].counters.get("rejected-unknown-operator") == 2, WAIT
        )
        time.sleep(0.1)
        state = monitor.status("uav-1").state or {}
        assert state["play"] == "SearchForest" and state["sensors"]["Fuel"] is True
    accepted = {c["call_id"]: c["operator"] for c in _records(runner, "call", "uav-1")}
    assert accepted == {first.call_id: "alice", second.call_id: "bob"}
    sent = {c["call_id"]: c["operator"] for c in _records(runner, "call-sent")}
    assert sent[first.call_id] == "alice"  # the runner's own record of what it sent
    (injected,) = [r for r in _records(runner, "sensors", "uav-2") if r["source"] == "message"]
    assert injected["operator"] == "bob" and injected["values"] == {"Fuel": False}
    assert _rejections(runner, "uav-1") == {"forged": 2, "unknown-operator": 2}
    details = " ".join(str(r["detail"]) for r in _records(runner, "rejected", "uav-1"))
    assert "operator alice's key" in details and "'mallory' is not an operator" in details


def test_an_operator_removed_from_the_fleet_file_is_revoked(tmp_path: Path) -> None:
    controller = isr_controller()
    before = _operators_fleet(tmp_path / "before")
    after = _operators_fleet(tmp_path / "after", names=("alice",))  # bob removed
    with EmbeddedFleet(after, controllers={v: controller for v in after.vehicle_ids}) as runner:
        monitor = runner.monitor
        assert monitor.wait_until(lambda m: all(s.state for s in m.snapshot()), WAIT)
        bob = Operator(before, runner.bus, key=BOB.encode(), name="bob", sender="bob-station")
        revoked = bob.call("SearchForest", vehicle="uav-3")
        assert eventually(
            lambda: runner.agents["uav-3"].counters.get("rejected-unknown-operator") == 1, WAIT
        )
        call = runner.operator.call("SearchForest", vehicle="uav-3")
        assert monitor.wait_until(lambda m: m.acknowledged(call, ["uav-3"])["uav-3"], WAIT)
        assert not monitor.acknowledged(revoked, ["uav-3"])["uav-3"]


# --- a flood of garbage: bounded log growth -----------------------------------------------


def test_a_flood_of_rejected_messages_grows_the_log_by_a_bounded_number_of_rows(
    running: EmbeddedFleet,
) -> None:
    from playcall.fleet.rejections import MAX_PAIRS, OTHER_SENDER

    assert running.log is not None
    rows_before = len(read_records([running.log.path]))
    keys = Keys(running.fleet.name)
    target, state_key = keys.call("uav-1"), keys.state("uav-2")
    template = running.operator.make_call("SearchForest", vehicle="uav-1").body()
    flood = 2000
    for index in range(flood):
        kind = index % 4
        if kind == 0:
            payload = b"\x00garbage " + str(index).encode()
        elif kind == 1:  # forged, each with a sender of its own
            body = {**template, "sender": f"intruder-{index}", "nonce": str(index)}
            payload = canonical(sign(b"not-the-fleet-key-000000", body))
        elif kind == 2:  # unauthenticated
            payload = canonical({**template, "nonce": str(index)})
        else:  # an operator nobody listed
            payload = canonical(sign(b"m" * 20, {**template, "operator": "mallory"}))
        running.bus.publish(target, payload)
        # and the same flood of forged states at the operator's monitor
        running.bus.publish(state_key, canonical(sign(b"x" * 20, {"seq": index})))
    agent = running.agents["uav-1"]

    def rejected() -> int:
        return sum(n for name, n in agent.counters.items() if name.startswith("rejected-"))

    assert eventually(lambda: rejected() == flood, WAIT), rejected()
    running.close()  # writes the pending counts
    records = read_records([running.log.path])
    at_vehicle = [dict(r.data) for r in records if r.kind == "rejected" and r.vehicle == "uav-1"]
    at_monitor = [
        dict(r.data) for r in records if r.kind == "rejected" and r.source.startswith("operator:")
    ]
    assert sum(int(r["count"]) for r in at_vehicle) == flood
    assert sum(int(r["count"]) for r in at_monitor) == flood
    assert _rejections(running, "uav-1") == {
        "malformed": flood // 4,
        "forged": flood // 4,
        "unauthenticated": flood // 4,
        "unknown-operator": flood // 4,
    }
    # a row per (sender, reason) first seen, at most one summary per pair and interval;
    # senders beyond MAX_PAIRS are counted together
    bound = 3 * (MAX_PAIRS + 4)
    assert len(at_vehicle) <= bound and len(at_monitor) <= bound
    assert any(r["sender"] == OTHER_SENDER and int(r["count"]) > 1 for r in at_vehicle)
    assert len(records) - rows_before < 2 * bound + 50  # not 4000 rows
