"""Behaviors as CMASI tasks (docs/cmasi.md).

Each behavior of a playbook names a CMASI task type (``AreaSearchTask``,
``LineSearchTask``, ``PointSearchTask``, ``LoiterTask``, ``MustFlyTask`` ...). Performed
in a region, it becomes a task message: a JSON-ready ``dict`` with CMASI's field names,
its geometry made from the region's polygon and its optional fields from the behavior's
``parameters``. A :class:`TaskEmitter` follows the executor's successive outputs (the
active behaviors and the region) and emits

* ``{"type": "start", "TaskID": ..., "task": {...}}`` when a behavior turns on (or stays
  on in a new region: its task there is another task), and
* ``{"type": "cancel", "TaskID": ..., "CancelTask": {"Vehicles": [...],
  "CanceledTasks": [...]}}`` when it turns off (or leaves the region).

Coordinates: by default a polygon point ``(x, y)`` is ``(Longitude, Latitude)`` in
degrees. With ``GeoFrame(mode="local", origin=(lat0, lon0))`` it is ``(east, north)`` in
metres from the origin, converted by a local flat-earth approximation. Task IDs are
deterministic: a 48-bit hash of (vehicle, behavior, region), the same in every run.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any, Literal

from playcall.controller.model import StateView
from playcall.errors import PlaycallError
from playcall.playbook.model import Behavior, Playbook, Region

EARTH_RADIUS = 6_378_137.0  # WGS 84 equatorial radius, metres

SEARCH_TASKS = ("AreaSearchTask", "LineSearchTask", "PointSearchTask")

# Optional fields a behavior's parameters may set, with their defaults, per task type.
_TASK_FIELDS: dict[str, object] = {
    "RevisitRate": 0.0,
    "Priority": 0,
    "Required": True,
}
_SEARCH_FIELDS: dict[str, object] = {
    "DesiredWavelengthBands": ["AllAny"],
    "DwellTime": 0,
    "GroundSampleDistance": 0.0,
}
_TYPE_FIELDS: dict[str, dict[str, object]] = {
    "AreaSearchTask": {"ViewAngleList": []},
    "LineSearchTask": {"ViewAngleList": [], "UseInertialViewAngles": False},
    "PointSearchTask": {"ViewAngleList": [], "StandoffDistance": 0.0},
    "MustFlyTask": {"UseAltitude": True},
    "LoiterTask": {},
}
_LOITER_FIELDS: dict[str, object] = {
    "LoiterType": "Circular",
    "Radius": None,  # default: the region's circumradius around its centroid
    "Axis": 0.0,
    "Length": 0.0,
    "Direction": "VehicleDefault",
    "Duration": -1,  # milliseconds; -1: until the CancelTask
    "Airspeed": 0.0,
}
DEFAULT_LOITER_RADIUS = 100.0  # metres, for a region without a polygon


class TaskError(PlaycallError):
    """A behavior or region the playbook does not declare."""


@dataclass(frozen=True, slots=True)
class GeoFrame:
    """How region coordinates become CMASI ``Location3D`` values.

    * ``lonlat`` (default): ``(x, y)`` is ``(Longitude, Latitude)`` in degrees;
    * ``local``: ``(x, y)`` is ``scale`` metres (default 1) east and north of ``origin``
      = ``(Latitude, Longitude)``, converted by an equirectangular (flat-earth)
      approximation, accurate to well under a metre over a few kilometres.

    ``altitude`` (metres, of type ``altitude_type``: ``MSL`` or ``AGL``) is used unless
    a behavior's parameters give ``Altitude``.
    """

    mode: Literal["lonlat", "local"] = "lonlat"
    origin: tuple[float, float] = (0.0, 0.0)
    altitude: float = 100.0
    altitude_type: str = "MSL"
    scale: float = 1.0

    def lat_lon(self, x: float, y: float) -> tuple[float, float]:
        if self.mode == "lonlat":
            return float(y), float(x)
        lat0, lon0 = self.origin
        east, north = x * self.scale, y * self.scale
        lat = lat0 + math.degrees(north / EARTH_RADIUS)
        lon = lon0 + math.degrees(east / (EARTH_RADIUS * math.cos(math.radians(lat0))))
        return lat, lon

    def location(self, x: float, y: float, altitude: float | None = None) -> dict[str, Any]:
        lat, lon = self.lat_lon(x, y)
        return {
            "Latitude": lat,
            "Longitude": lon,
            "Altitude": float(self.altitude if altitude is None else altitude),
            "AltitudeType": self.altitude_type,
        }

    def metres(self, a: tuple[float, float], b: tuple[float, float]) -> float:
        """Distance between two points of the frame, in metres."""
        if self.mode == "local":
            return math.dist(a, b) * self.scale
        (lat1, lon1), (lat2, lon2) = self.lat_lon(*a), self.lat_lon(*b)
        mean = math.radians((lat1 + lat2) / 2)
        dx = math.radians(lon2 - lon1) * math.cos(mean) * EARTH_RADIUS
        dy = math.radians(lat2 - lat1) * EARTH_RADIUS
        return math.hypot(dx, dy)


def task_id(vehicle: str, behavior: str, region: str | None) -> int:
    """A stable task ID for a behavior performed by a vehicle in a region: the first 48
    bits of SHA-256 of ``vehicle/behavior/region`` (positive, exact in JSON)."""
    text = f"{vehicle}/{behavior}/{region or ''}"
    value = int.from_bytes(hashlib.sha256(text.encode("utf-8")).digest()[:6], "big")
    return value or 1


def entity_id(vehicle: str, index: int) -> int:
    """The CMASI entity ID of a playbook vehicle: the vehicle itself if it is a number,
    else its trailing number (``uav-3`` → 3), else its 1-based position in the list."""
    if vehicle.isdigit():
        return int(vehicle)
    match = re.search(r"(\d+)$", vehicle)
    return int(match.group(1)) if match else index + 1


def centroid(points: tuple[tuple[float, float], ...]) -> tuple[float, float]:
    """The area centroid of a simple polygon (the mean of its vertices if it is flat)."""
    area = 0.0
    cx = cy = 0.0
    for (x1, y1), (x2, y2) in zip(points, points[1:] + points[:1], strict=True):
        cross = x1 * y2 - x2 * y1
        area += cross
        cx += (x1 + x2) * cross
        cy += (y1 + y2) * cross
    if abs(area) < 1e-12:
        n = len(points)
        return (sum(p[0] for p in points) / n, sum(p[1] for p in points) / n)
    return (cx / (3 * area), cy / (3 * area))


def _json(value: object) -> Any:
    """A behavior parameter as JSON: nested pairs (YAML mappings) become objects."""
    if isinstance(value, list):
        return [_json(v) for v in value]
    if isinstance(value, tuple):
        if value and all(
            isinstance(item, tuple) and len(item) == 2 and isinstance(item[0], str)
            for item in value
        ):
            return {k: _json(v) for k, v in value}
        return [_json(v) for v in value]
    if value is None or isinstance(value, bool | int | float | str):
        return value
    return str(value)


def _key_value(key: str, value: object) -> dict[str, str]:
    converted = _json(value)
    text = converted if isinstance(converted, str) else json.dumps(converted)
    return {"Key": key, "Value": text}


def task_message(
    playbook: Playbook,
    behavior: str,
    region: str | None,
    *,
    vehicle: str | None = None,
    frame: GeoFrame | None = None,
) -> dict[str, Any]:
    """The CMASI task for ``behavior`` performed by ``vehicle`` (default: the playbook's
    first vehicle) in ``region``: a JSON-ready dict of the behavior's task type."""
    frame = frame or GeoFrame()
    known = {b.name: b for b in playbook.behaviors}
    if behavior not in known:
        raise TaskError(f"unknown behavior '{behavior}'; behaviors are {', '.join(known)}")
    regions = {r.name: r for r in playbook.regions}
    if region is not None and region not in regions:
        raise TaskError(f"unknown region '{region}'; regions are {', '.join(regions)}")
    vehicles = playbook.vehicles
    vehicle = vehicle if vehicle is not None else (vehicles[0] if vehicles else "0")
    index = vehicles.index(vehicle) if vehicle in vehicles else len(vehicles)
    return _build(
        known[behavior],
        regions[region] if region is not None else None,
        vehicle,
        entity_id(vehicle, index),
        frame,
    )


def _build(
    behavior: Behavior, region: Region | None, vehicle: str, entity: int, frame: GeoFrame
) -> dict[str, Any]:
    params = dict(behavior.parameters)
    ident = task_id(vehicle, behavior.name, region.name if region else None)
    kind = behavior.task or "Task"
    altitude_param = params.pop("Altitude", None)
    altitude = float(altitude_param) if isinstance(altitude_param, int | float) else None
    polygon = region.polygon if region is not None and region.polygon else None

    def take(defaults: dict[str, object]) -> dict[str, Any]:
        return {k: _json(params.pop(k)) if k in params else _json(d) for k, d in defaults.items()}

    message: dict[str, Any] = {
        "TaskID": ident,
        "Label": f"{behavior.name} in {region.name}" if region else behavior.name,
        "EligibleEntities": [entity],
    }
    message.update(take(_TASK_FIELDS))
    if kind in SEARCH_TASKS:
        message.update(take(_SEARCH_FIELDS))
    message.update(take(_TYPE_FIELDS.get(kind, {})))
    points = [frame.location(x, y, altitude) for x, y in polygon] if polygon else None
    center = frame.location(*centroid(polygon), altitude) if polygon else None
    if kind == "AreaSearchTask":
        message["SearchArea"] = {"Polygon": {"BoundaryPoints": points}} if points else None
    elif kind == "LineSearchTask":
        message["PointList"] = [*points, points[0]] if points else []
    elif kind == "PointSearchTask":
        message["SearchLocation"] = center
    elif kind == "MustFlyTask":
        message["Position"] = center
    elif kind == "LoiterTask":
        action = take(_LOITER_FIELDS)
        if action["Radius"] is None:
            if polygon:
                middle = centroid(polygon)
                action["Radius"] = max(frame.metres(middle, p) for p in polygon)
            else:
                action["Radius"] = DEFAULT_LOITER_RADIUS
        action["Location"] = center
        action["AssociatedTaskList"] = [ident]
        message["DesiredAction"] = action
    extra = [_key_value("playcall.behavior", behavior.name)]
    if region is not None:
        extra.append(_key_value("playcall.region", region.name))
    extra += [_key_value(k, v) for k, v in params.items()]
    message["Parameters"] = extra
    return {
        "type": "start",
        "TaskID": ident,
        "TaskType": kind,
        "datatype": f"afrl.cmasi.{kind}" if kind in _TYPE_FIELDS else kind,
        "vehicle": vehicle,
        "behavior": behavior.name,
        "region": region.name if region else None,
        "task": message,
    }


def cancel_message(
    vehicle: str, entity: int, behavior: str, region: str | None, ident: int
) -> dict[str, Any]:
    """The cancel event: uxAS's CancelTask shape ``{"Vehicles", "CanceledTasks"}``."""
    return {
        "type": "cancel",
        "TaskID": ident,
        "datatype": "uxas.messages.task.CancelTask",
        "vehicle": vehicle,
        "behavior": behavior,
        "region": region,
        "CancelTask": {"Vehicles": [entity], "CanceledTasks": [ident]},
    }


class TaskEmitter:
    """Turns the executor's successive outputs into task start and cancel messages.

    Call :meth:`update` (or :meth:`update_view` with ``executor.view()``) after every
    step; it returns the messages for what changed since the previous call: cancels
    first, then starts, each in the playbook's behavior order. A behavior that stays on
    while the region changes is cancelled in the old region and started in the new one.
    """

    def __init__(
        self,
        playbook: Playbook,
        *,
        vehicle: str | None = None,
        frame: GeoFrame | None = None,
        entity: int | None = None,
    ) -> None:
        self.playbook = playbook
        vehicles = playbook.vehicles
        self.vehicle = vehicle if vehicle is not None else (vehicles[0] if vehicles else "0")
        index = vehicles.index(self.vehicle) if self.vehicle in vehicles else len(vehicles)
        self.entity = entity if entity is not None else entity_id(self.vehicle, index)
        self.frame = frame or GeoFrame()
        self._behaviors = {b.name: b for b in playbook.behaviors}
        self._order = {b.name: k for k, b in enumerate(playbook.behaviors)}
        self._regions = {r.name: r for r in playbook.regions}
        self._active: dict[str, tuple[str | None, int]] = {}  # behavior -> (region, TaskID)

    @property
    def active(self) -> dict[str, int]:
        """The running tasks: behavior name → TaskID."""
        return {b: ident for b, (_, ident) in self._active.items()}

    def task(self, behavior: str, region: str | None) -> dict[str, Any]:
        """The start message of ``behavior`` in ``region`` (without changing the state)."""
        if behavior not in self._behaviors:
            raise TaskError(
                f"unknown behavior '{behavior}'; behaviors are {', '.join(self._behaviors)}"
            )
        if region is not None and region not in self._regions:
            raise TaskError(f"unknown region '{region}'; regions are {', '.join(self._regions)}")
        return _build(
            self._behaviors[behavior],
            self._regions[region] if region is not None else None,
            self.vehicle,
            self.entity,
            self.frame,
        )

    def update(self, behaviors: Iterable[str], region: str | None) -> list[dict[str, Any]]:
        wanted = sorted(set(behaviors), key=lambda b: self._order.get(b, len(self._order)))
        starts = [
            self.task(b, region)
            for b in wanted
            if b not in self._active or self._active[b][0] != region
        ]
        out: list[dict[str, Any]] = []
        for name in sorted(self._active, key=lambda b: self._order[b]):
            where, ident = self._active[name]
            if name not in wanted or where != region:
                out.append(cancel_message(self.vehicle, self.entity, name, where, ident))
                del self._active[name]
        for message in starts:
            self._active[message["behavior"]] = (region, message["TaskID"])
            out.append(message)
        return out

    def update_view(self, view: StateView) -> list[dict[str, Any]]:
        """:meth:`update` with a state view (``Executor.view()``, ``Controller.view(s)``)."""
        return self.update(view.behaviors, view.region)

    def cancel_all(self) -> list[dict[str, Any]]:
        """Cancel every running task (e.g. when the vehicle unloads the controller)."""
        return self.update((), None)
