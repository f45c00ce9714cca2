"""The console's live picture: each vehicle's status, trail and timeline, the alerts,
and the activity (calls and injections with who made them).

:class:`LiveState` listens to a :class:`~playcall.fleet.operator.FleetMonitor`
(its callbacks run on bus threads: they only update this state under a lock and wake
the WebSocket senders). Everything is bounded: the last :data:`MAX_SAMPLES` timeline
samples and :data:`MAX_TRAIL` trail points per vehicle, the last :data:`MAX_ALERTS`
alerts and :data:`MAX_ACTIVITY` activity entries. Items are numbered from 0 per list
and never renumbered, so a client asks for "everything after N".

Alerts are raised on: a health sensor that fails (and is restored), a contingency
that takes over from the play (and hands back), an assumption violation or fallback
of the controller, and a vehicle that is lost (and found again). With a team
coordinator (:meth:`LiveState.attach_team`: the coordinator itself, or its status as
heard on the bus from the operator that runs it) its picture of the team constraints
is part of the state (``team``) and its alerts (a vehicle it relies on lost, the safe
fallback, a cover lost) are alerts too.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from playcall.fleet.model import Fleet
from playcall.fleet.operator import FleetMonitor, VehicleStatus
from playcall.fleet.teamrun import TeamView
from playcall.playbook.model import Playbook
from playcall.sim.continuous import ENERGY, energy_sensor

MAX_SAMPLES = 4000
MAX_TRAIL = 400
MAX_ALERTS = 500
MAX_ACTIVITY = 500
TRAIL_STEP = 0.05  # map units between two trail points at least

FALLBACK_EVENTS = ("assumption-violation", "fallback", "unsafe-fallback")


@dataclass(frozen=True, slots=True)
class ContingencyInfo:
    label: str
    behavior: str
    region: str | None
    health_false: tuple[str, ...]
    health_true: tuple[str, ...]

    def active(self, behaviors: Iterable[str], sensors: dict[str, bool]) -> bool:
        return (
            self.behavior in set(behaviors)
            and all(sensors.get(h) is False for h in self.health_false)
            and all(sensors.get(h, True) for h in self.health_true)
        )

    def to_json(self) -> dict[str, Any]:
        return {
            "label": self.label,
            "behavior": self.behavior,
            "region": self.region,
            "health_false": list(self.health_false),
            "health_true": list(self.health_true),
        }


@dataclass(frozen=True, slots=True)
class VehicleKit:
    """What a vehicle has: its playbook's plays, sensors, behaviors, regions."""

    vehicle: str
    playbook: str | None
    source: str | None
    plays: tuple[str, ...]
    mission_sensors: tuple[str, ...]
    health_sensors: tuple[str, ...]
    behaviors: tuple[str, ...]
    regions: tuple[str, ...]
    contingencies: tuple[ContingencyInfo, ...] = ()
    teams: tuple[str, ...] = ()
    start: tuple[float, float] | None = None
    energy: str = ENERGY  # what the tank is called: its sensor (Fuel, Battery) or "energy"

    @property
    def sensors(self) -> tuple[str, ...]:
        return self.mission_sensors + self.health_sensors

    def to_json(self) -> dict[str, Any]:
        return {
            "vehicle": self.vehicle,
            "playbook": self.playbook,
            "source": self.source,
            "plays": list(self.plays),
            "mission_sensors": list(self.mission_sensors),
            "health_sensors": list(self.health_sensors),
            "behaviors": list(self.behaviors),
            "regions": list(self.regions),
            "contingencies": [c.to_json() for c in self.contingencies],
            "teams": list(self.teams),
            "start": list(self.start) if self.start else None,
            "energy": self.energy,
        }


def kit_from_playbook(fleet: Fleet, vehicle: str, playbook: Playbook) -> VehicleKit:
    return VehicleKit(
        vehicle=vehicle,
        playbook=playbook.name,
        source=playbook.source,
        plays=playbook.commands,
        mission_sensors=tuple(s.name for s in playbook.mission_sensors),
        health_sensors=tuple(s.name for s in playbook.health_sensors),
        behaviors=playbook.behavior_names,
        regions=playbook.region_names,
        contingencies=tuple(
            ContingencyInfo(c.label, c.behavior, c.region, c.health_false, c.health_true)
            for c in playbook.contingencies
        ),
        teams=fleet.teams_of(vehicle),
        start=fleet.vehicle(vehicle).start,
        energy=energy_sensor(playbook.sensor_names, fleet.world.roles) or ENERGY,
    )


def kit_from_controller(fleet: Fleet, vehicle: str, path: Path) -> VehicleKit:
    from playcall.controller.jsonio import load_controller

    spec = load_controller(path).spec

    def named(role: str) -> tuple[str, ...]:
        out: list[str] = []
        for var in spec.variables:
            if var.role != role:
                continue
            if var.kind != "enum":
                out.append(var.name)
            elif role == "behavior":
                out.extend(var.values[1:])  # the first value is the idle behavior
            else:
                out.extend(var.values)
        return tuple(out)

    return VehicleKit(
        vehicle=vehicle,
        playbook=spec.name,
        source=str(path),
        plays=named("command"),
        mission_sensors=named("mission"),
        health_sensors=named("health"),
        behaviors=named("behavior"),
        regions=named("region"),
        teams=fleet.teams_of(vehicle),
        start=fleet.vehicle(vehicle).start,
        energy=energy_sensor(named("mission") + named("health"), fleet.world.roles) or ENERGY,
    )


def fleet_kits(fleet: Fleet) -> dict[str, VehicleKit]:
    out: dict[str, VehicleKit] = {}
    for spec in fleet.vehicles:
        playbook = fleet.playbook_of(spec.id)
        if playbook is not None:
            out[spec.id] = kit_from_playbook(fleet, spec.id, playbook)
        elif spec.controller is not None:
            out[spec.id] = kit_from_controller(fleet, spec.id, spec.controller)
        else:  # pragma: no cover - the loader requires one of the two
            out[spec.id] = VehicleKit(spec.id, None, None, (), (), (), (), ())
    return out


def link_of(status: VehicleStatus) -> str:
    if status.alive is None:
        return "unseen"
    return "up" if status.alive else "lost"


@dataclass(slots=True)
class _Vehicle:
    kit: VehicleKit
    status: VehicleStatus
    version: int = 0
    samples: deque[dict[str, Any]] = field(default_factory=lambda: deque(maxlen=MAX_SAMPLES))
    sample_count: int = 0
    trail: deque[dict[str, Any]] = field(default_factory=lambda: deque(maxlen=MAX_TRAIL))
    trail_count: int = 0
    last_key: tuple[Any, ...] | None = None
    sensors: dict[str, bool] = field(default_factory=dict)
    contingency: str | None = None
    fallback: bool = False
    violations: set[tuple[str, int]] = field(default_factory=set)
    link: str = "unseen"


def _tail(items: deque[dict[str, Any]], count: int, after: int) -> list[dict[str, Any]]:
    """The items numbered ``after`` and later (``count`` items were ever appended)."""
    first = count - len(items)
    start = max(after, first)
    return [items[i - first] for i in range(start, count)]


class LiveState:
    """See the module docstring."""

    def __init__(
        self,
        fleet: Fleet,
        kits: dict[str, VehicleKit],
        *,
        mission_time: Callable[[], float],
        fuel_capacity: float | None = None,
    ) -> None:
        self.fleet = fleet
        self.kits = kits
        self.mission_time = mission_time
        self.fuel_capacity = fuel_capacity or fleet.world.fuel_capacity
        self._lock = threading.Lock()
        self._vehicles = {v: _Vehicle(kits[v], VehicleStatus(v)) for v in fleet.vehicle_ids}
        self._alerts: deque[dict[str, Any]] = deque(maxlen=MAX_ALERTS)
        self._alert_count = 0
        self._activity: deque[dict[str, Any]] = deque(maxlen=MAX_ACTIVITY)
        self._activity_count = 0
        self.version = 0
        self._listeners: list[Callable[[], None]] = []
        self._monitor: FleetMonitor | None = None
        self._team: TeamView | None = None
        self.team_version = 0

    # --- wiring -------------------------------------------------------------------

    def attach(self, monitor: FleetMonitor) -> LiveState:
        self._monitor = monitor
        monitor.on_change(self.update)
        for status in monitor.snapshot():
            if status.alive is not None or status.state is not None:
                self.update(status)
        return self

    def attach_team(self, team: TeamView) -> LiveState:
        """Show the team coordinator's constraints and raise its alerts (a local
        :class:`~playcall.fleet.teamrun.TeamRuntime` or a remote one's
        :class:`~playcall.fleet.teamfeed.TeamStatusFeed`)."""
        self._team = team
        team.on_change(self._team_changed)
        for alert in team.alerts:
            self._team_changed(alert)
        return self

    def _team_changed(self, alert: dict[str, Any] | None) -> None:
        # called on the coordinator's thread, holding its lock: take only ours here
        # (readers ask the coordinator for its status before they take ours)
        with self._lock:
            if alert is not None:
                self._alert(
                    self.mission_time(),
                    alert.get("vehicle"),
                    str(alert["kind"]),
                    str(alert["level"]),
                    str(alert["message"]),
                )
            self.team_version += 1
            self.version += 1
        self._notify()

    def team(self) -> dict[str, Any] | None:
        """The team coordinator's status (None without team constraints)."""
        return self._team.status() if self._team is not None else None

    def on_change(self, listener: Callable[[], None]) -> None:
        self._listeners.append(listener)

    def remove_listener(self, listener: Callable[[], None]) -> None:
        if listener in self._listeners:
            self._listeners.remove(listener)

    def _notify(self) -> None:
        for listener in list(self._listeners):
            listener()

    # --- updates (bus threads) ------------------------------------------------------

    def update(self, status: VehicleStatus) -> None:
        """A vehicle's status changed (a :class:`FleetMonitor` listener).

        Listeners run on the bus threads and may be called out of order (a liveliness
        change computed before a state and delivered after it): the attached monitor's
        current status of the vehicle is used, not the one passed."""
        vehicle = status.vehicle
        if vehicle not in self._vehicles:
            return
        now = self.mission_time()
        with self._lock:
            if self._monitor is not None:
                status = self._monitor.status(vehicle)
            entry = self._vehicles[vehicle]
            previous = entry.status
            entry.status = status
            link = link_of(status)
            if link != entry.link:
                self._link_changed(entry, entry.link, link, now)
                entry.link = link
            state = status.state
            if state is not None and state is not previous.state:
                self._state_changed(entry, state, now)
            entry.version += 1
            self.version += 1
        self._notify()

    def _link_changed(self, entry: _Vehicle, old: str, new: str, now: float) -> None:
        vehicle = entry.kit.vehicle
        if new == "lost":
            self._alert(now, vehicle, "lost", "danger", f"{vehicle} lost: its link is down")
        elif new == "up" and old == "lost":
            self._alert(now, vehicle, "found", "info", f"{vehicle} is back on the link")

    def _state_changed(self, entry: _Vehicle, state: dict[str, Any], now: float) -> None:
        kit = entry.kit
        vehicle = kit.vehicle
        sensors = {str(k): bool(v) for k, v in dict(state.get("sensors") or {}).items()}
        behaviors = tuple(str(b) for b in state.get("behaviors") or ())
        play = state.get("play")
        for name in kit.health_sensors:
            before = entry.sensors.get(name)
            now_value = sensors.get(name)
            if now_value is False and before is not False:
                self._alert(
                    now,
                    vehicle,
                    "health-failed",
                    "danger",
                    f"{vehicle}: health sensor {name} failed",
                )
            elif now_value is True and before is False:
                self._alert(
                    now, vehicle, "health-restored", "info", f"{vehicle}: {name} is restored"
                )
        active = next((c for c in kit.contingencies if c.active(behaviors, sensors)), None)
        label = active.label if active is not None else None
        if label != entry.contingency:
            if active is not None:
                where = f" in {active.region}" if active.region else ""
                failed = ", ".join(active.health_false)
                instead = f" instead of {play}" if play else ""
                self._alert(
                    now,
                    vehicle,
                    "contingency",
                    "warning",
                    f"{vehicle}: contingency {active.label} takes over{instead}: "
                    f"{active.behavior}{where} ({failed} failed)",
                )
            elif entry.contingency is not None:
                back = f"; back to {play}" if play else ""
                self._alert(
                    now,
                    vehicle,
                    "contingency-over",
                    "info",
                    f"{vehicle}: contingency {entry.contingency} is over{back}",
                )
            entry.contingency = label
        events = [str(e) for e in state.get("events") or ()]
        step = int(state.get("step") or 0)
        boot = str(state.get("boot"))
        if "assumption-violation" in events and (boot, step) not in entry.violations:
            entry.violations.add((boot, step))
            self._alert(
                now,
                vehicle,
                "assumption",
                "danger",
                f"{vehicle}: an environment assumption was violated at step {step}; "
                "the controller no longer guarantees the play",
            )
        fallback = bool(state.get("fallback"))
        if fallback and not entry.fallback:
            self._alert(
                now,
                vehicle,
                "fallback",
                "danger",
                f"{vehicle}: the controller runs in fallback (no state of the strategy)",
            )
        elif entry.fallback and not fallback:
            self._alert(now, vehicle, "resynchronized", "info", f"{vehicle}: back on the strategy")
        entry.fallback = fallback
        entry.sensors = sensors
        region = state.get("physical_region") or state.get("region")
        key = (
            play,
            tuple(sorted(sensors.items())),
            behaviors,
            region,
            state.get("region"),
            fallback,
        )
        if key != entry.last_key:
            entry.last_key = key
            entry.samples.append(
                {
                    "n": entry.sample_count,
                    "t": round(now, 3),
                    "play": play,
                    "sensors": sensors,
                    "behaviors": list(behaviors),
                    "region": region,
                    "goal": state.get("region"),
                    "fsa_state": state.get("fsa_state"),
                    "fallback": fallback,
                }
            )
            entry.sample_count += 1
        sim = state.get("sim")
        if isinstance(sim, dict) and isinstance(sim.get("position"), list | tuple):
            x, y = (float(c) for c in sim["position"][:2])
            last = entry.trail[-1] if entry.trail else None
            if last is None or abs(last["x"] - x) + abs(last["y"] - y) >= TRAIL_STEP:
                entry.trail.append({"n": entry.trail_count, "t": round(now, 3), "x": x, "y": y})
                entry.trail_count += 1

    def _alert(self, now: float, vehicle: str | None, kind: str, level: str, message: str) -> None:
        self._alerts.append(
            {
                "id": self._alert_count,
                "t": round(now, 3),
                "ts_ms": int(time.time() * 1000),
                "vehicle": vehicle,
                "kind": kind,
                "level": level,
                "message": message,
            }
        )
        self._alert_count += 1

    def add_activity(self, entry: dict[str, Any]) -> dict[str, Any]:
        """Record a call or an injection made through the console."""
        with self._lock:
            item = {
                "id": self._activity_count,
                "t": round(self.mission_time(), 3),
                "ts_ms": int(time.time() * 1000),
                **entry,
            }
            self._activity.append(item)
            self._activity_count += 1
            self.version += 1
        self._notify()
        return item

    # --- reading ------------------------------------------------------------------

    def _vehicle_json(self, entry: _Vehicle) -> dict[str, Any]:
        status = entry.status
        state = status.state or {}
        sim = state.get("sim") if isinstance(state.get("sim"), dict) else None
        sensors = entry.sensors
        fuel = None
        if sim is not None and sim.get("fuel") is not None and self.fuel_capacity > 0:
            fuel = max(0.0, min(1.0, float(sim["fuel"]) / self.fuel_capacity))
        return {
            "vehicle": status.vehicle,
            "version": entry.version,
            "link": entry.link,
            "boot": status.boot,
            "boots": status.boots,
            "seen": status.state is not None,
            "play": state.get("play"),
            "goal": state.get("region"),
            "region": state.get("physical_region") or state.get("region"),
            "behaviors": list(state.get("behaviors") or ()),
            "sensors": sensors,
            "failed": [h for h in entry.kit.health_sensors if sensors.get(h) is False],
            "contingency": entry.contingency,
            "fallback": entry.fallback,
            "fsa_state": state.get("fsa_state"),
            "step": state.get("step"),
            "events": list(state.get("events") or ()),
            "last_call": state.get("last_call"),
            "simulated": sim is not None,
            "position": sim.get("position") if sim is not None else None,
            "fuel": fuel,
            "storage": sim.get("storage") if sim is not None else None,
            "sim_time": sim.get("time") if sim is not None else None,
        }

    def vehicle(self, vehicle: str) -> dict[str, Any]:
        with self._lock:
            return self._vehicle_json(self._vehicles[vehicle])

    def timeline(self, vehicle: str, after: int = 0) -> list[dict[str, Any]]:
        with self._lock:
            entry = self._vehicles[vehicle]
            return _tail(entry.samples, entry.sample_count, after)

    def trail(self, vehicle: str, after: int = 0) -> list[dict[str, Any]]:
        with self._lock:
            entry = self._vehicles[vehicle]
            return _tail(entry.trail, entry.trail_count, after)

    def alerts(self, after: int = 0) -> list[dict[str, Any]]:
        with self._lock:
            return _tail(self._alerts, self._alert_count, after)

    def activity(self, after: int = 0) -> list[dict[str, Any]]:
        with self._lock:
            return _tail(self._activity, self._activity_count, after)

    def _snapshot(self, team: dict[str, Any] | None = None) -> dict[str, Any]:
        vehicles = self._vehicles
        return {
            "team": team,
            "version": self.version,
            "time": round(self.mission_time(), 3),
            "vehicles": [self._vehicle_json(e) for e in vehicles.values()],
            "timelines": {v: _tail(e.samples, e.sample_count, 0) for v, e in vehicles.items()},
            "trails": {v: _tail(e.trail, e.trail_count, 0) for v, e in vehicles.items()},
            "alerts": _tail(self._alerts, self._alert_count, 0),
            "activity": _tail(self._activity, self._activity_count, 0),
        }

    def _cursor(self, team: dict[str, Any] | None) -> Cursor:
        return Cursor(
            versions={v: e.version for v, e in self._vehicles.items()},
            samples={v: e.sample_count for v, e in self._vehicles.items()},
            trails={v: e.trail_count for v, e in self._vehicles.items()},
            alerts=self._alert_count,
            activity=self._activity_count,
            team=team,
        )

    def snapshot(self) -> dict[str, Any]:
        """Everything, for a new client."""
        team = self.team()
        with self._lock:
            return self._snapshot(team)

    def snapshot_and_cursor(self) -> tuple[dict[str, Any], Cursor]:
        """A snapshot and the cursor just after it (for :meth:`changes`)."""
        team = self.team()
        with self._lock:
            return self._snapshot(team), self._cursor(team)

    def changes(self, cursor: Cursor) -> list[dict[str, Any]]:
        """The WebSocket messages that bring a client at ``cursor`` up to date (and
        advance the cursor)."""
        out: list[dict[str, Any]] = []
        team = self.team()
        with self._lock:
            # by content: who holds a region changes with the vehicles' states, and a
            # remote coordinator's status goes stale with time, not only on its changes
            if team is not None and team != cursor.team:
                cursor.team = team
                out.append({"type": "team", "team": team})
            for vid, entry in self._vehicles.items():
                if entry.version == cursor.versions.get(vid):
                    continue
                cursor.versions[vid] = entry.version
                samples = _tail(entry.samples, entry.sample_count, cursor.samples.get(vid, 0))
                trail = _tail(entry.trail, entry.trail_count, cursor.trails.get(vid, 0))
                cursor.samples[vid] = entry.sample_count
                cursor.trails[vid] = entry.trail_count
                out.append(
                    {
                        "type": "vehicle",
                        "vehicle": self._vehicle_json(entry),
                        "samples": samples,
                        "trail": trail,
                    }
                )
            for alert in _tail(self._alerts, self._alert_count, cursor.alerts):
                out.append({"type": "alert", "alert": alert})
            cursor.alerts = self._alert_count
            for item in _tail(self._activity, self._activity_count, cursor.activity):
                out.append({"type": "activity", "activity": item})
            cursor.activity = self._activity_count
        return out


@dataclass(slots=True)
class Cursor:
    versions: dict[str, int]
    samples: dict[str, int]
    trails: dict[str, int]
    alerts: int
    activity: int
    team: dict[str, Any] | None = None  # the team status last sent


__all__ = [
    "ContingencyInfo",
    "Cursor",
    "LiveState",
    "VehicleKit",
    "fleet_kits",
    "kit_from_controller",
    "kit_from_playbook",
    "link_of",
]
