"""The fleet on ROS 2 topics over DDS (``playcall fleet --ros2``).

A real ``playcall fleet --ros2`` process (embedded runner) and a real Cyclone DDS
participant in this test process, as a ROS 2 node would be, with the documented
configuration (loopback, no multicast, localhost peers) on a DDS domain of this test
run. The subscriber sees every state the vehicles publish (compared field by field with
the states of the mission log); a call signed with the fleet's key and published on DDS
moves a vehicle; a forged call and a call on another vehicle's topic are refused and
logged. Every socket of the fleet process is on the loopback interface: bound to
127.0.0.1, or bound to the wildcard address by Cyclone and pinned to the loopback
device (read back from the process's own socket with pidfd_getfd).
"""

from __future__ import annotations

import ctypes
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner

pytest.importorskip("cyclonedds")
pytest.importorskip("cyclonedds_idl")
pytest.importorskip("psutil")

import psutil
from cyclonedds.core import Policy, Qos
from cyclonedds.domain import Domain, DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from playcall.cli import main
from playcall.fleet.messages import Call, new_id, new_nonce
from playcall.fleet.missionlog import read_records
from playcall.ros2 import msgs
from playcall.ros2.dds_bridge import (
    DdsBridge,
    DdsBridgeError,
    cyclone_config,
    dds_topic,
    domain_id_from_env,
    ros_names,
    ros_topic,
)
from tests.test_fleet_helpers import KEY, eventually, write_fleet

WAIT = 10.0
VEHICLES = ("uav-1", "uav-2", "uav-3")
DOMAIN = 100 + os.getpid() % 100  # one DDS domain per test run: runs side by side never mix
LINUX = sys.platform.startswith("linux")


class Peer:
    """A DDS participant of this process on the fleet's topics, as a ROS 2 node is."""

    def __init__(self, domain_id: int) -> None:
        self.domain = Domain(domain_id, cyclone_config())
        self.participant = DomainParticipant(domain_id)
        xcdr1 = Policy.DataRepresentation(use_cdrv0_representation=True)
        reliable = Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100))
        state_qos = Qos(reliable, Policy.Durability.TransientLocal, Policy.History.KeepAll, xcdr1)
        call_qos = Qos(reliable, Policy.Durability.Volatile, Policy.History.KeepLast(10), xcdr1)
        state_type: Any = msgs.State
        call_type: Any = msgs.Call
        self.readers: dict[str, Any] = {}
        self.writers: dict[str, Any] = {}
        for vehicle in VEHICLES:
            topic = Topic(
                self.participant, dds_topic(ros_topic(vehicle, "state")), state_type, state_qos
            )
            self.readers[vehicle] = DataReader(self.participant, topic, qos=state_qos)
            topic = Topic(
                self.participant, dds_topic(ros_topic(vehicle, "call")), call_type, call_qos
            )
            self.writers[vehicle] = DataWriter(self.participant, topic, qos=call_qos)
        self.states: list[msgs.State] = []

    def poll(self) -> list[msgs.State]:
        for reader in self.readers.values():
            # (an InvalidSample says a writer left)
            self.states.extend(s for s in reader.take(N=1000) if isinstance(s, msgs.State))
        return self.states

    def matched(self, vehicle: str) -> bool:
        return bool(self.writers[vehicle].get_publication_matched_status().current_count)

    def close(self) -> None:
        self.readers.clear()
        self.writers.clear()
        self.participant.__del__()
        self.domain.__del__()


@pytest.fixture
def peer() -> Iterator[Peer]:
    node = Peer(DOMAIN)
    try:
        yield node
    finally:
        node.close()


def signed_call(play: str, vehicle: str, key: bytes, *, sender: str = "ros2-test") -> msgs.Call:
    call = Call(
        fleet="test",
        call_id=new_id("call-"),
        sender=sender,
        seq=int(time.time() * 1000),
        ts_ms=int(time.time() * 1000),
        nonce=new_nonce(),
        play=play,
        vehicle=vehicle,
    )
    return msgs.call_message(call.signed(key))


def _pidfd_getfd(pid: int, fd: int) -> int:
    """A copy of file descriptor ``fd`` of process ``pid`` (Linux pidfd_getfd)."""
    libc = ctypes.CDLL(None, use_errno=True)
    pidfd = os.pidfd_open(pid)
    try:
        local = int(libc.syscall(438, pidfd, fd, 0))  # SYS_pidfd_getfd, every architecture
    finally:
        os.close(pidfd)
    if local < 0:
        errno = ctypes.get_errno()
        raise OSError(errno, os.strerror(errno))
    return local


def loopback_only(pid: int) -> list[str]:
    """What is wrong with the sockets of ``pid`` (empty: each is bound to a loopback
    address, or to the wildcard address and pinned to the loopback device)."""
    problems = []
    connections = psutil.Process(pid).net_connections(kind="inet")
    assert connections, "the fleet process has no socket at all"
    for connection in connections:
        address = connection.laddr.ip
        if address.startswith("127.") or address == "::1":
            continue
        if address in ("0.0.0.0", "::"):
            with socket.socket(fileno=_pidfd_getfd(pid, connection.fd)) as sock:
                device = sock.getsockopt(socket.SOL_SOCKET, socket.SO_BINDTODEVICE, 16)
            if device.rstrip(b"\0") == b"lo":
                continue
        problems.append(f"{connection.laddr} (type {connection.type})")
    return problems


def bridge_rejections(log: Path) -> list[Any]:
    """The ``rejected`` records the DDS bridge wrote (readable while the fleet runs)."""
    return [
        r
        for r in read_records([log])
        if r.kind == "rejected" and r.source.startswith("operator:ros2-")
    ]


class FleetProcess:
    """``playcall fleet FLEET --ros2`` in a process of its own; stdout collected."""

    def __init__(self, fleet: Path, log: Path, *extra: str) -> None:
        env = {**os.environ, "ROS_DOMAIN_ID": str(DOMAIN), "PYTHONUNBUFFERED": "1"}
        command = [sys.executable, "-m", "playcall.cli", "fleet", str(fleet), "--ros2"]
        command += ["--log", str(log), "--status-every", "1000", *extra]
        self.process = subprocess.Popen(
            command,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=env,
        )
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.process.stdout is not None
        for line in self.process.stdout:
            self.lines.append(line)

    @property
    def output(self) -> str:
        return "".join(self.lines)

    def stop(self) -> int:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
        try:
            code = self.process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.process.kill()
            code = self.process.wait(timeout=10)
        self._reader.join(timeout=5)
        if self.process.stdout is not None:
            self.process.stdout.close()
        return code


@pytest.mark.skipif(not LINUX, reason="pidfd_getfd and SO_BINDTODEVICE are Linux's")
def test_fleet_on_ros2_topics(tmp_path: Path, peer: Peer) -> None:
    fleet = write_fleet(tmp_path, extra="log: {states: all}\n")
    log = tmp_path / "mission.db"
    run = FleetProcess(fleet, log)
    try:
        assert eventually(lambda: "ros2: DDS domain" in run.output, 60), run.output
        assert f"DDS domain {DOMAIN} on 127.0.0.1, no multicast" in run.output
        assert "/uav_1/playcall/state" in run.output
        # every vehicle's state arrives, and the call readers are there
        assert eventually(lambda: {s.vehicle for s in peer.poll()} == set(VEHICLES), WAIT), (
            run.output
        )
        assert eventually(lambda: all(peer.matched(v) for v in VEHICLES), WAIT)

        # a signed call moves uav-3
        good = signed_call("SearchForest", "uav-3", KEY.encode())
        peer.writers["uav-3"].write(good)
        assert eventually(
            lambda: any(
                s.vehicle == "uav-3" and s.last_call == good.call_id and s.play == "SearchForest"
                for s in peer.poll()
            ),
            WAIT,
        ), run.output
        # a forged one (another key) and one for uav-2 on uav-1's topic are refused
        forged = signed_call("SearchForest", "uav-1", b"not-the-key-of-this-fleet-at-all")
        peer.writers["uav-1"].write(forged)
        elsewhere = signed_call("SearchForest", "uav-2", KEY.encode(), sender="ros2-other")
        peer.writers["uav-1"].write(elsewhere)
        assert eventually(lambda: len(bridge_rejections(log)) == 2, WAIT), run.output

        assert loopback_only(run.process.pid) == []
        stopped_ms = int(time.time() * 1000)
    finally:
        code = run.stop()
    assert code == 0, run.output

    records = read_records([log])
    logged = [r for r in records if r.kind == "state" and r.data["ts_ms"] < stopped_ms]
    assert {r.vehicle for r in logged} == set(VEHICLES)
    assert any(r.data["last_call"] == good.call_id for r in logged)

    def seen() -> dict[tuple[str, str, int], msgs.State]:
        return {(s.vehicle, s.boot, s.seq): s for s in peer.poll()}

    wanted = {(r.data["vehicle"], r.data["boot"], r.data["seq"]) for r in logged}
    assert eventually(lambda: wanted <= set(seen()), WAIT), sorted(wanted - set(seen()))[:5]
    received = seen()
    for record in logged:  # the DDS message is the logged state, field by field
        key = (record.data["vehicle"], record.data["boot"], record.data["seq"])
        assert msgs.state_json(received[key]) == record.data

    calls = [r for r in records if r.kind == "call"]
    assert [(r.vehicle, r.data["call_id"]) for r in calls] == [("uav-3", good.call_id)]
    rejected = bridge_rejections(log)
    reasons = {(r.data["reason"], r.data["key"], r.data["channel"]) for r in rejected}
    assert reasons == {
        ("forged", "/uav_1/playcall/call", "ros2"),
        ("wrong-target", "/uav_1/playcall/call", "ros2"),
    }, rejected
    assert all(r.vehicle == "uav-1" and r.source.startswith("operator:ros2-") for r in rejected)
    forged_row = next(r for r in rejected if r.data["reason"] == "forged")
    assert "operator operator's key" in forged_row.data["detail"]
    assert forged.call_id in forged_row.data["message"]
    assert not any(s.last_call in (forged.call_id, elsewhere.call_id) for s in peer.states)


def test_a_bad_domain_id_is_refused() -> None:
    assert domain_id_from_env({}) == 0
    assert domain_id_from_env({"ROS_DOMAIN_ID": " 7 "}) == 7
    for text in ("233", "-1", "seven"):
        with pytest.raises(DdsBridgeError, match="ROS_DOMAIN_ID is"):
            domain_id_from_env({"ROS_DOMAIN_ID": text})


def test_fleet_ros2_bad_domain_exits_2(tmp_path: Path) -> None:
    fleet = write_fleet(tmp_path)
    result = CliRunner().invoke(
        main,
        ["fleet", str(fleet), "--ros2", "--duration", "0.1", "--log", str(tmp_path / "m.db")],
        env={"ROS_DOMAIN_ID": "999"},
    )
    assert result.exit_code == 2, result.output
    assert "ROS_DOMAIN_ID is '999': give a domain ID from 0 to 232" in result.output
    assert "Traceback" not in result.output


def test_fleet_ros2_without_cyclonedds_says_how_to_install_it(tmp_path: Path) -> None:
    fleet = write_fleet(tmp_path)
    script = "import sys; sys.modules['cyclonedds'] = None\nfrom playcall.cli import main; main()"
    command = [sys.executable, "-c", script, "fleet", str(fleet), "--ros2"]
    command += ["--duration", "0.1", "--log", str(tmp_path / "m.db")]
    done = subprocess.run(
        command,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2, done.stdout + done.stderr
    assert "--ros2 needs the Python package cyclonedds" in done.stderr
    assert "pip install 'playcall[ros2]'" in done.stderr
    assert "Traceback" not in done.stderr


def test_two_vehicles_with_one_ros_name_are_refused() -> None:
    assert ros_names(["uav-1", "ugv.2", "3rd"]) == {
        "uav-1": "uav_1",
        "ugv.2": "ugv_2",
        "3rd": "v3rd",
    }
    with pytest.raises(DdsBridgeError, match="vehicles uav-1 and uav_1 have one ROS name, uav_1"):
        ros_names(["uav-1", "uav_1"])


def test_the_bridge_checks_calls_as_a_vehicle_does(tmp_path: Path) -> None:
    """Each refusal has the vehicle's reason and a bounded row in the mission log; a
    call that passes is forwarded byte for byte as the signed JSON (no DDS needed)."""
    from playcall.fleet.bus import EmbeddedNetwork
    from playcall.fleet.loader import load_fleet
    from playcall.fleet.messages import decode
    from playcall.fleet.missionlog import MissionLog

    fleet = load_fleet(write_fleet(tmp_path))
    network = EmbeddedNetwork()
    seen: list[tuple[str, dict[str, Any]]] = []
    network.bus().subscribe("playcall/test/*/call", lambda k, p: seen.append((k, decode(p))))
    log = MissionLog(tmp_path / "m.db")
    bridge = DdsBridge(fleet, network.bus(), log=log, domain_id=DOMAIN)
    key = KEY.encode()

    good = signed_call("SearchForest", "uav-2", key)
    assert bridge.on_call("uav-2", good)
    assert seen == [("playcall/test/uav-2/call", msgs.call_json(good))]

    two_targets = signed_call("SearchForest", "uav-2", key)
    two_targets.target_team = "bc-team"
    stranger = signed_call("SearchForest", "uav-2", key)
    stranger.operator_name = "mallory"
    other_fleet = Call(
        fleet="other",
        call_id=new_id("call-"),
        sender="x",
        seq=1,
        ts_ms=int(time.time() * 1000),
        nonce=new_nonce(),
        play="SearchForest",
        vehicle="uav-2",
    )
    tampered = signed_call("SearchForest", "uav-2", key)
    tampered.play = "TrackTargetBC"
    cases = [
        (two_targets, "malformed"),
        (stranger, "unknown-operator"),
        (msgs.call_message(other_fleet.signed(key)), "wrong-fleet"),
        (msgs.call_message(other_fleet.body()), "unauthenticated"),
        (tampered, "forged"),
        (signed_call("SearchForest", "uav-3", key), "wrong-target"),
    ]
    for message, _ in cases:
        assert not bridge.on_call("uav-2", message)
    assert len(seen) == 1
    assert bridge.rejected == {reason: 1 for _, reason in cases}
    bridge.rejections.flush()
    log.close()
    rows = [r for r in read_records([tmp_path / "m.db"]) if r.kind == "rejected"]
    assert sorted(r.data["reason"] for r in rows) == sorted(reason for _, reason in cases)
    assert {r.data["key"] for r in rows} == {"/uav_2/playcall/call"}
    assert {r.vehicle for r in rows} == {"uav-2"}


def test_the_documented_configuration_is_the_bridge_s() -> None:
    """docs/ros2.md gives ROS 2 users the bridge's Cyclone configuration verbatim."""
    docs = (Path(__file__).resolve().parent.parent / "docs" / "ros2.md").read_text("utf-8")
    block = docs.split("<!-- cyclone-config -->", 1)[1].split("```xml\n", 1)[1]
    documented = block.split("```", 1)[0]
    assert "".join(line.strip() for line in documented.splitlines()) == cyclone_config()
    config = cyclone_config()
    assert "<AllowMulticast>false</AllowMulticast>" in config
    assert '<NetworkInterface address="127.0.0.1"/>' in config
    assert '<Peers><Peer address="127.0.0.1"/></Peers>' in config
    assert '<Domain id="3">' in cyclone_config(3)
