"""The fleet live in Foxglove (``playcall fleet --foxglove [PORT]``).

:class:`FoxgloveView` serves a running fleet with the foxglove-sdk WebSocket server,
on the loopback interface only (127.0.0.1; from another machine, tunnel the port over
SSH). It follows the fleet's :class:`~playcall.fleet.operator.FleetMonitor` (every
authenticated state, every liveliness change) and publishes

* ``/map`` (``foxglove.SceneUpdate``): every region of the vehicles' playbooks as an
  outline with its name, in frame ``map`` (the playbook's coordinates);
* ``/vehicles`` (``foxglove.SceneUpdate``): each vehicle as a cube at its position from
  the continuous simulator, labelled with its ID and play (grey while it is lost);
* per vehicle (ROS name, ``uav-1`` → ``uav_1``), JSON with a JSON Schema:
  ``/uav_1/playcall/state`` (the whole state message of docs/fleet.md),
  ``/uav_1/playcall/play`` (play, region, last call, fallback),
  ``/uav_1/playcall/behaviors`` (the running behaviors, and each of the playbook's
  behaviors as true/false, for plots) and ``/uav_1/playcall/sensors`` (each sensor);
* ``/alerts`` (``foxglove.Log``): the console's alerts (docs/console.md: a health
  sensor failed or restored, a contingency took over, an assumption violation, the
  fallback, a vehicle lost or found), Error for danger, Warning, Info.

Callbacks run on the bus threads and only hand messages to the server (which queues
them per client). The map and the vehicles are published again every
:data:`REPUBLISH_S` seconds for clients that connect later.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from playcall.errors import PlaycallError
from playcall.fleet.model import Fleet
from playcall.fleet.operator import FleetMonitor, VehicleStatus
from playcall.ros2 import require

if TYPE_CHECKING:
    from foxglove.websocket import WebSocketServer

HOST = "127.0.0.1"
DEFAULT_PORT = 8765
REPUBLISH_S = 1.0

LEVELS = {"danger": "Error", "warning": "Warning", "info": "Info"}

Region = tuple[str, str, list[list[tuple[float, float]]], tuple[float, float]]
"""(playbook, region name, outlines, label position) of one region of the map."""


class FoxglovePortInUse(PlaycallError):
    """The Foxglove server's port is taken (exit code 2)."""


def _object_schema(title: str, properties: dict[str, Any]) -> dict[str, Any]:
    return {"title": title, "type": "object", "properties": properties}


STATE_SCHEMA = _object_schema(
    "playcall.State",
    {
        "vehicle": {"type": "string"},
        "play": {"type": ["string", "null"]},
        "region": {"type": ["string", "null"]},
        "behaviors": {"type": "array", "items": {"type": "string"}},
        "sensors": {"type": "object", "additionalProperties": {"type": "boolean"}},
        "step": {"type": "integer"},
        "fsa_state": {"type": ["integer", "null"]},
        "fallback": {"type": "boolean"},
        "sim": {"type": ["object", "null"]},
    },
)
PLAY_SCHEMA = _object_schema(
    "playcall.Play",
    {
        "play": {"type": ["string", "null"]},
        "region": {"type": ["string", "null"]},
        "physical_region": {"type": ["string", "null"]},
        "last_call": {"type": ["string", "null"]},
        "fallback": {"type": "boolean"},
    },
)
BEHAVIORS_SCHEMA = _object_schema(
    "playcall.Behaviors",
    {
        "behaviors": {"type": "array", "items": {"type": "string"}},
        "running": {"type": "object", "additionalProperties": {"type": "boolean"}},
    },
)
SENSORS_SCHEMA = {
    "title": "playcall.Sensors",
    "type": "object",
    "additionalProperties": {"type": "boolean"},
}


class FoxgloveView:
    """The Foxglove live view of one fleet (see the module docstring). :meth:`start`
    it after the monitor; :meth:`close` it before."""

    def __init__(
        self,
        fleet: Fleet,
        monitor: FleetMonitor,
        *,
        port: int = DEFAULT_PORT,
        mission_time: Callable[[], float] | None = None,
    ) -> None:
        self.fleet = fleet
        self.monitor = monitor
        self.requested_port = port
        self._begin = time.monotonic()
        self.mission_time = mission_time or (lambda: time.monotonic() - self._begin)
        self._fox: Any = require("foxglove", "foxglove-sdk", "--foxglove")
        require("cyclonedds_idl", "cyclonedds-idl", "--foxglove")  # ROS names (msgs)
        self._server: WebSocketServer | None = None
        self._lock = threading.Lock()
        self._alerts_sent = 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.published: dict[str, int] = {}

    @property
    def port(self) -> int:
        """The port served (the one chosen by the system when asked for 0)."""
        if self._server is None:
            raise PlaycallError("the Foxglove view is not started")
        return int(self._server.port)

    @property
    def url(self) -> str:
        return f"ws://{HOST}:{self.port}"

    def start(self) -> FoxgloveView:
        from foxglove.channels import LogChannel, SceneUpdateChannel

        from playcall.console.live import LiveState, fleet_kits
        from playcall.ros2.msgs import ros_name

        fox = self._fox
        self._context = fox.Context()
        try:
            self._server = fox.start_server(
                name=f"playcall fleet {self.fleet.name}",
                host=HOST,
                port=self.requested_port,
                context=self._context,
            )
        except RuntimeError as error:
            if "in use" in str(error):
                raise FoxglovePortInUse(
                    f"cannot serve Foxglove on {HOST}:{self.requested_port}: the port is in "
                    "use; give --foxglove another port (0: any free port)"
                ) from None
            raise PlaycallError(f"cannot start the Foxglove server: {error}") from None
        self.kits = fleet_kits(self.fleet)
        self._map = SceneUpdateChannel("/map", context=self._context)
        self._vehicles = SceneUpdateChannel("/vehicles", context=self._context)
        self._alerts = LogChannel("/alerts", context=self._context)
        self._channels: dict[tuple[str, str], Any] = {}
        for vehicle in self.fleet.vehicle_ids:
            base = f"/{ros_name(vehicle)}/playcall"
            for leaf, schema in (
                ("state", STATE_SCHEMA),
                ("play", PLAY_SCHEMA),
                ("behaviors", BEHAVIORS_SCHEMA),
                ("sensors", SENSORS_SCHEMA),
            ):
                self._channels[(vehicle, leaf)] = fox.Channel(
                    f"{base}/{leaf}",
                    schema=fox.Schema(
                        name=str(schema["title"]),
                        encoding="jsonschema",
                        data=json.dumps(schema).encode("utf-8"),
                    ),
                    message_encoding="json",
                    context=self._context,
                )
        self.live = LiveState(self.fleet, self.kits, mission_time=self.mission_time)
        self.live.attach(self.monitor)
        self.monitor.on_change(self._on_change)
        self._publish_scene()
        for status in self.monitor.snapshot():
            if status.state is not None:
                self._publish_state(status)
        self._thread = threading.Thread(target=self._republish, name="foxglove", daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2)
        if self._server is not None:
            self._server.stop()

    def __enter__(self) -> FoxgloveView:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- publishing ---------------------------------------------------------------

    def _count(self, topic: str) -> None:
        self.published[topic] = self.published.get(topic, 0) + 1

    def _republish(self) -> None:
        while not self._stop.wait(REPUBLISH_S):
            self._publish_scene()

    def _on_change(self, status: VehicleStatus) -> None:
        """A monitor listener (a bus thread): the vehicle's topics, its cube, new alerts."""
        current = self.monitor.status(status.vehicle)
        if current.state is not None:
            self._publish_state(current)
        self._publish_vehicles()
        self._publish_alerts()

    def _publish_state(self, status: VehicleStatus) -> None:
        state = status.state
        if state is None:
            return
        vehicle = status.vehicle
        body = {k: v for k, v in state.items() if k != "mac"}
        behaviors = [str(b) for b in state.get("behaviors") or ()]
        kit = self.kits.get(vehicle)
        known = kit.behaviors if kit is not None else ()
        messages = {
            "state": body,
            "play": {
                "play": state.get("play"),
                "region": state.get("region"),
                "physical_region": state.get("physical_region"),
                "last_call": state.get("last_call"),
                "fallback": bool(state.get("fallback")),
            },
            "behaviors": {
                "behaviors": behaviors,
                "running": {name: name in behaviors for name in (*known, *behaviors)},
            },
            "sensors": {str(k): bool(v) for k, v in dict(state.get("sensors") or {}).items()},
        }
        stamp = int(state.get("ts_ms") or 0) * 1_000_000 or None
        for leaf, message in messages.items():
            channel = self._channels[(vehicle, leaf)]
            channel.log(message, log_time=stamp)
            self._count(channel.topic())

    def _publish_scene(self) -> None:
        self._publish_map()
        self._publish_vehicles()

    def _publish_map(self) -> None:
        from foxglove.messages import (
            Color,
            LinePrimitive,
            LinePrimitiveLineType,
            Point3,
            Pose,
            SceneEntity,
            SceneUpdate,
            TextPrimitive,
            Vector3,
        )

        entities = []
        for playbook_name, region, outlines, label_at in self._regions():
            lines = [
                LinePrimitive(
                    type=LinePrimitiveLineType.LineLoop,
                    thickness=2.0,
                    scale_invariant=True,
                    points=[Point3(x=x, y=y, z=0.0) for x, y in outline],
                    color=Color(r=0.3, g=0.6, b=1.0, a=1.0),
                )
                for outline in outlines
            ]
            text = TextPrimitive(
                pose=Pose(position=Vector3(x=label_at[0], y=label_at[1], z=0.0)),
                billboard=True,
                font_size=14.0,
                scale_invariant=True,
                color=Color(r=1.0, g=1.0, b=1.0, a=1.0),
                text=region,
            )
            entities.append(
                SceneEntity(
                    frame_id="map",
                    id=f"region/{playbook_name}/{region}",
                    lines=lines,
                    texts=[text],
                )
            )
        self._map.log(SceneUpdate(entities=entities))
        self._count("/map")

    def _regions(self) -> list[Region]:
        """(playbook, region, outlines, label position) of every region with a shape, once
        per playbook."""
        from playcall.sim.continuous import RegionMap

        if hasattr(self, "_region_cache"):
            return self._region_cache  # type: ignore[has-type,no-any-return]
        out: list[Region] = []
        seen: set[str] = set()
        for vehicle in self.fleet.vehicle_ids:
            playbook = self.fleet.playbook_of(vehicle)
            if playbook is None or playbook.name in seen:
                continue
            seen.add(playbook.name)
            try:
                regions = RegionMap.from_playbook(playbook)
            except PlaycallError:
                continue  # a playbook without polygons has no map
            for name, shape in regions.areas.items():
                polygons = list(getattr(shape, "geoms", [shape]))
                outlines = []
                for polygon in polygons:
                    if polygon.is_empty:
                        continue
                    outlines.append([(float(x), float(y)) for x, y in polygon.exterior.coords])
                    outlines += [
                        [(float(x), float(y)) for x, y in ring.coords] for ring in polygon.interiors
                    ]
                if outlines:
                    out.append((playbook.name, name, outlines, regions.interior(name)))
        self._region_cache = out
        return out

    def _publish_vehicles(self) -> None:
        from foxglove.messages import (
            Color,
            CubePrimitive,
            Pose,
            SceneEntity,
            SceneUpdate,
            TextPrimitive,
            Vector3,
        )

        entities = []
        for status in self.monitor.snapshot():
            state = status.state or {}
            sim = state.get("sim") or {}
            position = sim.get("position")
            if not isinstance(position, list) or len(position) != 2:
                continue
            x, y = float(position[0]), float(position[1])
            lost = status.alive is False
            color = Color(r=0.5, g=0.5, b=0.5, a=1.0) if lost else Color(r=1.0, g=0.6, b=0.1, a=1.0)
            label = f"{status.vehicle}: {state.get('play') or 'no play'}" + (
                " (lost)" if lost else ""
            )
            entities.append(
                SceneEntity(
                    frame_id="map",
                    id=f"vehicle/{status.vehicle}",
                    cubes=[
                        CubePrimitive(
                            pose=Pose(position=Vector3(x=x, y=y, z=0.25)),
                            size=Vector3(x=0.5, y=0.5, z=0.5),
                            color=color,
                        )
                    ],
                    texts=[
                        TextPrimitive(
                            pose=Pose(position=Vector3(x=x, y=y, z=0.8)),
                            billboard=True,
                            font_size=12.0,
                            scale_invariant=True,
                            color=Color(r=1.0, g=1.0, b=1.0, a=1.0),
                            text=label,
                        )
                    ],
                )
            )
        self._vehicles.log(SceneUpdate(entities=entities))
        self._count("/vehicles")

    def _publish_alerts(self) -> None:
        from foxglove.messages import Log, LogLevel

        with self._lock:
            fresh = self.live.alerts(self._alerts_sent)
            if not fresh:
                return
            self._alerts_sent = int(fresh[-1]["id"]) + 1
        for alert in fresh:
            level = getattr(LogLevel, LEVELS.get(str(alert["level"]), "Info"))
            self._alerts.log(
                Log(
                    level=level,
                    message=str(alert["message"]),
                    name=str(alert.get("vehicle") or self.fleet.name),
                    file=str(alert["kind"]),
                )
            )
            self._count("/alerts")


__all__ = ["DEFAULT_PORT", "HOST", "FoxglovePortInUse", "FoxgloveView"]
