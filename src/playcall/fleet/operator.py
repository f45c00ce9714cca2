"""The operator's side: play calls, sensor injections, and the live picture of the fleet.

:class:`Operator` signs and sends play calls (to a vehicle or a team) and sensor
injections, each in the name of an operator and under its key; a call can be sent again
unchanged (same call ID and nonce: vehicles apply it once). :class:`FleetMonitor`
follows the fleet: every vehicle's latest authenticated state (duplicates and reordered
states dropped by (boot, seq)), its liveliness (a vehicle whose token disappears is
*lost* at once), and optionally records the vehicles' log feed and its own events into a
mission log (rejected messages at a bounded rate, :mod:`playcall.fleet.rejections`).
:func:`render_table` draws the status table that ``playcall status`` prints.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from playcall.fleet.bus import Bus, Handle
from playcall.fleet.messages import (
    DEFAULT_OPERATOR,
    MAX_LOG_MESSAGE_BYTES,
    Call,
    Keys,
    Rejected,
    SensorUpdate,
    decode,
    encode,
    new_id,
    new_nonce,
    parse_state,
    verify,
)
from playcall.fleet.missionlog import MissionLog, MissionLogError, Record
from playcall.fleet.model import Fleet, FleetError
from playcall.fleet.rejections import RejectionLog
from playcall.sim.continuous import ENERGY, Roles, energy_sensor


@dataclass(frozen=True, slots=True)
class VehicleStatus:
    vehicle: str
    alive: bool | None = None  # None: never seen
    boot: str | None = None
    seq: int = -1
    state: dict[str, Any] | None = None
    updated: float | None = None  # monotonic time of the last state
    lost_at: float | None = None  # monotonic time the token disappeared
    found_at: float | None = None
    states: int = 0
    boots: int = 0
    # the play of the last state of the previous boot (what a restarted vehicle ran)
    previous_play: str | None = None

    @property
    def region(self) -> str | None:
        return None if self.state is None else self.state.get("region")

    @property
    def behaviors(self) -> tuple[str, ...]:
        return () if self.state is None else tuple(self.state.get("behaviors", ()))

    @property
    def play(self) -> str | None:
        return None if self.state is None else self.state.get("play")


class Operator:
    """Sends authenticated calls and sensor injections on a bus, in the name of
    ``name`` (signed with ``key``, that operator's key) or, per message, of another
    operator of ``credentials`` (name → key; a console signs each signed-in operator's
    calls with that operator's key)."""

    def __init__(
        self,
        fleet: Fleet,
        bus: Bus,
        *,
        key: bytes,
        sender: str | None = None,
        log: MissionLog | None = None,
        clock: Callable[[], float] = time.time,
        name: str = DEFAULT_OPERATOR,
        credentials: Mapping[str, bytes] | None = None,
    ) -> None:
        self.fleet = fleet
        self.bus = bus
        self.key = key
        self.name = name
        self.credentials: dict[str, bytes] = {**(credentials or {}), name: key}
        self.keys = Keys(fleet.name)
        self.sender = sender or new_id("operator-")
        self.boot = self.sender
        self.source = f"operator:{self.sender}"
        self.log = log
        self.clock = clock
        self._seq = 0
        self._lock = threading.Lock()

    def _next_seq(self) -> int:
        with self._lock:
            seq = self._seq
            self._seq += 1
        return seq

    @classmethod
    def of_fleet(
        cls,
        fleet: Fleet,
        bus: Bus,
        *,
        fleet_key: bytes | None = None,
        name: str | None = None,
        sender: str | None = None,
        log: MissionLog | None = None,
    ) -> Operator:
        """Operator ``name`` of ``fleet`` (default: its first listed operator, else
        "operator") with its key from the fleet file (without ``operators:`` the fleet
        key: ``fleet_key`` if given, else read from the file's key source)."""
        chosen = name or fleet.default_operator
        key = fleet.operator_key(chosen, fleet_key)
        return cls(fleet, bus, key=key, name=chosen, sender=sender, log=log)

    def key_of_operator(self, name: str | None) -> bytes:
        """The key that signs ``name``'s messages (None: this operator's)."""
        key = self.credentials.get(name or self.name)
        if key is None:
            raise FleetError(
                f"no key for operator {name!r} here; the operators known are "
                f"{', '.join(self.credentials)}"
            )
        return key

    def make_call(
        self,
        play: str | None,
        *,
        vehicle: str | None = None,
        team: str | None = None,
        operator: str | None = None,
    ) -> Call:
        """A new call in the name of ``operator`` (None: this operator's name)."""
        if (vehicle is None) == (team is None):
            raise ValueError("call a vehicle or a team")
        if vehicle is not None:
            self.fleet.vehicle(vehicle)
        if team is not None:
            self.fleet.team(team)
        name = operator or self.name
        self.key_of_operator(name)
        return Call(
            fleet=self.fleet.name,
            call_id=new_id("call-"),
            sender=self.sender,
            seq=self._next_seq(),
            ts_ms=int(self.clock() * 1000),
            nonce=new_nonce(),
            play=play,
            vehicle=vehicle,
            team=team,
            operator=name,
        )

    def key_of(self, call: Call) -> str:
        if call.vehicle is not None:
            return self.keys.call(call.vehicle)
        return self.keys.team_call(call.team or "")

    def send(self, call: Call) -> None:
        """Publish ``call``, signed with its operator's key (again: vehicles apply a call
        ID once)."""
        key = self.key_of_operator(call.operator)
        self.bus.publish(self.key_of(call), encode(call.signed(key)))
        if self.log is not None:
            self.log.write(self.source, self.boot, "call-sent", call.body(), vehicle=call.vehicle)

    def call(
        self, play: str | None, *, vehicle: str | None = None, team: str | None = None
    ) -> Call:
        call = self.make_call(play, vehicle=vehicle, team=team)
        self.send(call)
        return call

    def members(self, call: Call) -> tuple[str, ...]:
        return (call.vehicle,) if call.vehicle is not None else self.fleet.team(call.team or "")

    def inject(
        self,
        vehicle: str,
        values: dict[str, bool | None],
        *,
        region: str | None = None,
        operator: str | None = None,
    ) -> SensorUpdate:
        """Send sensor readings (a fault injection for a simulated vehicle) in the name
        of ``operator`` (None: this operator's name), signed with its key."""
        self.fleet.vehicle(vehicle)
        name = operator or self.name
        key = self.key_of_operator(name)
        update = SensorUpdate(
            fleet=self.fleet.name,
            vehicle=vehicle,
            sender=self.sender,
            seq=self._next_seq(),
            ts_ms=int(self.clock() * 1000),
            nonce=new_nonce(),
            values=tuple(sorted(values.items())),
            region=region,
            operator=name,
        )
        self.bus.publish(self.keys.sensors(vehicle), encode(update.signed(key)))
        return update


class FleetMonitor:
    """The operator's live picture of the fleet (see the module docstring)."""

    def __init__(
        self,
        fleet: Fleet,
        bus: Bus,
        *,
        key: bytes,
        log: MissionLog | None = None,
        record_feed: bool = False,
        source: str | None = None,
        clock: Callable[[], float] = time.time,
    ) -> None:
        self.fleet = fleet
        self.bus = bus
        self.key = key
        self.keys = Keys(fleet.name)
        self.log = log
        self.record_feed = record_feed
        self.clock = clock
        self.source = source or f"operator:{new_id('monitor-')}"
        self.boot = new_id("boot-")
        self._status: dict[str, VehicleStatus] = {v: VehicleStatus(v) for v in fleet.vehicle_ids}
        self._cond = threading.Condition()
        self._handles: list[Handle] = []
        self.rejected: dict[str, int] = {}
        self.tasks: list[dict[str, Any]] = []
        self.events: list[tuple[float, str, str]] = []  # (monotonic, vehicle, event)
        self._listeners: list[Callable[[VehicleStatus], None]] = []
        self.rejections = RejectionLog(lambda data: self._write("rejected", data))

    def start(self) -> FleetMonitor:
        self._handles.append(self.bus.subscribe(self.keys.all_states, self._on_state))
        self._handles.append(self.bus.subscribe(self.keys.all_tasks, self._on_task))
        if self.record_feed and self.log is not None:
            self._handles.append(self.bus.subscribe(self.keys.log, self._on_log))
        self._handles.append(self.bus.watch_tokens(self.keys.all_alive, self._on_alive))
        return self

    def close(self) -> None:
        for handle in reversed(self._handles):
            handle.close()
        self._handles.clear()
        self.rejections.flush()

    def on_change(self, listener: Callable[[VehicleStatus], None]) -> None:
        self._listeners.append(listener)

    # --- queries ------------------------------------------------------------------

    def refresh(self, timeout: float = 1.0) -> int:
        """Ask every vehicle for its current state (the queryables); how many answered."""
        answers = self.bus.query(self.keys.all_states, timeout=timeout)
        for key, payload in answers:
            self._on_state(key, payload)
        return len(answers)

    def status(self, vehicle: str) -> VehicleStatus:
        with self._cond:
            return self._status[vehicle]

    def snapshot(self) -> list[VehicleStatus]:
        with self._cond:
            return [self._status[v] for v in self.fleet.vehicle_ids]

    def wait_until(self, predicate: Callable[[FleetMonitor], bool], timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        with self._cond:
            while not predicate(self):
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return False
                self._cond.wait(min(remaining, 0.05))
            return True

    def wait_for(
        self, vehicle: str, predicate: Callable[[VehicleStatus], bool], timeout: float
    ) -> bool:
        return self.wait_until(lambda m: predicate(m._status[vehicle]), timeout)

    def acknowledged(self, call: Call, vehicles: Iterable[str]) -> dict[str, bool]:
        with self._cond:
            return {
                v: (self._status[v].state or {}).get("last_call") == call.call_id for v in vehicles
            }

    # --- callbacks ----------------------------------------------------------------

    def reject(self, reason: str, key: str, detail: str = "", channel: str = "state") -> None:
        """Count a rejected message (``reason``, a stable word) and log it, aggregated,
        as the monitor's own rejections are (channel: what kind of message it was)."""
        with self._cond:
            self.rejected[reason] = self.rejected.get(reason, 0) + 1
        # the sender: the vehicle the key names (any chunk matches */state)
        sender = (self.keys.vehicle_of(key) or key)[:128]
        self.rejections.add(sender, reason, {"channel": channel, "key": key, "detail": detail})

    def _on_state(self, key: str, payload: bytes) -> None:
        self.rejections.flush_due()
        try:
            data = decode(payload)
            verify(self.key, data)
            state = parse_state(data)
        except Rejected as rejected:
            self.reject(rejected.reason, key, rejected.detail)
            return
        vehicle = self.keys.vehicle_of(key)
        if vehicle is None or vehicle != state["vehicle"] or vehicle not in self._status:
            self.reject("wrong-target", key, f"state of {state['vehicle']} on {key}")
            return
        if state.get("fleet") != self.fleet.name:
            self.reject("wrong-fleet", key)
            return
        changed: VehicleStatus | None = None
        with self._cond:
            current = self._status[vehicle]
            boot, seq = str(state["boot"]), int(state["seq"])
            if current.boot == boot and seq <= current.seq:
                return  # a duplicate, or older than what we have
            new_boot = current.boot != boot
            previous_play = current.previous_play
            if new_boot:
                previous_play = current.play
            changed = replace(
                current,
                previous_play=previous_play,
                boot=boot,
                seq=seq,
                state=state,
                updated=time.monotonic(),
                states=current.states + 1,
                boots=current.boots + (1 if new_boot else 0),
                alive=True if current.alive is None else current.alive,
            )
            self._status[vehicle] = changed
            self._cond.notify_all()
        for listener in self._listeners:
            listener(changed)

    def _on_task(self, key: str, payload: bytes) -> None:
        try:
            data = decode(payload)
            verify(self.key, data)
        except Rejected as rejected:
            self.reject(rejected.reason, key, rejected.detail, "tasks")
            return
        with self._cond:
            self.tasks.append(data)
            if len(self.tasks) > 10_000:
                del self.tasks[: len(self.tasks) - 10_000]

    def _on_alive(self, key: str, alive: bool) -> None:
        vehicle = self.keys.vehicle_of(key)
        if vehicle is None or vehicle not in self._status:
            return
        now = time.monotonic()
        with self._cond:
            current = self._status[vehicle]
            if alive:
                changed = replace(current, alive=True, found_at=now)
            else:
                changed = replace(current, alive=False, lost_at=now)
            self._status[vehicle] = changed
            self.events.append((now, vehicle, "found" if alive else "lost"))
            self._cond.notify_all()
        self._write(
            "vehicle-found" if alive else "vehicle-lost",
            {"vehicle": vehicle, "key": key},
            vehicle=vehicle,
        )
        for listener in self._listeners:
            listener(changed)

    def _on_log(self, key: str, payload: bytes) -> None:
        if self.log is None:
            return
        try:
            data = decode(payload, limit=MAX_LOG_MESSAGE_BYTES)
            verify(self.key, data)
            record = Record.from_json(data["record"])
        except Rejected as rejected:
            self.reject(rejected.reason, key, rejected.detail, "log")
            return
        except (MissionLogError, KeyError, TypeError) as error:
            self.reject("malformed", key, str(error), "log")
            return
        controller = data.get("controller")
        if isinstance(controller, str) and controller:
            self.log.add_controller_json(controller)
        self.log.insert(record)

    def _write(self, kind: str, data: dict[str, Any], *, vehicle: str | None = None) -> None:
        if self.log is not None:
            self.log.write(self.source, self.boot, kind, data, vehicle=vehicle)


# --- the status table -------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Column:
    title: str
    width: int
    value: Callable[[VehicleStatus], str] = field(repr=False)


def _alive(status: VehicleStatus) -> str:
    if status.alive is None:
        return "unseen"
    return "up" if status.alive else "LOST"


def _sensors(status: VehicleStatus) -> str:
    if status.state is None:
        return "-"
    sensors = status.state.get("sensors", {})
    shown = [n for n, v in sorted(sensors.items()) if v]
    return ",".join(shown) or "-"


def _where(status: VehicleStatus, roles: Roles | None = None) -> str:
    """Where the vehicle is: its region (when it is not yet in the controller's goal
    region), position and tank when simulated. The tank goes by the name of the
    vehicle's sensor of the fuel role (``roles``: Fuel, Battery ...), else "energy"."""
    state = status.state or {}
    physical = state.get("physical_region")
    text = f"in {physical} " if physical and physical != state.get("region") else ""
    sim = state.get("sim")
    if sim:
        x, y = sim.get("position", [0, 0])
        tank = energy_sensor(state.get("sensors") or {}, roles) or ENERGY
        text += f"({x:.1f},{y:.1f}) {tank} {sim.get('fuel', 0):.0f}"
    return text.strip() or "-"


COLUMNS: tuple[Column, ...] = (
    Column("vehicle", 10, lambda s: s.vehicle),
    Column("link", 6, _alive),
    Column("play", 22, lambda s: s.play or "-"),
    Column("region", 8, lambda s: s.region or "-"),
    Column("behaviors", 22, lambda s: ",".join(s.behaviors) or "-"),
    Column("sensors on", 22, _sensors),
    Column("step", 5, lambda s: "-" if s.state is None else str(s.state.get("step", "-"))),
    Column("where", 30, _where),
)


def render_table(
    statuses: Sequence[VehicleStatus], *, title: str = "", roles: Roles | None = None
) -> str:
    """The status table; ``roles`` (the fleet's ``world.roles``) names the tank."""
    lines = [title] if title else []
    lines.append("  ".join(c.title.ljust(c.width) for c in COLUMNS).rstrip())
    for status in statuses:
        cells = []
        for column in COLUMNS:
            text = _where(status, roles) if column.value is _where else column.value(status)
            if (status.state or {}).get("fallback") and column.title == "play":
                text += " [FALLBACK]"
            cells.append(text.ljust(column.width))
        lines.append("  ".join(cells).rstrip())
    return "\n".join(lines) + "\n"


def status_json(statuses: Sequence[VehicleStatus]) -> list[dict[str, Any]]:
    return [
        {
            "vehicle": s.vehicle,
            "alive": s.alive,
            "boot": s.boot,
            "state": s.state,
        }
        for s in statuses
    ]


__all__ = ["FleetMonitor", "Operator", "VehicleStatus", "render_table", "status_json"]
