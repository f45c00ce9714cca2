"""Integration over real Zenoh peers on loopback: three vehicle processes and an operator.

Star topology: the operator (this test process) is a Zenoh peer listening on one
loopback port; each vehicle process is a peer that knows only that endpoint (multicast
and gossip scouting off), so vehicles never connect to each other. Tools (`playcall
call`, `playcall status`) are Zenoh clients of the operator's peer, which routes for
them.
"""

from __future__ import annotations

import os
import select
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import pytest

from playcall.controller.jsonio import explicit_of

pytest.importorskip("zenoh")

from playcall.cli.fleet import EXIT_GRACE_S
from playcall.fleet.loader import load_fleet
from playcall.fleet.messages import Keys, canonical, sign
from playcall.fleet.missionlog import read_records, replay
from playcall.fleet.runner import ProcessFleet
from playcall.fleet.zenohbus import config_json
from tests.test_fleet_helpers import eventually, free_port, isr_controller, write_fleet

WAIT = 8.0
VEHICLES = ("uav-1", "uav-2", "uav-3")


@pytest.fixture(scope="module")
def field(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ProcessFleet]:
    directory = tmp_path_factory.mktemp("zenoh-fleet")
    port = free_port()
    fleet = load_fleet(write_fleet(directory, port=port))
    controller = isr_controller()
    runner = ProcessFleet(
        fleet,
        workdir=directory / "work",
        log_path=directory / "mission.db",
        controllers={v: controller for v in VEHICLES},
    )
    try:
        runner.start()
        up = runner.monitor.wait_until(
            lambda m: all(s.alive and s.state is not None for s in m.snapshot()), 30.0
        )
        assert up, "\n".join(runner.stderr_of(v) for v in VEHICLES)
        yield runner
    finally:
        runner.close()


def _log(runner: ProcessFleet, kind: str, vehicle: str | None = None) -> list[dict[str, object]]:
    assert runner.log_path is not None
    return [
        dict(r.data)
        for r in read_records([runner.log_path])
        if r.kind == kind and (vehicle is None or r.vehicle == vehicle)
    ]


def test_star_topology(field: ProcessFleet) -> None:
    endpoint = field.listen[0]
    assert endpoint.startswith("tcp/127.0.0.1:")
    for vehicle in VEHICLES:
        command = field.command(vehicle)
        connects = [command[i + 1] for i, a in enumerate(command) if a == "--connect"]
        assert connects == [endpoint]
    settings = field.fleet.zenoh
    vehicle_config = config_json(settings, "vehicle", connect=[endpoint])
    assert vehicle_config["listen/endpoints"] == []  # vehicles accept no connections
    assert vehicle_config["scouting/multicast/enabled"] is False
    assert vehicle_config["scouting/gossip/enabled"] is False
    assert config_json(settings, "tool")["mode"] == "client"
    assert field.bus.peers() == 3  # the operator is connected to each vehicle


def test_a_second_agent_of_a_live_vehicle_refuses_to_start(field: ProcessFleet) -> None:
    """Two agents of one vehicle would both take its calls: the second one exits with
    code 2 and says why, and the first keeps running. (It runs before the replay test,
    which stops the fleet.)"""
    assert field.fleet.source is not None
    endpoint = field.listen[0] if field.listen else None
    command = [
        sys.executable,
        "-m",
        "playcall.cli.vehicle",
        "--id",
        "uav-2",
        "--fleet",
        str(field.fleet.source),
        "--simulate",
        "--controller",
        str(field.controller_file("uav-2")),
        "--duration",
        "5",
    ]
    if endpoint is not None:
        command += ["--connect", endpoint]
    second = subprocess.run(command, capture_output=True, text=True, timeout=60, check=False)
    assert second.returncode == 2, second.stderr
    assert "uav-2 is already running" in second.stderr and "Traceback" not in second.stderr
    assert field.processes["uav-2"].poll() is None
    assert field.monitor.status("uav-2").alive


def test_call_reaches_exactly_the_named_vehicle(field: ProcessFleet) -> None:
    monitor = field.monitor
    call = field.operator.call("SearchForest", vehicle="uav-3")
    assert monitor.wait_until(lambda m: m.acknowledged(call, ["uav-3"])["uav-3"], WAIT)
    assert monitor.status("uav-3").play == "SearchForest"
    time.sleep(0.3)
    for other in ("uav-1", "uav-2"):
        assert (monitor.status(other).state or {}).get("last_call") != call.call_id
    assert eventually(
        lambda: any(c["call_id"] == call.call_id for c in _log(field, "call", "uav-3")), WAIT
    )
    assert not any(c["call_id"] == call.call_id for c in _log(field, "call", "uav-1"))
    assert not any(c["call_id"] == call.call_id for c in _log(field, "call", "uav-2"))


def test_team_call_reaches_all_members(field: ProcessFleet) -> None:
    monitor = field.monitor
    before = (monitor.status("uav-3").state or {}).get("last_call")
    call = field.operator.call("TrackTargetBC", team="bc-team")
    assert monitor.wait_until(
        lambda m: all(m.acknowledged(call, ["uav-1", "uav-2"]).values()), WAIT
    )
    time.sleep(0.3)
    assert (monitor.status("uav-3").state or {}).get("last_call") == before
    assert monitor.wait_until(
        lambda m: all(m.status(v).behaviors == ("TrackTarget",) for v in ("uav-1", "uav-2")), WAIT
    )


def test_fuel_fault_triggers_the_contingency_on_that_vehicle_only(field: ProcessFleet) -> None:
    monitor = field.monitor
    call = field.operator.call("TrackTargetBC", team="bc-team")
    assert monitor.wait_until(
        lambda m: all(m.acknowledged(call, ["uav-1", "uav-2"]).values()), WAIT
    )
    field.operator.inject("uav-2", {"Fuel": False})
    assert monitor.wait_for("uav-2", lambda s: "Refuel" in s.behaviors, WAIT)
    assert monitor.status("uav-2").region == "R_CS"
    for other in ("uav-1", "uav-3"):
        assert "Refuel" not in monitor.status(other).behaviors
    refuel_tasks = [t for t in monitor.tasks if t.get("behavior") == "Refuel"]
    assert refuel_tasks and {t["vehicle"] for t in refuel_tasks} == {"uav-2"}


def test_forged_malformed_duplicated_and_replayed_calls(field: ProcessFleet) -> None:
    keys = Keys(field.fleet.name)
    operator = field.operator
    monitor = field.monitor
    target = keys.call("uav-1")
    good = operator.make_call("SearchForestPerimeter", vehicle="uav-1")
    operator.send(good)
    assert monitor.wait_until(lambda m: m.acknowledged(good, ["uav-1"])["uav-1"], WAIT)
    operator.send(good)  # duplicated
    forged = operator.make_call("SearchForest", vehicle="uav-1")
    field.bus.publish(target, canonical(sign(b"a-forger-does-not-know-the-key", forged.body())))
    field.bus.publish(target, b"{not json")  # malformed
    old = replace(
        operator.make_call("SearchForest", vehicle="uav-1"), ts_ms=int((time.time() - 300) * 1000)
    )
    operator.send(old)  # replayed: a call captured five minutes ago

    def reasons() -> set[str]:
        return {str(r["reason"]) for r in _log(field, "rejected", "uav-1")}

    assert eventually(lambda: reasons() >= {"duplicate", "forged", "malformed", "stale"}, WAIT), (
        reasons()
    )
    time.sleep(0.2)
    assert monitor.status("uav-1").play == "SearchForestPerimeter"
    accepted = [c["call_id"] for c in _log(field, "call", "uav-1")]
    assert accepted.count(good.call_id) == 1
    assert forged.call_id not in accepted and old.call_id not in accepted


def test_a_tool_process_reaches_the_vehicles_through_the_operator(field: ProcessFleet) -> None:
    """`playcall call` and `playcall status` are Zenoh clients of the operator's peer."""
    fleet_file = str(field.fleet.source)
    env = dict(os.environ)
    call = subprocess.run(
        [
            sys.executable,
            "-m",
            "playcall.cli",
            "call",
            "SearchForest",
            "--vehicle",
            "uav-2",
            "--fleet",
            fleet_file,
            "--wait",
            "5",
        ],
        capture_output=True,
        text=True,
        timeout=30,
        env=env,
        check=False,
    )
    assert call.returncode == 0, call.stdout + call.stderr
    assert "uav-2: accepted; play SearchForest" in call.stdout
    assert field.monitor.wait_for("uav-2", lambda s: s.play == "SearchForest", WAIT)
    status = subprocess.run(
        [sys.executable, "-m", "playcall.cli", "status", "--fleet", fleet_file],
        capture_output=True,
        text=True,
        timeout=30,
        env=env,
        check=False,
    )
    assert status.returncode == 0, status.stdout + status.stderr
    lines = status.stdout.splitlines()
    assert lines[1].split()[:2] == ["vehicle", "link"]
    assert {line.split()[0] for line in lines[2:]} == set(VEHICLES)
    assert all(line.split()[1] == "up" for line in lines[2:])
    assert "SearchForest" in next(line for line in lines if line.startswith("uav-2"))


def test_killed_vehicle_is_lost_within_a_second_and_restarts_initial(field: ProcessFleet) -> None:
    monitor = field.monitor
    call = field.operator.call("TrackTargetBC", vehicle="uav-3")
    assert monitor.wait_until(lambda m: m.acknowledged(call, ["uav-3"])["uav-3"], WAIT)
    first_boot = monitor.status("uav-3").boot
    killed = time.monotonic()
    field.kill("uav-3")
    assert monitor.wait_for("uav-3", lambda s: s.alive is False, 1.0)
    lost_at = monitor.status("uav-3").lost_at
    assert lost_at is not None and lost_at - killed < 1.0
    for other in ("uav-1", "uav-2"):
        assert monitor.status(other).alive
    field.restart("uav-3")
    assert monitor.wait_for("uav-3", lambda s: bool(s.alive) and s.boot != first_boot, 20.0)
    state = monitor.status("uav-3").state or {}
    assert state["play"] is None and state["last_call"] is None
    assert state["region"] == "R_o" and state["step"] == 0
    machine = explicit_of(isr_controller())
    assert machine is not None and state["fsa_state"] in machine.initial
    # the replayed old call (captured before the restart) does not revive the play
    field.operator.send(call)
    time.sleep(0.3)
    assert monitor.status("uav-3").play is None
    # a new call works at once
    again = field.operator.call("SearchForest", vehicle="uav-3")
    assert monitor.wait_until(lambda m: m.acknowledged(again, ["uav-3"])["uav-3"], WAIT)


def test_frozen_vehicle_is_lost_within_the_lease_and_found_when_it_resumes(
    field: ProcessFleet,
) -> None:
    monitor = field.monitor
    process = field.processes["uav-1"]
    frozen = time.monotonic()
    process.send_signal(signal.SIGSTOP)
    try:
        assert monitor.wait_for("uav-1", lambda s: s.alive is False, 3.0)
        lost_at = monitor.status("uav-1").lost_at
        assert lost_at is not None and lost_at - frozen < 2.0  # lease_ms: 1000
    finally:
        process.send_signal(signal.SIGCONT)
    assert monitor.wait_for("uav-1", lambda s: bool(s.alive), 10.0)


def test_a_vehicle_killed_and_restarted_gets_its_play_back(field: ProcessFleet) -> None:
    """SIGKILL of a vehicle process, then a restart: the fleet's runner (what `playcall
    fleet` runs every tick) calls its last play on it again; the log stays replayable
    (checked by the next test)."""
    monitor = field.monitor
    call = field.operator.call("SearchForest", vehicle="uav-2")
    assert monitor.wait_until(lambda m: m.acknowledged(call, ["uav-2"])["uav-2"], WAIT)
    first_boot = monitor.status("uav-2").boot
    field.step_script()  # the runner has seen uav-2 run SearchForest
    field.kill("uav-2")
    assert monitor.wait_for("uav-2", lambda s: s.alive is False, 3.0)
    field.restart("uav-2")
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline:
        field.step_script()
        status = monitor.status("uav-2")
        if status.boot != first_boot and status.play == "SearchForest":
            break
        time.sleep(0.1)
    status = monitor.status("uav-2")
    assert status.boot != first_boot and status.play == "SearchForest", status


def test_the_mission_log_of_the_run_replays_exactly(field: ProcessFleet) -> None:
    field.close()  # every agent leaves cleanly (SIGTERM) and the log is complete
    assert field.log_path is not None
    result = replay([field.log_path])
    assert result.ok, result.summary()
    assert set(result.vehicles) == set(VEHICLES)
    assert result.boots == 5  # uav-3 and uav-2 were restarted
    assert result.transitions >= 8
    kinds = {r.kind for r in read_records([field.log_path])}
    assert kinds >= {
        "boot",
        "reset",
        "transition",
        "call",
        "rejected",
        "sensors",
        "task",
        "connection",
        "vehicle-lost",
        "vehicle-found",
        "call-sent",
        "stop",
    }
    assert all(p.returncode == 0 for p in field.processes.values())
    # the frozen uav-1 saw its link to the operator go down and come back
    events = [str(d["event"]) for d in _log(field, "connection", "uav-1")]
    assert events[0] == "open" and "link-up" in events and "link-down" in events


def test_standalone_vehicle_with_status_serving_as_the_hub(tmp_path: Path) -> None:
    """Without `playcall fleet`: `playcall status --serve --watch` is the hub, a
    `playcall vehicle` process connects to it, and `playcall call` reaches it."""
    port = free_port()
    fleet_file = str(write_fleet(tmp_path, port=port))
    command = [sys.executable, "-m", "playcall.cli"]
    hub = subprocess.Popen(
        [
            *command,
            "status",
            "--fleet",
            fleet_file,
            "--serve",
            "--watch",
            "--duration",
            "4",
            "--interval",
            "0.5",
            "--timeout",
            "0.2",
            "--record",
            str(tmp_path / "hub.db"),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )

    def listening() -> bool:
        with socket.socket() as probe:
            return probe.connect_ex(("127.0.0.1", port)) == 0

    try:
        assert eventually(listening, 15.0), "the hub did not start listening"
        # the vehicle starts once the hub says it serves (its recorder subscribed): its
        # boot record then has a route to the recorder, even on a loaded machine
        assert hub.stderr is not None
        ready, _, _ = select.select([hub.stderr], [], [], 15.0)
        served = hub.stderr.readline() if ready else ""
        assert served.startswith("status: serving fleet test on"), served
        vehicle = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "playcall.cli.vehicle",
                "--id",
                "uav-2",
                "--fleet",
                fleet_file,
                "--simulate",
                "--duration",
                "3",
                "--log",
                str(tmp_path / "uav-2.db"),
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        call = subprocess.run(
            [
                *command,
                "call",
                "TrackTargetBC",
                "--vehicle",
                "uav-2",
                "--fleet",
                fleet_file,
                "--wait",
                "4",
            ],
            capture_output=True,
            text=True,
            timeout=30,
            check=False,
        )
        assert call.returncode == 0, call.stdout + call.stderr
        assert "uav-2: accepted; play TrackTargetBC" in call.stdout
    finally:
        _, vehicle_err = vehicle.communicate(timeout=30)
        out, _ = hub.communicate(timeout=30)
    assert vehicle.returncode == 0, vehicle_err
    assert "vehicle uav-2 of fleet test: up" in vehicle_err
    assert hub.returncode == 1  # uav-1 and uav-3 never came
    assert "TrackTargetBC" in out
    assert replay([tmp_path / "uav-2.db"]).ok
    recorded = replay([tmp_path / "hub.db"])  # the hub recorded the vehicle's log feed
    assert recorded.ok and recorded.boots == 1, recorded.summary()


@pytest.mark.parametrize("how", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_agents_die_with_the_fleet_process(tmp_path: Path, how: signal.Signals) -> None:
    """`playcall fleet --zenoh` killed (even with SIGKILL, which it cannot handle): no
    vehicle agent of it is alive once its exit grace (EXIT_GRACE_S, 3 s) is over."""
    psutil = pytest.importorskip("psutil")
    port = free_port()
    fleet_file = write_fleet(tmp_path, port=port)
    errors = (tmp_path / "fleet.stderr").open("w")
    runner = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "playcall.cli",
            "fleet",
            str(fleet_file),
            "--zenoh",
            "--duration",
            "120",
        ],
        stdout=subprocess.DEVNULL,
        stderr=errors,
    )
    try:
        parent = psutil.Process(runner.pid)

        def agents() -> list[object]:
            try:
                return [
                    p
                    for p in parent.children(recursive=True)
                    if "playcall.cli.vehicle" in " ".join(p.cmdline())
                ]
            except psutil.Error:
                return []

        assert eventually(lambda: len(agents()) == len(VEHICLES), 60.0), (
            tmp_path / "fleet.stderr"
        ).read_text()
        children = agents()
        time.sleep(1.0)  # let them come up on the bus
        runner.send_signal(how)
        runner.wait(timeout=30)

        def all_gone() -> bool:
            for child in children:
                try:
                    if child.status() != psutil.STATUS_ZOMBIE:  # type: ignore[attr-defined]
                        return False
                except psutil.NoSuchProcess:
                    continue
            return True

        # each agent gets SIGTERM from the kernel and leaves cleanly, or exits anyway
        # EXIT_GRACE_S later (the promise); one second more for the scheduler
        deadline = EXIT_GRACE_S + 1.0
        assert eventually(all_gone, deadline), [c.pid for c in children]  # type: ignore[attr-defined]
    finally:
        if runner.poll() is None:
            runner.kill()
            runner.wait(timeout=10)
        errors.close()


def test_operators_sign_with_their_own_keys_across_processes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Vehicle processes read the listed operators' keys themselves (an environment
    variable, a key file); `playcall call --operator` signs with that operator's key;
    the fleet key no longer signs calls."""
    from playcall.fleet.operator import Operator
    from tests.test_fleet_helpers import KEY

    alice, bob = "alice-key-0123456789abcdef", "bob-key-0123456789abcdef00"
    monkeypatch.setenv("PLAYCALL_TEST_ALICE_KEY", alice)  # inherited by the processes
    (tmp_path / "bob.key").write_text(bob + "\n", encoding="utf-8")
    port = free_port()
    extra = (
        "operators:\n"
        "  - {name: alice, key_env: PLAYCALL_TEST_ALICE_KEY}\n"
        "  - {name: bob, key_file: bob.key}\n"
    )
    fleet_file = write_fleet(tmp_path, port=port, extra=extra)
    fleet = load_fleet(fleet_file)
    command = [sys.executable, "-m", "playcall.cli", "call", "SearchForest"]
    target = ["--vehicle", "uav-2", "--fleet", str(fleet_file)]
    ambiguous = subprocess.run(
        [*command, *target], capture_output=True, text=True, timeout=30, check=False
    )
    assert ambiguous.returncode == 2 and "--operator NAME, one of alice, bob" in ambiguous.stderr
    controller = isr_controller()
    runner = ProcessFleet(
        fleet,
        workdir=tmp_path / "work",
        log_path=tmp_path / "mission.db",
        controllers={v: controller for v in VEHICLES},
    )
    try:
        runner.start()
        monitor = runner.monitor
        up = monitor.wait_until(
            lambda m: all(s.alive and s.state is not None for s in m.snapshot()), 30.0
        )
        assert up, "\n".join(runner.stderr_of(v) for v in VEHICLES)
        call = subprocess.run(
            [*command, *target, "--operator", "alice", "--wait", "5"],
            capture_output=True,
            text=True,
            timeout=30,
            check=False,
        )
        assert call.returncode == 0, call.stdout + call.stderr
        station = Operator(fleet, runner.bus, key=bob.encode(), name="bob", sender="bob-station")
        by_bob = station.call("TrackTargetBC", vehicle="uav-1")
        assert monitor.wait_until(lambda m: m.acknowledged(by_bob, ["uav-1"])["uav-1"], WAIT)
        Operator(fleet, runner.bus, key=KEY.encode()).call(None, vehicle="uav-1")

        def refused() -> bool:
            return any(r["reason"] == "unknown-operator" for r in _log(runner, "rejected", "uav-1"))

        assert eventually(refused, WAIT)
        assert monitor.status("uav-1").play == "TrackTargetBC"
    finally:
        runner.close()
    assert [c["operator"] for c in _log(runner, "call", "uav-2")] == ["alice"]
    assert [c["operator"] for c in _log(runner, "call", "uav-1")] == ["bob"]
