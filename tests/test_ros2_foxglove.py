"""The Foxglove live view (``playcall fleet --foxglove [PORT]``).

A real embedded fleet served by the foxglove-sdk WebSocket server on loopback, and a
WebSocket client (websockets) speaking the Foxglove WebSocket protocol as the Foxglove
app does: it reads the server's ``serverInfo`` and ``advertise``, subscribes to every
channel and decodes the binary message frames (opcode 1: subscription ID, log time,
payload). A play call, a fuel fault and the map arrive on their topics. A port in use
and a missing foxglove-sdk exit with code 2 and say what to do.
"""

from __future__ import annotations

import json
import socket
import struct
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner

pytest.importorskip("foxglove")
pytest.importorskip("websockets")
pytest.importorskip("cyclonedds_idl")

from websockets.sync.client import ClientConnection, connect

from playcall.cli import main
from playcall.fleet.loader import load_fleet
from playcall.fleet.runner import EmbeddedFleet
from playcall.ros2.foxglove_view import FoxgloveView
from tests.test_fleet_helpers import isr_controller, write_fleet

WAIT = 10.0
# the Foxglove app offers both; foxglove-sdk 0.30 answers with the first
SUBPROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]
VEHICLES = ("uav-1", "uav-2", "uav-3")


class Client:
    """A Foxglove WebSocket client: channels by topic, messages by topic."""

    def __init__(self, connection: ClientConnection) -> None:
        self.connection = connection
        self.server: dict[str, Any] = {}
        self.channels: dict[str, dict[str, Any]] = {}
        self.subscribed: dict[int, str] = {}
        self.messages: dict[str, list[tuple[int, bytes]]] = {}

    def pump(self, until: Any, timeout: float = WAIT) -> bool:
        """Read frames (subscribing to new channels) until ``until()`` holds."""
        deadline = time.monotonic() + timeout
        while not until():
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            try:
                frame = self.connection.recv(timeout=min(left, 0.5))
            except TimeoutError:
                continue
            if isinstance(frame, str):
                self._text(json.loads(frame))
            else:
                self._binary(frame)
        return True

    def _text(self, message: dict[str, Any]) -> None:
        if message["op"] == "serverInfo":
            self.server = message
        elif message["op"] == "advertise":
            fresh = []
            for channel in message["channels"]:
                self.channels[channel["topic"]] = channel
                ident = len(self.subscribed) + 1
                self.subscribed[ident] = channel["topic"]
                fresh.append({"id": ident, "channelId": channel["id"]})
            self.connection.send(json.dumps({"op": "subscribe", "subscriptions": fresh}))

    def _binary(self, frame: bytes) -> None:
        assert frame[0] == 1, frame[:1]  # Message Data
        subscription, log_time = struct.unpack_from("<IQ", frame, 1)
        topic = self.subscribed[subscription]
        self.messages.setdefault(topic, []).append((log_time, frame[13:]))

    def json(self, topic: str) -> list[Any]:
        assert self.channels[topic]["encoding"] == "json"
        return [json.loads(payload) for _, payload in self.messages.get(topic, [])]


@pytest.fixture
def fleet_view(tmp_path: Path) -> Iterator[tuple[EmbeddedFleet, FoxgloveView]]:
    fleet = load_fleet(write_fleet(tmp_path))
    runner = EmbeddedFleet(fleet, controllers={v: isr_controller() for v in VEHICLES})
    view = FoxgloveView(runner.fleet, runner.monitor, port=0).start()
    try:
        runner.start()
        yield runner, view
    finally:
        view.close()
        runner.close()


def test_channels_are_advertised_and_messages_arrive(
    fleet_view: tuple[EmbeddedFleet, FoxgloveView],
) -> None:
    runner, view = fleet_view
    assert view.url.startswith("ws://127.0.0.1:") and view.port > 0
    with connect(view.url, subprotocols=SUBPROTOCOLS) as connection:
        assert connection.subprotocol in SUBPROTOCOLS
        client = Client(connection)
        per_vehicle = {
            f"/{v.replace('-', '_')}/playcall/{leaf}"
            for v in VEHICLES
            for leaf in ("state", "play", "behaviors", "sensors")
        }
        topics = {"/map", "/vehicles", "/alerts", *per_vehicle}
        assert client.pump(lambda: topics <= set(client.channels)), set(client.channels)
        assert client.server["name"] == "playcall fleet test"
        assert set(client.channels) == topics
        assert client.channels["/map"]["schemaName"] == "foxglove.SceneUpdate"
        assert client.channels["/vehicles"]["schemaName"] == "foxglove.SceneUpdate"
        assert client.channels["/alerts"]["schemaName"] == "foxglove.Log"
        state = client.channels["/uav_1/playcall/state"]
        assert (state["encoding"], state["schemaEncoding"]) == ("json", "jsonschema")
        assert json.loads(state["schema"])["title"] == "playcall.State"

        # the map (republished every second) and the vehicles as a scene
        assert client.pump(lambda: "/map" in client.messages and "/vehicles" in client.messages)
        scene = client.messages["/map"][-1][1]
        for region in ("R_o", "R_CS", "R_BC", "R_F"):
            assert f"region/isr-demo/{region}".encode() in scene
        assert b"vehicle/uav-1" in client.messages["/vehicles"][-1][1]

        # a play call shows on the vehicle's topics
        call = runner.operator.call("SearchForest", vehicle="uav-3")

        def called() -> bool:
            return any(p["last_call"] == call.call_id for p in client.json("/uav_3/playcall/play"))

        assert client.pump(called)
        plays = client.json("/uav_3/playcall/play")
        assert next(p for p in plays if p["last_call"] == call.call_id)["play"] == "SearchForest"
        states = client.json("/uav_3/playcall/state")
        assert all(s["vehicle"] == "uav-3" and "mac" not in s for s in states)
        times = [t for t, _ in client.messages["/uav_3/playcall/state"]]
        assert times == sorted(times) and times[0] > 0  # the vehicle's clock, in ns

        # a fuel fault: the sensor topic and an alert
        runner.operator.inject("uav-2", {"Fuel": False})

        def fuel_failed() -> bool:
            sensors = client.json("/uav_2/playcall/sensors")
            alerts = [payload for _, payload in client.messages.get("/alerts", [])]
            return any(s.get("Fuel") is False for s in sensors) and any(
                b"uav-2: health sensor Fuel failed" in alert for alert in alerts
            )

        assert client.pump(fuel_failed), client.messages.get("/alerts")
        behaviors = client.json("/uav_2/playcall/behaviors")[-1]
        assert set(behaviors["running"]) >= {"SearchArea"}
        assert all(isinstance(v, bool) for v in behaviors["running"].values())


def test_a_port_in_use_exits_2(tmp_path: Path) -> None:
    fleet = write_fleet(tmp_path)
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        log = str(tmp_path / "m.db")
        result = CliRunner().invoke(
            main,
            ["fleet", str(fleet), "--foxglove", str(port), "--duration", "0.1", "--log", log],
        )
    assert result.exit_code == 2, result.output
    assert f"cannot serve Foxglove on 127.0.0.1:{port}: the port is in use" in result.output
    assert "give --foxglove another port (0: any free port)" in result.output
    assert "Traceback" not in result.output


def test_fleet_foxglove_without_the_sdk_says_how_to_install_it(tmp_path: Path) -> None:
    fleet = write_fleet(tmp_path)
    script = "import sys; sys.modules['foxglove'] = None\nfrom playcall.cli import main; main()"
    command = [sys.executable, "-c", script, "fleet", str(fleet), "--foxglove", "0"]
    command += ["--duration", "0.1", "--log", str(tmp_path / "m.db")]
    done = subprocess.run(command, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2, done.stdout + done.stderr
    assert "--foxglove needs the Python package foxglove-sdk" in done.stderr
    assert "pip install 'playcall[ros2]'" in done.stderr
    assert "Traceback" not in done.stderr
