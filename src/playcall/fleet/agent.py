"""The vehicle agent: one vehicle's controller on the fleet's bus (docs/fleet.md).

An agent loads its controller (and refuses one that is not for its vehicle ID),
declares a liveliness token, subscribes to its play calls (its own and its teams') and
to its sensor inputs, and answers a query for its current state. It steps the
controller with the discrete abstraction of :mod:`playcall.sim.continuous` — with
``simulate`` its body is simulated there; without, sensor messages give its inputs and
(optionally) the region it is in. It publishes its state on every change and at a
steady rate, a task message for every behavior that starts or stops, and writes every
call, rejected message, sensor change, transition, task, fallback and connection event
to the mission log.

Every incoming message must be authenticated (HMAC-SHA256: a play call under the key of
the operator it names, one of the fleet file's ``operators:``; a sensor message under
that operator's key, or the fleet key when it names none), fresh, new (its nonce and
call ID unseen) and in order; anything else is ignored and logged with the reason
(:mod:`playcall.fleet.messages`), at a bounded rate (:mod:`playcall.fleet.rejections`).
A restarted agent starts again from the controller's initial state (and, simulated,
from the vehicle's start position).

In contracts mode (its controller is a contract controller, docs/team.md) the agent also
takes part in its token rings: it reads its predecessors' state messages and liveliness,
feeds the controller's ring inputs and publishes its tokens
(:mod:`playcall.fleet.rings`); it is never directed.

Run as a process: ``playcall vehicle --id ID --fleet FLEET [--simulate]`` (what the fleet
spawns is ``python -m playcall.cli.vehicle``, the same command).

Why one module of this size: the vehicle agent is one class whose message handlers, tick
loop and task messages share its state and locks.
"""

from __future__ import annotations

import os
import queue
import socket
import threading
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from playcall.controller.symbolic import AnyController
from playcall.fleet.bus import Bus, Handle
from playcall.fleet.directed import DirectedStepper, directed_vehicles
from playcall.fleet.messages import (
    DEFAULT_OPERATOR,
    Directive,
    Freshness,
    Keys,
    Rejected,
    claimed_sender,
    decode,
    encode,
    new_id,
    operator_of,
    parse_call,
    parse_directive,
    parse_sensors,
    parse_state,
    sign,
    verify,
)
from playcall.fleet.missionlog import MissionLog, Record, controller_json
from playcall.fleet.model import Fleet, FleetError
from playcall.fleet.rejections import RejectionLog
from playcall.fleet.rings import RingLink
from playcall.playbook.model import Playbook
from playcall.sim.continuous import (
    ContinuousVehicle,
    RegionMap,
    Stepper,
    StepRecord,
)

MAX_RAW = 512
RING_HOLD_S = 5.0
"""Contracts mode: a vehicle that holds a token with its body in the token's region
waits up to this many mission seconds before its next step in place (a new input, say
its tank full, still steps at once), so that what it came for can happen (a refuel
takes about 3 s of the ISR UAV's model). Its release stays bounded: at most
``hold_bound`` steps with the token, each at most this long (docs/team.md)."""
FALLBACK_KINDS = ("assumption-violation", "fallback", "unsafe-fallback", "resynchronized")


def check_controller(controller: AnyController, vehicle: str, source: str) -> None:
    """Refuse (:class:`FleetError`) a controller that is not for ``vehicle``
    (:func:`playcall.pipeline.check_vehicle`)."""
    from playcall.pipeline import ControllerMismatch, check_vehicle

    try:
        check_vehicle(controller, vehicle, source)
    except ControllerMismatch as error:
        raise FleetError(str(error)) from None


def load_vehicle_controller(
    fleet: Fleet, vehicle: str, override: str | Path | None = None
) -> AnyController:
    """The vehicle's controller: ``override``, else the fleet's ``controller:`` file, else
    its playbook's (:func:`playcall.pipeline.controller_for`: from the controller cache
    when the playbook is unchanged, so vehicles of one playbook share one synthesis).
    Checked against the vehicle ID."""
    from playcall.pipeline import controller_for

    spec = fleet.vehicle(vehicle)
    path = Path(override) if override is not None else spec.controller
    source: Path | Playbook | None = path if path is not None else fleet.playbook_of(vehicle)
    if source is None:  # pragma: no cover - the loader requires one of the two
        raise FleetError(f"vehicle {vehicle} has neither a controller nor a playbook")
    controller = controller_for(source).controller
    check_controller(controller, vehicle, str(path if path is not None else spec.playbook))
    return controller


class _SimpleTasks:
    """Task messages without a playbook: ``{"type": "start"|"cancel", behavior, region}``."""

    def __init__(self, vehicle: str) -> None:
        self.vehicle = vehicle
        self._active: dict[str, str | None] = {}

    def update(self, behaviors: tuple[str, ...], region: str | None) -> list[dict[str, Any]]:
        out: list[dict[str, Any]] = []
        for name, where in list(self._active.items()):
            if name not in behaviors or where != region:
                out.append({"type": "cancel", "behavior": name, "region": where})
                del self._active[name]
        for name in behaviors:
            if name not in self._active:
                self._active[name] = region
                out.append({"type": "start", "behavior": name, "region": region})
        return out

    def cancel_all(self) -> list[dict[str, Any]]:
        return self.update((), None)


def _task_emitter(playbook: Playbook | None, vehicle: str) -> Any:
    if playbook is not None:
        try:
            from playcall.runtime.tasks import TaskEmitter
        except ImportError:  # pragma: no cover - the CMASI module is optional
            return _SimpleTasks(vehicle)
        return TaskEmitter(playbook, vehicle=vehicle)
    return _SimpleTasks(vehicle)


class VehicleAgent:
    """One vehicle on the bus. Call :meth:`start`, then :meth:`run` (in a thread of its
    own if need be), then :meth:`stop`.

    ``time_scale``: the world runs that many times faster than the wall clock (the
    period between two ticks is ``world.dt / time_scale``; the simulation itself is the
    same). ``catch_up_ticks``: after a delay, at most this many ticks are run at once
    before the late ones are skipped (and counted as an overrun)."""

    time_scale: float = 1.0
    catch_up_ticks: int = 1

    def __init__(
        self,
        fleet: Fleet,
        vehicle: str,
        controller: AnyController,
        bus: Bus,
        *,
        key: bytes,
        log: MissionLog | None = None,
        simulate: bool = True,
        state_rate: float | None = None,
        publish_log: bool = True,
        log_states: bool | None = None,
        clock: Callable[[], float] = time.time,
        close_bus: bool = False,
        exit_with_parent: bool = False,
        operator_keys: Mapping[str, bytes] | None = None,
        parent_pid: int | None = None,
    ) -> None:
        self.fleet = fleet
        self.vehicle = vehicle
        self.spec = fleet.vehicle(vehicle)
        check_controller(controller, vehicle, str(self.spec.controller or self.spec.playbook))
        self.controller = controller
        self.bus = bus
        self.key = key
        # who may call plays, with the keys their calls are verified with (the fleet
        # file's operators; without, the fleet key as operator "operator")
        self.operator_keys: dict[str, bytes] = (
            dict(operator_keys) if operator_keys is not None else fleet.operator_keys(key)
        )
        self.log = log
        self.simulate = simulate
        self.keys = Keys(fleet.name)
        self.teams = fleet.teams_of(vehicle)
        self.state_rate = state_rate or fleet.state_rate
        self.publish_log = publish_log
        self.log_states = fleet.log.states == "all" if log_states is None else log_states
        self.clock = clock
        self.close_bus = close_bus
        # a vehicle agent started by a fleet runner stops when the runner is gone (see
        # run(); on Linux also by the parent-death signal set in vehicle_command)
        self.exit_with_parent = exit_with_parent
        # the process to outlive no longer than: the one that started this process (given
        # by the command, which knows it from its first moment), else the current parent
        self._parent = parent_pid if parent_pid is not None else os.getppid()
        self.parent_gone = False
        self.boot = new_id(f"{vehicle}-")
        self.playbook = fleet.playbook_of(vehicle)
        self.world = fleet.world
        self._inbox: queue.Queue[tuple[str, str, bytes]] = queue.Queue(maxsize=10_000)
        self._handles: list[Handle] = []
        self._stop = threading.Event()
        self._seq = 0
        self._started_ms = 0
        self._calls: Freshness | None = None
        self._sensors: Freshness | None = None
        self._directives: Freshness | None = None
        # contracts mode: the controller is this vehicle's contract controller, and the
        # agent takes part in its token rings (never directed)
        from playcall.team.contracts import ring_ends

        self.contracts = dict(controller.spec.options).get("team") == "contracts"
        ends = ring_ends(controller.spec) if self.contracts else ()
        self.ring: RingLink | None = RingLink(vehicle, ends) if ends else None
        # joint mode: a vehicle named by a team constraint answers with the
        # coordinator's directives (the joint controller's outputs for it) instead of
        # its own controller's
        self.directed = vehicle in directed_vehicles(fleet) and not self.contracts
        self._last_call: str | None = None
        self._physical: str | None = None
        self._dirty = True
        self._state_bytes: bytes | None = None
        self._emitter = _task_emitter(self.playbook, vehicle)
        self.sim: ContinuousVehicle | None = None
        self.stepper: Stepper
        if simulate:
            if self.playbook is None or self.spec.start is None:
                raise FleetError(
                    f"vehicle {vehicle} cannot be simulated without a playbook and a start "
                    "position in the fleet file"
                )
            tasks = {b.name: b.task for b in self.playbook.behaviors}
            self.sim = ContinuousVehicle(
                vehicle,
                controller,
                RegionMap.from_playbook(self.playbook),
                self.world,
                self.spec.start,
                behaviors_tasks=tasks,
                speed=self.spec.speed,
            )
            self.stepper = self.sim.stepper
        else:
            self.stepper = Stepper(controller)
        if self.directed:
            directed = DirectedStepper(controller)
            if self.sim is not None:
                self.sim.stepper = directed
            self.stepper = directed
        self.counters: dict[str, int] = {}
        self.last: StepRecord | None = None
        self._lock = threading.Lock()
        self._controller_digest = ""
        self._controller_text = ""
        self._feed_seq = 0
        self.rejections = RejectionLog(self._record_rejection)
        self._settle_after: float | None = None

    # --- life cycle ---------------------------------------------------------------

    def now_ms(self) -> int:
        return int(self.clock() * 1000)

    def start(self) -> None:
        """Come up on the bus. Raises :class:`FleetError` when an agent of this vehicle is
        already alive (its liveliness token is on the bus): two agents of one vehicle
        would both take its calls."""
        alive = self.bus.tokens(self.keys.alive(self.vehicle), timeout=0.5)
        if alive:
            raise FleetError(
                f"vehicle {self.vehicle} is already running on fleet {self.fleet.name} "
                f"(its liveliness token {alive[0]} is on the bus); stop that agent first, "
                "or give this one another --id"
            )
        security = self.fleet.security
        self._started_ms = self.now_ms()
        window = int(security.window_s * 1000)
        skew = int(security.max_skew_s * 1000)
        self._calls = Freshness(window_ms=window, skew_ms=skew, started_ms=self._started_ms)
        self._sensors = Freshness(window_ms=window, skew_ms=skew, started_ms=self._started_ms)
        self._directives = Freshness(window_ms=window, skew_ms=skew, started_ms=self._started_ms)
        self._remember_calls(window)
        text, digest = controller_json(self.controller)
        self._controller_text, self._controller_digest = text, digest
        if self.log is not None:
            self.log.add_controller_json(text, digest)
        self._record(
            "boot",
            {
                "vehicle": self.vehicle,
                "fleet": self.fleet.name,
                "controller": digest,
                "controller_name": self.controller.name,
                "simulate": self.simulate,
                "start": list(self.spec.start) if self.spec.start else None,
                "teams": list(self.teams),
                "directed": self.directed,
                "contracts": self.contracts,
                "pid": os.getpid(),
                "host": socket.gethostname(),
            },
        )
        self._refuse_a_rejoin()
        initial = self.ring.initial_inputs() if self.ring is not None else {}
        record = self.sim.reset(initial) if self.sim is not None else self.stepper.reset(initial)
        self._physical = self.sim.region if self.sim is not None else None
        if self.ring is not None:
            self.ring.publish(dict(record.values), self._physical)
        self._on_step(record)
        keys = self.keys
        self._handles.append(self.bus.subscribe(keys.call(self.vehicle), self._queue("call")))
        for team in self.teams:
            self._handles.append(self.bus.subscribe(keys.team_call(team), self._queue("call")))
        self._handles.append(self.bus.subscribe(keys.sensors(self.vehicle), self._queue("sensors")))
        if self.directed:
            self._handles.append(
                self.bus.subscribe(keys.directive(self.vehicle), self._queue("directive"))
            )
        if self.ring is not None:
            for pred in self.ring.predecessors:
                self._handles.append(self.bus.subscribe(keys.state(pred), self._queue("ring")))
                self._handles.append(
                    self.bus.watch_tokens(keys.alive(pred), self._queue_neighbour(pred))
                )
        self._handles.append(self.bus.declare_queryable(keys.state(self.vehicle), self._answer))
        self._publish_state("start")
        self._handles.append(self.bus.declare_token(keys.alive(self.vehicle)))
        self._record("connection", {"event": "open", "boot": self.boot})
        watch_links = getattr(self.bus, "watch_links", None)
        if callable(watch_links):  # Zenoh: log every connection that opens or closes
            self._handles.append(watch_links(self._queue_link))

    def _refuse_a_rejoin(self) -> None:
        """Contracts mode: refuse (:class:`FleetError`) to start into a running mission
        (:meth:`~playcall.fleet.rings.RingLink.rejoin_refusal`): a ring peer that answers
        has heard from an earlier boot of this vehicle."""
        if self.ring is None:
            return
        states: dict[str, dict[str, Any]] = {}
        peers = set(self.ring.peers)
        for key, payload in self.bus.query(self.keys.all_states, timeout=0.5):
            peer = self.keys.vehicle_of(key)
            if peer not in peers:
                continue
            try:
                data = decode(payload)
                verify(self.key, data)
                state = parse_state(data)
            except Rejected:
                continue
            if state.get("vehicle") == peer and state.get("fleet") == self.fleet.name:
                states[peer] = state
        why = self.ring.rejoin_refusal(self.boot, states)
        if why is not None:
            raise FleetError(why)

    def _remember_calls(self, window_ms: int) -> None:
        """Calls accepted by earlier runs of this vehicle (from its mission log) stay
        spent: replaying one after a restart is a duplicate, not a new call."""
        if self.log is None or self._calls is None:
            return
        for record in self.log.recent(self.vehicle, "call", self._started_ms - 2 * window_ms):
            data = record.data
            try:
                operator = str(data.get("operator") or DEFAULT_OPERATOR)
                self._calls.preload(
                    ids=(f"call:{data['call_id']}", f"nonce:{data['nonce']}"),
                    sender=f"{operator}/{data['sender']}",
                    seq=int(data["seq"]),
                    ts_ms=int(data["ts_ms"]),
                    ordered=True,
                )
            except (KeyError, TypeError, ValueError):
                continue

    def run(self, duration: float | None = None, stop: threading.Event | None = None) -> None:
        """Process messages and tick until ``duration`` seconds have passed or ``stop`` (or
        :meth:`request_stop`) is set."""
        dt = self.world.dt / self.time_scale
        period = 1.0 / self.state_rate
        begin = time.monotonic()
        next_tick = begin + dt
        next_state = begin + period
        while not self._stop.is_set() and not (stop is not None and stop.is_set()):
            if self.exit_with_parent and os.getppid() != self._parent:
                self.parent_gone = True
                self._record("connection", {"event": "parent-gone", "boot": self.boot})
                break
            now = time.monotonic()
            if duration is not None and now - begin >= duration:
                break
            wait = max(0.0, min(next_tick, next_state) - now)
            if duration is not None:
                wait = min(wait, max(0.0, begin + duration - now))
            try:
                item = self._inbox.get(timeout=min(wait, 0.25))
            except queue.Empty:
                item = None
            if item is not None:
                self.handle(*item)
                self.process_messages()
            now = time.monotonic()
            ticks = 0
            while now >= next_tick and ticks < self.catch_up_ticks:
                self.tick()
                ticks += 1
                next_tick += dt
                if self._dirty and self.directed and ticks < self.catch_up_ticks:
                    # a directed vehicle's coordinator decides on what it reports: a
                    # region entered or left is published before the next tick
                    self._publish_state("change")
            if now - next_tick > 5 * dt:  # far behind: skip ticks, count the overrun
                self._count("overrun")
                next_tick = now + dt
            if self._dirty:
                self._publish_state("change")
            if now >= next_state:
                self._publish_state("periodic")
                next_state += period
                if now - next_state > period:
                    next_state = now + period

    def process_messages(self) -> int:
        """Handle every message received so far; how many."""
        count = 0
        while True:
            try:
                item = self._inbox.get_nowait()
            except queue.Empty:
                return count
            self.handle(*item)
            count += 1

    def step_once(self) -> None:
        """One turn of :meth:`run` without its clock: the messages received so far, one
        tick, the state published if it changed (tests drive agents with it)."""
        self.process_messages()
        self.tick()
        if self._dirty:
            self._publish_state("change")

    def request_stop(self) -> None:
        self._stop.set()

    def stop(self) -> None:
        """Leave cleanly: cancel the running tasks, drop the token, close the log."""
        for message in self._emitter.cancel_all():
            self._emit_task(message, None)
        self.rejections.flush()
        if self.ring is not None and self.last is not None:
            self._publish_state("stop")  # ring neighbours: a clean leave, not a loss
        self._record("stop", {"boot": self.boot, "counters": dict(self.counters)})
        for handle in reversed(self._handles):
            handle.close()
        self._handles.clear()
        if self.close_bus:
            self.bus.close()

    # --- incoming -----------------------------------------------------------------

    def _queue(self, kind: str) -> Callable[[str, bytes], None]:
        def put(key: str, payload: bytes) -> None:
            try:
                self._inbox.put_nowait((kind, key, payload))
            except queue.Full:
                self._count("inbox-full")

        return put

    def _queue_neighbour(self, vehicle: str) -> Callable[[str, bool], None]:
        def put(key: str, alive: bool) -> None:
            del key
            try:
                self._inbox.put_nowait(("neighbour", vehicle, b"1" if alive else b"0"))
            except queue.Full:
                self._count("inbox-full")

        return put

    def _queue_link(self, peer: str, up: bool) -> None:
        try:
            self._inbox.put_nowait(("link", peer, b"1" if up else b"0"))
        except queue.Full:
            self._count("inbox-full")

    def handle(self, kind: str, key: str, payload: bytes) -> None:
        """Process one received message (called by :meth:`run`; tests call it too)."""
        if kind == "link":
            whatami, _, zid = key.partition("/")
            event = "link-up" if payload == b"1" else "link-down"
            self._record("connection", {"event": event, "peer": zid, "whatami": whatami})
            return
        if kind == "neighbour":
            self._on_neighbour(key, payload == b"1")
            return
        data: dict[str, Any] | None = None
        try:
            data = decode(payload)
            self._verify(kind, data)
            if kind == "call":
                self._on_call(key, data)
            elif kind == "directive":
                self._on_directive(key, data)
            elif kind == "ring":
                self._on_ring(key, data)
            else:
                self._on_sensors(key, data)
        except Rejected as rejected:
            self._count(f"rejected-{rejected.reason}")
            raw = payload[:MAX_RAW].decode("utf-8", errors="replace")
            self.rejections.add(
                claimed_sender(data),
                rejected.reason,
                {"channel": kind, "key": key, "detail": rejected.detail, "message": raw},
            )

    def _record_rejection(self, data: dict[str, Any]) -> None:
        self._record("rejected", data)

    def _verify(self, kind: str, data: Mapping[str, Any]) -> None:
        """Check the MAC under the key of the operator the message names: a call always
        names one (none: :data:`~playcall.fleet.messages.DEFAULT_OPERATOR`); a sensor
        message that names none is the vehicle's hardware, under the fleet key."""
        name = operator_of(data, DEFAULT_OPERATOR if kind == "call" else None)
        if name is None:
            verify(self.key, data)
            return
        key = self.operator_keys.get(name)
        if key is None:
            raise Rejected(
                "unknown-operator",
                f"{name!r} is not an operator of fleet {self.fleet.name} (operators: "
                f"{', '.join(self.operator_keys)})",
            )
        verify(key, data, whose=f"operator {name}'s key")

    def _on_call(self, key: str, data: Mapping[str, Any]) -> None:
        call = parse_call(data)
        if call.fleet != self.fleet.name:
            raise Rejected("wrong-fleet", f"call for fleet {call.fleet!r}")
        if call.vehicle is not None:
            if call.vehicle != self.vehicle or key != self.keys.call(self.vehicle):
                raise Rejected("wrong-target", f"call for vehicle {call.vehicle} on {key}")
        elif call.team not in self.teams or key != self.keys.team_call(call.team or ""):
            raise Rejected("wrong-target", f"call for team {call.team} on {key}")
        if call.play is not None and call.play not in self.stepper.commands:
            raise Rejected("unknown-play", f"no play {call.play!r} in {self.controller.name}")
        assert self._calls is not None
        self._calls.check(
            ids=(f"call:{call.call_id}", f"nonce:{call.nonce}"),
            sender=f"{call.operator}/{call.sender}",
            seq=call.seq,
            ts_ms=call.ts_ms,
            now_ms=self.now_ms(),
            ordered=True,
        )
        self._count("calls")
        self._record("call", call.body())
        self._last_call = call.call_id
        if self.sim is not None:
            record = self.sim.call(call.play)
        else:
            record = self._step_if_due("call") if self.stepper.set_play(call.play) else None
        if record is not None:
            self._on_step(record)
        self._dirty = True

    def _on_sensors(self, key: str, data: Mapping[str, Any]) -> None:
        update = parse_sensors(data)
        if update.fleet != self.fleet.name:
            raise Rejected("wrong-fleet", f"sensors for fleet {update.fleet!r}")
        if update.vehicle != self.vehicle or key != self.keys.sensors(self.vehicle):
            raise Rejected("wrong-target", f"sensors for {update.vehicle} on {key}")
        assert self._sensors is not None
        self._sensors.check(
            ids=(f"nonce:{update.nonce}",),
            sender=f"{update.operator or ''}/{update.sender}",
            seq=update.seq,
            ts_ms=update.ts_ms,
            now_ms=self.now_ms(),
        )
        values = dict(update.values)
        self._record(
            "sensors",
            {
                "source": "message",
                "sender": update.sender,
                "operator": update.operator,
                "values": values,
                "region": update.region,
            },
        )
        if self.sim is not None:
            record = self.sim.inject(values)
        else:
            if update.region is not None:
                self._physical = update.region
            self.stepper.set_sensors({k: bool(v) for k, v in values.items() if v is not None})
            record = self._step_if_due("sensors")
        if record is not None:
            self._on_step(record)
        self._dirty = True

    def _on_directive(self, key: str, data: Mapping[str, Any]) -> None:
        """The coordinator's answer for this vehicle (signed with the fleet key, fresh,
        in order): applied at the next step (simulated: the next tick)."""
        directive = parse_directive(data)
        if directive.fleet != self.fleet.name:
            raise Rejected("wrong-fleet", f"directive for fleet {directive.fleet!r}")
        if directive.vehicle != self.vehicle or key != self.keys.directive(self.vehicle):
            raise Rejected("wrong-target", f"directive for {directive.vehicle} on {key}")
        assert self._directives is not None and isinstance(self.stepper, DirectedStepper)
        self._directives.check(
            ids=(f"nonce:{directive.nonce}",),
            sender=directive.sender,
            seq=directive.seq,
            ts_ms=directive.ts_ms,
            now_ms=self.now_ms(),
        )
        self.stepper.direct(directive)
        self._count("directives")
        if self.sim is None:
            record = self._step_if_due("directive")
            if record is not None:
                self._on_step(record)
        self._dirty = True

    def _on_ring(self, key: str, data: Mapping[str, Any]) -> None:
        """A predecessor's state (signed with the fleet key: checked by :meth:`handle`):
        its tokens and passes, for the ring inputs of the next steps."""
        assert self.ring is not None
        state = parse_state(data)
        sender = self.keys.vehicle_of(key)
        if state.get("fleet") != self.fleet.name:
            raise Rejected("wrong-fleet", f"state for fleet {state.get('fleet')!r}")
        if sender is None or sender != state["vehicle"] or sender not in self.ring.predecessors:
            raise Rejected("wrong-target", f"state of {state['vehicle']} on {key}")
        for event in self.ring.receive(sender, state):
            self._ring_alert("neighbour-restarted", sender, event)
        self._feed_ring()

    def _on_neighbour(self, vehicle: str, alive: bool) -> None:
        """A predecessor's liveliness token came or went."""
        assert self.ring is not None
        if not alive:
            for ring in self.ring.lose(vehicle):
                end = ring.end
                held = ring.pred_tok == 1
                if ring.left:  # it stopped and said so: no loss, but its token stays
                    self._ring_alert(
                        "neighbour-left",
                        vehicle,
                        f"{vehicle} left the mission"
                        + (
                            f" holding the token of {end.region} ({end.constraint}): "
                            f"{end.region} stays closed to {self.vehicle}"
                            if held
                            else ""
                        ),
                        level="warning" if held else "info",
                    )
                    continue
                what = (
                    f"it holds the token of {end.region} ({end.constraint}) and may still be "
                    f"there, so {end.region} stays reserved for it"
                    if held
                    else f"a token of {end.region} ({end.constraint}) passed to it would "
                    f"stay with it, so {end.region} may stay closed"
                )
                self._ring_alert(
                    "neighbour-lost",
                    vehicle,
                    f"{self.vehicle}'s assumption about {vehicle} is broken: {vehicle} is "
                    f"lost; {what}. Safe fallback: {self.vehicle} takes no token from it "
                    f"and keeps out of {end.region} until it is back; the rest of its "
                    "mission runs on",
                    start=True,
                )
        else:
            for ring in self.ring.find(vehicle):
                self._ring_alert(
                    "neighbour-found",
                    vehicle,
                    f"{vehicle} is back: {self.vehicle} takes the token of "
                    f"{ring.end.region} from it again",
                    level="info",
                    start=False,
                )
        self._dirty = True

    def _ring_alert(
        self,
        kind: str,
        neighbour: str,
        message: str,
        *,
        level: str = "danger",
        start: bool | None = None,
    ) -> None:
        self._count(kind)
        self._record(
            "team-alert",
            {"kind": kind, "level": level, "vehicle": neighbour, "message": message},
        )
        if start is not None:
            self._record(
                "team-fallback",
                {
                    "event": "start" if start else "end",
                    "vehicle": neighbour,
                    "by": self.vehicle,
                    "description": message,
                },
            )
        self._dirty = True

    def _feed_ring(self) -> None:
        """Give the controller its next ring inputs, once its last input change has
        been stepped (a pass is shown as 1, then 0, in two steps)."""
        if self.ring is None or self.stepper.inputs_pending:
            return
        values = self.ring.advance()
        if self.stepper.set_sensors(values):
            self._dirty = True
            if self.sim is None:
                record = self._step_if_due("ring")
                if record is not None:
                    self._on_step(record)

    def _holding_in_place(self, record: StepRecord) -> bool:
        """Whether ``record`` keeps a ring token with the body in the token's region."""
        if self.ring is None:
            return False
        values = dict(record.values)
        return any(
            values.get(ring.end.token) and self._physical == ring.end.region
            for ring in self.ring.rings.values()
        )

    def _hold_step(self) -> StepRecord | None:
        """Contracts mode: a step in place of a controller that holds a token while no
        other step is due (its release is bounded in its own steps, so a holder must
        keep stepping): at once away from the token's region, after
        :data:`RING_HOLD_S` in it. None when not due."""
        last = self.last
        if self.ring is None or last is None or self.stepper.flying:
            return None
        if self.stepper.inputs_pending or self.stepper.due(self._physical) is not None:
            return None
        values = dict(last.values)
        if not any(values.get(r.end.token) for r in self.ring.rings.values()):
            return None
        wait = self._settle_after
        if wait is not None and self._mission_time() < wait:
            return None
        if self.sim is not None:
            return self.sim.step_in_place("hold")
        return self.stepper.step("hold", physical=self._physical)

    def _mission_time(self) -> float:
        if self.sim is not None:
            return self.sim.time
        return (self.now_ms() - self._started_ms) / 1000.0 * self.time_scale

    def _step_if_due(self, reason: str) -> StepRecord | None:
        due = self.stepper.due(self._physical)
        if due is None:
            return None
        wait = self._settle_after
        if due == "settle" and wait is not None and self._mission_time() < wait:
            return None
        return self.stepper.step(reason if due == "inputs" else due, physical=self._physical)

    def _answer(self, key: str) -> bytes | None:
        del key
        return self._state_bytes

    # --- time ---------------------------------------------------------------------

    def tick(self) -> None:
        """One time step: the simulated world moves, the controller steps if due (and
        the counts of rejected messages due for the log are written)."""
        self.rejections.flush_due()
        self._feed_ring()
        if self.sim is None:
            record = self._step_if_due("arrival") or self._hold_step()
            if record is not None:
                self._on_step(record)
            return
        before = self._physical
        result = self.sim.tick()
        # where the body is now, before the steps of this tick are published: a token is
        # published as held while the body is in its region (docs/team.md)
        self._physical = result.region
        if result.region_changed:  # where the body is: what team constraints are about
            self._record("region", {"from": before, "to": result.region}, sim_time=result.time)
        for fault in result.faults:
            self._record("fault", {"fault": fault}, sim_time=result.time)
        if result.sensor_changes:
            self._record(
                "sensors",
                {"source": "simulation", "values": dict(result.sensor_changes)},
                sim_time=result.time,
            )
        for record in result.steps:
            self._on_step(record)
        if result.region_changed or result.sensor_changes:
            self._dirty = True
        if not result.steps:
            record = self._hold_step()
            if record is not None:
                self._on_step(record)
        last = self.last
        if self.ring is not None and last is not None:
            self._dirty |= self.ring.publish(dict(last.values), self._physical)

    # --- outgoing -----------------------------------------------------------------

    def _on_step(self, record: StepRecord) -> None:
        with self._lock:
            self.last = record
        if self.ring is not None:
            self.ring.publish(dict(record.values), self._physical)
            hold = self._holding_in_place(record)
            self._settle_after = self._mission_time() + RING_HOLD_S if hold else None
            if self.sim is not None:
                self.sim.settle_not_before = self._settle_after
        self._count("steps")
        data = record.to_json()
        if record.reason == "reset":
            kind = "reset"
        elif isinstance(self.stepper, DirectedStepper):
            # the joint controller's answer, not this vehicle's controller's: replay
            # checks it on the coordinator's records (docs/team.md)
            kind = "directed"
            applied = self.stepper.applied
            data["directive"] = _directive_json(applied)
        else:
            kind = "transition"
        self._record(kind, data, step=record.step, sim_time=record.time)
        for event_kind, description in record.events:
            if event_kind in FALLBACK_KINDS:
                self._record(
                    "fallback",
                    {"event": event_kind, "description": description},
                    step=record.step,
                    sim_time=record.time,
                )
        for message in self._emitter.update(record.behaviors, record.region):
            self._emit_task(message, record)
        self._dirty = True

    def _emit_task(self, message: Mapping[str, Any], record: StepRecord | None) -> None:
        body = {
            "type": "task",
            "fleet": self.fleet.name,
            "vehicle": self.vehicle,
            "boot": self.boot,
            "seq": self._next_seq(),
            "ts_ms": self.now_ms(),
            "step": record.step if record is not None else None,
            "action": message.get("type"),
            "behavior": message.get("behavior"),
            "region": message.get("region"),
            "message": dict(message),
        }
        self.bus.publish(self.keys.tasks(self.vehicle), encode(sign(self.key, body)))
        self._count("tasks")
        step = record.step if record is not None else None
        self._record(
            "task",
            {
                "action": body["action"],
                "behavior": body["behavior"],
                "region": body["region"],
                "task_id": message.get("TaskID"),
            },
            step=step,
        )

    def state(self, reason: str = "query") -> dict[str, Any]:
        record = self.last
        assert record is not None
        ring_inputs = self.ring.initial_inputs() if self.ring is not None else {}
        sensors = {
            k: bool(v)
            for k, v in record.inputs
            if k not in self.stepper.commands and k not in ring_inputs
        }
        return {
            "type": "state",
            "fleet": self.fleet.name,
            "vehicle": self.vehicle,
            "boot": self.boot,
            "seq": 0,
            "ts_ms": self.now_ms(),
            "reason": reason,
            "step": record.step,
            "fsa_state": record.state,
            "play": self.stepper.play,
            "region": record.region,
            "behaviors": list(record.behaviors),
            "sensors": sensors,
            "fallback": record.fallback,
            "events": [e[0] for e in record.events],
            "last_call": self._last_call,
            "physical_region": self._physical,
            "sim": self.sim.snapshot() if self.sim is not None else None,
            "directed": self.directed,
            "ring": self.ring.section() if self.ring is not None else None,
            "directive": (
                _directive_json(self.stepper.applied)
                if isinstance(self.stepper, DirectedStepper)
                else None
            ),
        }

    def _publish_state(self, reason: str) -> None:
        body = self.state(reason)
        body["seq"] = self._next_seq()
        payload = encode(sign(self.key, body))
        self._state_bytes = payload
        self.bus.publish(self.keys.state(self.vehicle), payload)
        self._dirty = False
        self._count("states")
        if self.log_states:
            self._record("state", body, step=body["step"])

    def _next_seq(self) -> int:
        with self._lock:
            seq = self._seq
            self._seq += 1
        return seq

    def _count(self, name: str) -> None:
        self.counters[name] = self.counters.get(name, 0) + 1

    def _record(
        self,
        kind: str,
        data: Mapping[str, Any],
        *,
        step: int | None = None,
        sim_time: float | None = None,
    ) -> Record | None:
        record: Record | None = None
        if self.log is not None:
            record = self.log.write(
                self.vehicle,
                self.boot,
                kind,
                data,
                vehicle=self.vehicle,
                step=step,
                sim_time=sim_time,
            )
        if self.publish_log:
            if record is None:
                record = Record(
                    self.now_ms(),
                    self.vehicle,
                    self.boot,
                    self._log_seq(),
                    kind,
                    dict(data),
                    self.vehicle,
                    step,
                    sim_time,
                )
            feed = {"type": "log", "fleet": self.fleet.name, "record": record.to_json()}
            if kind == "boot":
                feed["controller"] = self._controller_text
            self.bus.publish(self.keys.log, encode(sign(self.key, feed)))
        return record

    def _log_seq(self) -> int:
        seq = self._feed_seq
        self._feed_seq += 1
        return seq


def _directive_json(directive: Directive | None) -> dict[str, Any] | None:
    if directive is None:
        return None
    return {
        "sender": directive.sender,
        "seq": directive.seq,
        "step": directive.step,
        "team": directive.team,
        "reason": directive.reason,
    }


class ScaledAgent(VehicleAgent):
    """A vehicle agent for accelerated worlds (set ``time_scale``): it catches up on up to
    20 late ticks at once, and a step with executor events (an assumption violation, a
    fallback) is published at once, since several steps may run between two state
    messages. State messages keep their wall-clock rate; message freshness is judged on
    the wall clock. The loop is :meth:`VehicleAgent.run`'s."""

    catch_up_ticks = 20

    def _on_step(self, record: StepRecord) -> None:
        super()._on_step(record)
        if record.events and record.reason != "reset":
            # a state message carries the events of the last step only: publish this
            # one before a later step (several may run per loop) hides its events
            self._publish_state("change")


__all__ = [
    "ScaledAgent",
    "VehicleAgent",
    "check_controller",
    "load_vehicle_controller",
]
