"""The team coordinator in the fleet: a constrained team run under its joint controller.

When the fleet file has team ``constraints:`` (docs/team.md), the vehicles they name are
*directed* (:mod:`playcall.fleet.directed`) and :class:`TeamRuntime` runs on the
operator's side (``playcall fleet``, the console). It holds the team's joint controller
(the product of the vehicles' playbooks and the constraints, synthesized and verified
once: :func:`joint_controller`) in a :class:`~playcall.team.coordinator.Coordinator`
and, from the vehicles' authenticated state messages (their play, sensors and the region
their body is in, as the :class:`~playcall.fleet.operator.FleetMonitor` has them):

1. **steps** the joint controller with the same rule as one vehicle's stepper, for the
   team: when a vehicle's inputs change (a call, a sensor), when *every* live vehicle has
   arrived in its goal region of the last step, or to settle (every vehicle already where
   it must be: step again until a joint state repeats);
2. **sends** each vehicle its part of the answer (its outputs in its own names), a
   :class:`~playcall.fleet.messages.Directive` signed with the fleet key, again until its
   state acknowledges it;
3. **releases in order** (the gate): a joint step is atomic, bodies are not. A step that
   swaps two vehicles through a shared region (one leaves R_CS, the other enters it)
   would, flown at once, put both in it for a while. So a directive that takes a vehicle
   *into* a region of an ``at_most`` or ``separation`` constraint is held until the
   vehicles leaving it are out (no other vehicle of the constraint is in it or bound for
   it), and one that takes a vehicle *out of* a region it covers (``coverage``, while the
   play is called) is held until enough others are in it. The held vehicle keeps its
   previous directive; the joint controller waits for it like for any vehicle not yet
   arrived.
4. **watches the vehicles it relies on**: a directed vehicle that is lost (its
   liveliness token gone) breaks the coordinator's assumption that it follows its
   directives and reports where it is. The **safe fallback** then runs: the regions the
   lost vehicle was in or bound for stay reserved for it (nobody enters them while
   ``at_most`` or ``separation`` would be broken if it is still there), its inputs are
   frozen at their last values and its outputs no longer sent, and everything else
   runs on. An alert (level danger) names what it held; the terminal, the console and
   the mission log (``team-alert``, ``team-fallback``) say so. When it is back (a state
   from it, alive) the reservation is lifted and it is sent its directive again.

The coordinator writes its own run to the mission log (source ``coordinator:<fleet>``: a
``boot`` with the joint controller, ``reset`` and ``transition`` records of the joint
controller, which ``playcall replay`` checks like a vehicle's), plus ``team-directive``,
``team-hold``, ``team-alert`` and ``team-fallback`` records. :meth:`TeamRuntime.status`
is the live picture of every constraint: who holds each shared region, who waits for
it, whether each covered region is covered. The coordinator publishes it, signed with
the fleet key, on ``playcall/<fleet>/team/status`` (on every change, at most ten times a
second, and every :data:`STATUS_EVERY_S` seconds; a queryable there answers it too), so
that a station that does not run the coordinator (a console joined with ``--connect``)
shows the same picture: :class:`~playcall.fleet.teamfeed.TeamStatusFeed`.

Why one module of this size: the coordinator's runtime (joint steps, the gate, the lost-
vehicle fallback, the status it publishes) is one class over one joint executor; the
stations that only hear that status read it with :mod:`playcall.fleet.teamfeed`.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

from playcall.controller.symbolic import SymbolicController
from playcall.fleet.bus import Bus, Handle
from playcall.fleet.directed import directed_vehicles
from playcall.fleet.messages import (
    MAX_MESSAGE_BYTES,
    Directive,
    Keys,
    TeamStatus,
    encode,
    new_id,
    new_nonce,
)
from playcall.fleet.missionlog import MissionLog, controller_json
from playcall.fleet.model import Fleet, FleetError
from playcall.fleet.operator import FleetMonitor, VehicleStatus
from playcall.team.coordinator import Coordinator, TeamStep
from playcall.team.model import AtMost, Coverage, Separation, TeamConstraint
from playcall.team.product import TeamProduct, build_product

__all__ = [
    "MAX_SETTLE",
    "RESEND_S",
    "STATUS_ALERTS",
    "STATUS_EVERY_S",
    "STATUS_STALE_S",
    "TeamRuntime",
    "TeamStation",
    "TeamView",
    "joint_controller",
    "render_team",
    "team_product",
]

RESEND_S = 0.5
"""A directive not acknowledged in the vehicle's state is sent again after this long."""

MAX_SETTLE = 64
"""At most this many joint steps in place before the coordinator waits for new inputs."""

STATUS_EVERY_S = 1.0
"""The coordinator publishes its status at least this often (also when nothing changed)."""

STATUS_MIN_S = 0.1
"""... and at most once in this many seconds when it changes."""

STATUS_ALERTS = 20
"""A published status carries the coordinator's last alerts, at most this many."""

STATUS_STALE_S = 3 * STATUS_EVERY_S
"""A status heard longer ago than this is shown as stale (the coordinator is silent)."""


class TeamView(Protocol):
    """What a console shows of a team coordinator: :class:`TeamRuntime` where it runs,
    :class:`TeamStatusFeed` where its status is heard on the bus."""

    def start(self) -> object: ...

    def close(self) -> None: ...

    def status(self) -> dict[str, Any]: ...

    @property
    def alerts(self) -> list[dict[str, Any]]: ...

    def on_change(self, listener: Callable[[dict[str, Any] | None], None]) -> None: ...


def team_product(fleet: Fleet) -> TeamProduct:
    """The product of the fleet's directed vehicles (those its constraints name) under
    all its constraints."""
    vehicles = directed_vehicles(fleet)
    if not vehicles:
        raise FleetError(f"fleet {fleet.name} ({fleet.source}) has no team constraints")
    members = []
    for vid in vehicles:
        playbook = fleet.playbook_of(vid)
        if playbook is None:  # pragma: no cover - the loader requires one
            raise FleetError(f"vehicle {vid} is named by a team constraint but has no playbook")
        members.append((vid, playbook))
    return build_product(
        members, fleet.constraints, name=f"{fleet.name}/team", source=str(fleet.source)
    )


def joint_controller(product: TeamProduct) -> SymbolicController:
    """The team's verified joint controller, from the controller cache when the product is
    unchanged (:func:`playcall.pipeline.synthesized_controller`)."""
    from playcall.errors import UnrealizableError
    from playcall.pipeline import synthesized_controller

    try:
        return synthesized_controller(product.spec, vehicles=product.vehicles)
    except UnrealizableError:
        raise UnrealizableError(
            f"the team constraints of {product.spec.source} cannot be met by a joint "
            f"controller; run `playcall team explain {product.spec.source}`"
        ) from None


@dataclass
class _Released:
    """The directive last sent to a vehicle (what it flies now)."""

    values: dict[str, int]
    region: str | None
    behaviors: tuple[str, ...]
    step: int
    seq: int
    sent_at: float
    boot: str | None
    before: str | None = None  # the goal of the directive it replaced (until applied)


@dataclass
class _Lost:
    """A directed vehicle whose link is down: where it may still be."""

    regions: tuple[str, ...]
    since: float
    boot: str | None


@dataclass
class _Coverage:
    called_since: float | None = None
    reached: bool = False
    gaps: int = 0
    uncovered: bool = False


@dataclass
class _Status:
    version: int = 0
    alerts: list[dict[str, Any]] = field(default_factory=list)
    alert_count: int = 0


class TeamStation:
    """What every operator-side team runtime shares: the thread that looks at the
    vehicles' states on every change, the signed status it publishes (and answers
    queries with), its alerts, listeners and mission-log records. Subclasses give
    :meth:`tick`, :meth:`status` and their boot record (:meth:`_boot_record`)."""

    def __init__(
        self,
        fleet: Fleet,
        bus: Bus,
        monitor: FleetMonitor,
        product: TeamProduct,
        *,
        key: bytes,
        log: MissionLog | None,
        clock: Callable[[], float],
        role: str,
    ) -> None:
        self.fleet = fleet
        self.bus = bus
        self.monitor = monitor
        self.key = key
        self.log = log
        self.clock = clock
        self.product = product
        self.vehicles = product.vehicles
        self.constraints: tuple[TeamConstraint, ...] = product.constraints
        self.keys = Keys(fleet.name)
        self.sender = new_id(f"{role}-")
        self.source = f"{role}:{fleet.name}"
        self.boot = self.sender
        self.started = clock()
        self._lock = threading.RLock()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._status = _Status()
        self._listeners: list[Callable[[dict[str, Any] | None], None]] = []
        self._status_lock = threading.Lock()
        self._status_seq = 0
        self._published: dict[str, Any] | None = None
        self._published_at: float | None = None
        self._queryable: Handle | None = None
        monitor.on_change(self._on_change)

    # --- life cycle -----------------------------------------------------------------

    def _boot_record(self) -> None:
        """Write this station's boot record (and its controller) to the log."""

    def tick(self) -> None:
        raise NotImplementedError

    def status(self) -> dict[str, Any]:
        raise NotImplementedError

    def start(self) -> TeamStation:
        """Write the boot record and start the station's thread."""
        if self.log is not None:
            self._boot_record()
        self._queryable = self.bus.declare_queryable(
            self.keys.team_status, lambda key: self.status_message()
        )
        self._thread = threading.Thread(target=self._run, name=self.source, daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout=5)
            self._thread = None
        if self._queryable is not None:
            self._queryable.close()
            self._queryable = None

    def on_change(self, listener: Callable[[dict[str, Any] | None], None]) -> None:
        """``listener(alert)`` after every change of :meth:`status`; ``alert`` is the new
        alert, if the change raised one (called on the station's thread)."""
        self._listeners.append(listener)

    def _on_change(self, status: VehicleStatus) -> None:
        if status.vehicle in self.vehicles:
            self._wake.set()

    def _run(self) -> None:
        while not self._stop.is_set():
            self._wake.wait(0.05)
            self._wake.clear()
            if self._stop.is_set():
                break
            self.tick()
            self.publish_status()

    # --- the published status ---------------------------------------------------------

    def status_message(self, status: dict[str, Any] | None = None) -> bytes:
        """The status (default: :meth:`status` now) as a signed ``team-status`` message,
        with the last :data:`STATUS_ALERTS` alerts (fewer if it would be too long)."""
        status = dict(status if status is not None else self.status())
        alerts = list(status.get("alerts") or ())[-STATUS_ALERTS:]
        with self._status_lock:
            while True:
                message = TeamStatus(
                    fleet=self.fleet.name,
                    sender=self.sender,
                    seq=self._status_seq,
                    ts_ms=int(time.time() * 1000),
                    nonce=new_nonce(),
                    status={**status, "alerts": alerts},
                )
                payload = encode(message.signed(self.key))
                if len(payload) <= MAX_MESSAGE_BYTES or not alerts:
                    break
                alerts = alerts[len(alerts) // 2 + 1 :]
            self._status_seq += 1
        return payload

    def publish_status(self) -> bool:
        """Publish the status if it changed (at most every :data:`STATUS_MIN_S`) or was
        last published :data:`STATUS_EVERY_S` ago; whether it did (the station's thread
        calls it after every round)."""
        now = self.clock()
        last = self._published_at
        status = self.status()
        if last is not None:
            age = now - last
            if age < STATUS_MIN_S or (age < STATUS_EVERY_S and status == self._published):
                return False
        self.bus.publish(self.keys.team_status, self.status_message(status))
        self._published = status
        self._published_at = now
        return True

    # --- alerts, log and listeners ----------------------------------------------------------

    @property
    def alerts(self) -> list[dict[str, Any]]:
        with self._lock:
            return list(self._status.alerts)

    def _alert(
        self,
        kind: str,
        level: str,
        vehicle: str | None,
        constraints: Sequence[str],
        message: str,
    ) -> None:
        alert = {
            "id": self._status.alert_count,
            "t": round(self.clock() - self.started, 3),
            "ts_ms": int(time.time() * 1000),
            "kind": kind,
            "level": level,
            "vehicle": vehicle,
            "constraints": list(constraints),
            "message": message,
        }
        self._status.alert_count += 1
        self._status.alerts.append(alert)
        del self._status.alerts[:-200]
        self._record("team-alert", dict(alert), vehicle=vehicle)
        self._changed(alert)

    def _changed(self, alert: dict[str, Any] | None = None) -> None:
        self._status.version += 1
        for listener in list(self._listeners):
            listener(alert)

    def _record(
        self,
        kind: str,
        data: Mapping[str, Any],
        *,
        vehicle: str | None = None,
        step: int | None = None,
    ) -> None:
        if self.log is not None:
            self.log.write(self.source, self.boot, kind, data, vehicle=vehicle, step=step)


class TeamRuntime(TeamStation):
    """Runs the joint controller of a fleet's directed vehicles (see the module
    docstring). :meth:`start` runs it in a thread of its own; tests may call
    :meth:`tick` instead."""

    def __init__(
        self,
        fleet: Fleet,
        bus: Bus,
        monitor: FleetMonitor,
        *,
        key: bytes,
        log: MissionLog | None = None,
        controller: SymbolicController | None = None,
        clock: Callable[[], float] = time.monotonic,
        resend_every: float = RESEND_S,
    ) -> None:
        product = team_product(fleet)
        super().__init__(
            fleet, bus, monitor, product, key=key, log=log, clock=clock, role="coordinator"
        )
        self.resend_every = resend_every
        self.controller = controller if controller is not None else joint_controller(self.product)
        self.coordinator = Coordinator(self.product, self.controller)
        self._inputs_order = tuple(v.name for v in self.product.spec.inputs)
        self._seq = 0
        self._stepped: dict[str, int] | None = None
        self._pending_arrival = False
        self._settle_due = False
        self._visited: set[tuple[Any, ...]] = set()
        self._released: dict[str, _Released] = {}
        self._holds: dict[str, str] = {}
        self._lost: dict[str, _Lost] = {}
        self._seen: set[str] = set()
        self._coverage: dict[str, _Coverage] = {
            c.name: _Coverage() for c in self.constraints if isinstance(c, Coverage)
        }
        self.steps = 0

    # --- life cycle -----------------------------------------------------------------

    def _boot_record(self) -> None:
        assert self.log is not None
        text, digest = controller_json(self.controller)
        self.log.add_controller_json(text, digest)
        self._record(
            "boot",
            {
                "team": self.product.name,
                "fleet": self.fleet.name,
                "vehicles": list(self.vehicles),
                "controller": digest,
                "controller_name": self.controller.name,
                "constraints": [
                    {"name": c.name, "kind": c.kind, "summary": c.summary()}
                    for c in self.constraints
                ],
            },
        )

    # --- one round --------------------------------------------------------------------

    def tick(self) -> None:
        """Look at the vehicles' states, step the joint controller if due, send what the
        gates allow, update the constraints' picture."""
        with self._lock:
            statuses = {s.vehicle: s for s in self.monitor.snapshot() if s.vehicle in self.vehicles}
            self._watch_links(statuses)
            if self.coordinator.last is None:
                if not all(s.alive and s.state is not None for s in statuses.values()):
                    return
                self._reset()
            inputs = self._inputs(statuses)
            reason = self._due(inputs, statuses)
            if reason is not None:
                self._step(inputs, reason, statuses)
            self._release(statuses)
            self._observe(statuses)

    def _reset(self) -> None:
        step = self.coordinator.reset()
        self._stepped = {n: int(step.values[n]) for n in self._inputs_order}
        self._write_step("reset", step, "reset")
        self._after_step(step, "reset", {})
        self._changed()

    def _inputs(self, statuses: Mapping[str, VehicleStatus]) -> dict[str, int]:
        """The joint inputs: each live vehicle's play and sensors as its state reports
        them; a lost vehicle's stay as they were."""
        out = self.coordinator.inputs
        for member in self.product.members:
            vid = member.vehicle
            status = statuses[vid]
            if vid in self._lost or not status.alive or status.state is None:
                continue
            state = status.state
            sensors = dict(state.get("sensors") or {})
            play = state.get("play")
            for var in member.spec.variables:
                if var.owner != "env":
                    continue
                name = f"{vid}.{var.name}"
                if var.role == "command":
                    out[name] = int(var.name == play)
                elif var.name in sensors:
                    out[name] = int(bool(sensors[var.name]))
        return out

    def _physical(self, status: VehicleStatus) -> str | None:
        state = status.state or {}
        region = state.get("physical_region") or state.get("region")
        return str(region) if region is not None else None

    def _live(self, statuses: Mapping[str, VehicleStatus]) -> list[str]:
        return [
            v
            for v in self.vehicles
            if v not in self._lost and statuses[v].alive and statuses[v].state is not None
        ]

    def _arrived(self, vehicle: str, statuses: Mapping[str, VehicleStatus]) -> bool:
        """Whether the vehicle completed its part of the last joint step: it flies the
        step's directive (not held back, applied) and its body is in the step's region."""
        last = self.coordinator.last
        assert last is not None
        return (
            vehicle not in self._holds
            and vehicle in self._released
            and self._released[vehicle].step == last.step
            and self._applied(vehicle, statuses)
            and self._physical(statuses[vehicle]) == last.region(vehicle)
        )

    def _due(self, inputs: Mapping[str, int], statuses: Mapping[str, VehicleStatus]) -> str | None:
        """Why the joint controller should step now, or None. A joint step is taken only
        when every live vehicle has completed the last one (arrived): a step taken while
        one is still flying would have the controller believe it arrived (and, say,
        count a refuel it never made); inputs that change in flight are taken then."""
        if not all(self._arrived(v, statuses) for v in self._live(statuses)):
            return None
        if self._stepped is None or dict(inputs) != self._stepped:
            return "inputs"
        if self._pending_arrival:
            return "arrival"
        if self._settle_due:
            return "settle"
        return None

    def _step(
        self, inputs: Mapping[str, int], reason: str, statuses: Mapping[str, VehicleStatus]
    ) -> None:
        previous = self.coordinator.last
        step = self.coordinator.step_inputs(dict(inputs))
        self._stepped = dict(inputs)
        self.steps += 1
        self._write_step("transition", step, reason)
        if reason != "settle" and previous is not None:
            self._visited = {self._key(previous)}
        self._after_step(step, reason, statuses)
        if step.in_fallback and previous is not None and not previous.in_fallback:
            broken = ", ".join(e.describe() for e in step.events) or "no successor"
            self._alert(
                "joint-fallback",
                "danger",
                None,
                (),
                "the joint controller runs in fallback (an environment assumption was "
                f"violated: {broken}); safe outputs are sent until it is back on its strategy",
            )
        elif previous is not None and previous.in_fallback and not step.in_fallback:
            self._alert("joint-resynchronized", "info", None, (), "the joint controller is back")
        self._changed()

    @staticmethod
    def _key(step: TeamStep) -> tuple[Any, ...]:
        return (
            step.state,
            tuple((v, view.region, view.behaviors) for v, view in sorted(step.views.items())),
        )

    def _after_step(
        self, step: TeamStep, reason: str, statuses: Mapping[str, VehicleStatus]
    ) -> None:
        live = self._live(statuses) if statuses else list(self.vehicles)
        here = {v: self._physical(statuses[v]) if statuses else step.region(v) for v in live}
        if any(here[v] != step.region(v) for v in live):
            self._pending_arrival = True
            self._settle_due = False
            self._visited = set()
            return
        self._pending_arrival = False
        key = self._key(step)
        if key in self._visited or len(self._visited) >= MAX_SETTLE or reason == "reset":
            self._settle_due = reason == "reset"
        else:
            self._visited.add(key)
            self._settle_due = True

    # --- directives and the gate ---------------------------------------------------------

    def _release(self, statuses: Mapping[str, VehicleStatus]) -> None:
        last = self.coordinator.last
        assert last is not None
        now = self.clock()
        for vid in self._live(statuses):
            status = statuses[vid]
            sent = self._released.get(vid)
            if sent is not None and sent.boot != status.boot:
                del self._released[vid]  # restarted: it flies nothing of ours any more
            outputs = {
                k: int(v) for k, v in last.vehicles[vid].items() if k in self._outputs_of(vid)
            }
            view = last.views[vid]
            sent = self._released.get(vid)
            if sent is not None and sent.values == outputs:
                sent.step = last.step  # the same answer: what it flies is this step's
                if self._holds.pop(vid, None) is not None:
                    self._changed()
                if not self._applied(vid, statuses) and now - sent.sent_at >= self.resend_every:
                    self._send(vid, outputs, view.region, view.behaviors, last, "resend", status)
                continue
            blocker = self._blocker(vid, view.region, statuses)
            if blocker is not None:
                if self._holds.get(vid) != blocker[0]:
                    self._holds[vid] = blocker[0]
                    self._record(
                        "team-hold",
                        {
                            "vehicle": vid,
                            "constraint": blocker[0],
                            "goal": view.region,
                            "step": last.step,
                            "reason": blocker[1],
                        },
                        vehicle=vid,
                    )
                    self._changed()
                continue
            reason = "release" if vid in self._holds else "step"
            if self._holds.pop(vid, None) is not None:
                self._changed()
            self._send(vid, outputs, view.region, view.behaviors, last, reason, status)

    def _outputs_of(self, vehicle: str) -> set[str]:
        member = self.product.member(vehicle)
        return {v.name for v in member.spec.variables if v.owner == "sys"}

    def _send(
        self,
        vehicle: str,
        outputs: dict[str, int],
        region: str | None,
        behaviors: tuple[str, ...],
        step: TeamStep,
        reason: str,
        status: VehicleStatus,
    ) -> None:
        seq = self._seq
        self._seq += 1
        directive = Directive(
            fleet=self.fleet.name,
            vehicle=vehicle,
            sender=self.sender,
            seq=seq,
            ts_ms=int(time.time() * 1000),
            nonce=new_nonce(),
            step=step.step,
            state=step.state,
            values=tuple(sorted(outputs.items())),
            team=self.product.name,
            reason=reason,
            events=tuple(e.kind for e in step.events),
        )
        self.bus.publish(self.keys.directive(vehicle), encode(directive.signed(self.key)))
        previous = self._released.get(vehicle)
        before = previous.region if previous is not None else None
        if previous is not None and reason == "resend":
            before = previous.before
        self._released[vehicle] = _Released(
            dict(outputs), region, behaviors, step.step, seq, self.clock(), status.boot, before
        )
        if reason != "resend" or previous is None:
            self._record(
                "team-directive",
                {
                    "vehicle": vehicle,
                    "step": step.step,
                    "seq": seq,
                    "region": region,
                    "behaviors": list(behaviors),
                    "reason": reason,
                },
                vehicle=vehicle,
            )

    def _applied(self, vehicle: str, statuses: Mapping[str, VehicleStatus]) -> bool:
        """Whether the vehicle's state shows it flies the last directive sent to it."""
        sent = self._released.get(vehicle)
        if sent is None:
            return True
        applied = ((statuses[vehicle].state or {}).get("directive") or {}).get("seq")
        return isinstance(applied, int) and applied >= sent.seq

    def _bound_for(self, vehicle: str, statuses: Mapping[str, VehicleStatus]) -> set[str]:
        """The regions a vehicle may be in now or fly into: where its body is, the goal
        of its last directive and, until it has applied that one, the goal of the one
        before (a lost vehicle: its reservation)."""
        lost = self._lost.get(vehicle)
        if lost is not None:
            return set(lost.regions)
        out: set[str] = set()
        here = self._physical(statuses[vehicle])
        if here is not None:
            out.add(here)
        sent = self._released.get(vehicle)
        if sent is not None:
            if sent.region is not None:
                out.add(sent.region)
            if sent.before is not None and not self._applied(vehicle, statuses):
                out.add(sent.before)
        elif statuses[vehicle].state is not None:
            goal = (statuses[vehicle].state or {}).get("region")
            if goal is not None:
                out.add(str(goal))
        return out

    def _blocker(
        self, vehicle: str, goal: str | None, statuses: Mapping[str, VehicleStatus]
    ) -> tuple[str, str] | None:
        """(constraint, why) when sending ``vehicle`` to ``goal`` now could break a team
        constraint in the continuous world; None when it may go."""
        if goal is None:
            return None
        mine = self._bound_for(vehicle, statuses)
        here = self._physical(statuses[vehicle])
        for c in self.constraints:
            if vehicle not in c.vehicles:
                continue
            if isinstance(c, AtMost | Separation):
                regions = (c.region,) if isinstance(c, AtMost) else c.regions
                limit = c.count if isinstance(c, AtMost) else 1
                if goal not in regions or goal in mine:
                    continue
                others = [
                    u for u in c.vehicles if u != vehicle and goal in self._bound_for(u, statuses)
                ]
                if len(others) >= limit:
                    who = ", ".join(others)
                    lost = [u for u in others if u in self._lost]
                    why = f"{goal} is held by {who}" + (
                        f" ({', '.join(lost)} lost there: reserved)" if lost else ""
                    )
                    return c.name, why
            elif isinstance(c, Coverage):
                if here != c.region or goal == c.region or not self._called(c, statuses):
                    continue
                others = [
                    u
                    for u in c.vehicles
                    if u != vehicle
                    and u not in self._lost
                    and self._physical(statuses[u]) == c.region
                    and self._bound_for(u, statuses) == {c.region}
                ]
                if len(others) < c.count:
                    return c.name, f"{c.region} must stay covered: waiting for a relief"
        return None

    def _called(self, c: Coverage, statuses: Mapping[str, VehicleStatus]) -> bool:
        inputs = self.coordinator.inputs
        return all(inputs.get(f"{v}.{c.play}", 0) == 1 for v in c.vehicles)

    # --- lost vehicles ---------------------------------------------------------------------

    def _watch_links(self, statuses: Mapping[str, VehicleStatus]) -> None:
        now = self.clock()
        for vid in self.vehicles:
            status = statuses[vid]
            if status.state is not None:
                self._seen.add(vid)
            if vid not in self._lost and status.alive is False and vid in self._seen:
                regions = sorted(self._bound_for(vid, statuses))
                self._lost[vid] = _Lost(tuple(regions), now, status.boot)
                self._released.pop(vid, None)
                self._holds.pop(vid, None)
                self._on_lost(vid, tuple(regions))
            elif vid in self._lost and status.alive and status.state is not None:
                lost = self._lost.pop(vid)
                back = self._physical(status) or "?"
                self._record(
                    "team-fallback",
                    {
                        "event": "end",
                        "vehicle": vid,
                        "released": list(lost.regions),
                        "description": f"{vid} is back (in {back}): the reservation of "
                        f"{', '.join(lost.regions) or 'nothing'} is lifted and it follows "
                        "the joint controller again",
                    },
                    vehicle=vid,
                )
                self._alert(
                    "team-found",
                    "info",
                    vid,
                    (),
                    f"{vid} is back (in {back}): it follows the joint controller again"
                    + ("" if self._lost else "; the safe fallback is over"),
                )

    def _on_lost(self, vehicle: str, regions: tuple[str, ...]) -> None:
        held = []
        for c in self.constraints:
            if vehicle not in c.vehicles:
                continue
            if isinstance(c, AtMost) and c.region in regions:
                held.append(f"{c.region} ({c.name})")
            elif isinstance(c, Separation):
                held.extend(f"{r} ({c.name})" for r in c.regions if r in regions)
            elif isinstance(c, Coverage) and c.region in regions:
                held.append(f"the cover of {c.region} ({c.name})")
        relied = [c.name for c in self.constraints if vehicle in c.vehicles]
        holding = f" while holding {', '.join(held)}" if held else ""
        reserved = ", ".join(regions) or "nothing"
        description = (
            f"safe fallback: {reserved} stay reserved for {vehicle} (it may still be "
            f"there), so nobody enters where a team constraint would break; its inputs "
            "are frozen and its outputs no longer sent; the rest of the team runs on"
        )
        message = (
            f"{vehicle} lost{holding}: the coordinator relies on it for "
            f"{', '.join(relied)}. {description[0].upper()}{description[1:]}"
        )
        self._record(
            "team-fallback",
            {
                "event": "start",
                "vehicle": vehicle,
                "reserved": list(regions),
                "held": held,
                "constraints": relied,
                "description": description,
            },
            vehicle=vehicle,
        )
        self._alert("team-lost", "danger", vehicle, tuple(relied), message)

    # --- the constraints' picture -----------------------------------------------------------

    def _observe(self, statuses: Mapping[str, VehicleStatus]) -> None:
        now = self.clock()
        for c in self.constraints:
            if not isinstance(c, Coverage):
                continue
            track = self._coverage[c.name]
            called = self._called(c, statuses)
            inside = self._coverers(c, statuses)
            if not called:
                if track.called_since is not None:
                    track.called_since = None
                    track.reached = False
                    track.uncovered = False
                    self._changed()
                continue
            if track.called_since is None:
                track.called_since = now
                self._changed()
            covered = len(inside) >= c.count
            if covered and not track.reached:
                track.reached = True
                self._changed()
            if track.reached and not covered and not track.uncovered:
                track.uncovered = True
                track.gaps += 1
                lost = [v for v in c.vehicles if v in self._lost]
                why = f" ({', '.join(lost)} lost)" if lost else ""
                self._alert(
                    "team-uncovered",
                    "danger",
                    None,
                    (c.name,),
                    f"{c.name}: {c.region} is not covered{why}",
                )
            elif covered and track.uncovered:
                track.uncovered = False
                self._alert(
                    "team-covered",
                    "info",
                    None,
                    (c.name,),
                    f"{c.name}: {c.region} is covered again by {', '.join(inside)}",
                )

    def _coverers(self, c: Coverage, statuses: Mapping[str, VehicleStatus]) -> list[str]:
        return [
            v
            for v in c.vehicles
            if v not in self._lost and statuses[v].alive and self._physical(statuses[v]) == c.region
        ]

    def status(self) -> dict[str, Any]:
        """The live picture (JSON): the joint controller's step, the fallback, every
        constraint (holders and waiting vehicles of shared regions, coverage), alerts."""
        with self._lock:
            statuses = {s.vehicle: s for s in self.monitor.snapshot() if s.vehicle in self.vehicles}
            last = self.coordinator.last
            constraints: list[dict[str, Any]] = []
            for c in self.constraints:
                item: dict[str, Any] = {"name": c.name, "kind": c.kind, "summary": c.summary()}
                if isinstance(c, AtMost | Separation):
                    regions = (c.region,) if isinstance(c, AtMost) else c.regions
                    item["regions"] = []
                    for region in regions:
                        holders = [
                            v
                            for v in c.vehicles
                            if v not in self._lost and self._physical(statuses[v]) == region
                        ]
                        bound = [
                            v
                            for v in c.vehicles
                            if v not in self._lost
                            and v not in holders
                            and (self._released.get(v) or _NO_RELEASE).region == region
                        ]
                        reserved = [v for v in c.vehicles if region in self._regions_lost(v)]
                        waiting = [
                            v
                            for v, name in self._holds.items()
                            if name == c.name and last is not None and last.region(v) == region
                        ]
                        limit = c.count if isinstance(c, AtMost) else 1
                        item["regions"].append(
                            {
                                "region": region,
                                "holders": holders,
                                "arriving": bound,
                                "reserved": reserved,
                                "waiting": waiting,
                                "limit": limit,
                                "ok": len(holders) + len(reserved) <= limit,
                            }
                        )
                    if isinstance(c, AtMost):
                        item["count"] = c.count
                        item["region"] = c.region
                elif isinstance(c, Coverage):
                    track = self._coverage[c.name]
                    inside = self._coverers(c, statuses)
                    called = track.called_since is not None
                    covered = len(inside) >= c.count
                    if not called:
                        indicator = "not-called"
                    elif covered:
                        indicator = "covered"
                    elif track.reached:
                        indicator = "uncovered"
                    else:
                        indicator = "reaching"
                    item.update(
                        {
                            "region": c.region,
                            "play": c.play,
                            "team": c.team,
                            "count": c.count,
                            "called": called,
                            "covered": covered,
                            "covered_by": inside,
                            "indicator": indicator,
                            "gaps": track.gaps,
                            "waiting": [v for v, n in self._holds.items() if n == c.name],
                        }
                    )
                constraints.append(item)
            return {
                "team": self.product.name,
                "vehicles": list(self.vehicles),
                "step": last.step if last is not None else None,
                "state": last.state if last is not None else None,
                "started": last is not None,
                "joint_fallback": bool(last is not None and last.in_fallback),
                "fallback": bool(self._lost),
                "lost": {v: list(x.regions) for v, x in self._lost.items()},
                "holds": dict(self._holds),
                "constraints": constraints,
                "alerts": list(self._status.alerts),
                "version": self._status.version,
            }

    def _regions_lost(self, vehicle: str) -> tuple[str, ...]:
        lost = self._lost.get(vehicle)
        return lost.regions if lost is not None else ()

    # --- log ------------------------------------------------------------------------------

    def _write_step(self, kind: str, step: TeamStep, reason: str) -> None:
        inputs = {n: int(step.values[n]) for n in self._inputs_order}
        data = {
            "step": step.step,
            "reason": reason,
            "inputs": inputs,
            "state": step.state,
            "values": dict(step.values),
            "regions": {v: view.region for v, view in step.views.items()},
            "events": [[e.kind, e.describe()] for e in step.events],
        }
        self._record(kind, data, step=step.step)


_NO_RELEASE = _Released({}, None, (), -1, -1, 0.0, None, None)


def render_team(status: Mapping[str, Any]) -> str:
    """The team lines of the status table (``playcall fleet``)."""
    lines = []
    if status.get("mode") == "contracts":
        head = f"team {status['team']}: contracts of {', '.join(status['vehicles'])}"
    else:
        head = f"team {status['team']}: joint controller of {', '.join(status['vehicles'])}"
    if status.get("step") is not None:
        head += f", step {status['step']}"
    if status.get("joint_fallback"):
        head += " [JOINT FALLBACK]"
    if status.get("fallback"):
        lost = "; ".join(
            f"{v} lost, {', '.join(r) or '-'} reserved" for v, r in status["lost"].items()
        )
        head += f" [SAFE FALLBACK: {lost}]"
    lines.append(head)
    for c in status["constraints"]:
        if c["kind"] in ("at_most", "separation"):
            parts = []
            for r in c["regions"]:
                who = ", ".join(r["holders"]) or "nobody"
                text = f"{r['region']} held by {who}"
                if r["reserved"]:
                    text += f", reserved for {', '.join(r['reserved'])} (lost)"
                if r["arriving"]:
                    verb = "has the token" if status.get("mode") == "contracts" else "arriving"
                    text += f", {', '.join(r['arriving'])} {verb}"
                if r["waiting"]:
                    text += f", {', '.join(r['waiting'])} waiting"
                if not r["ok"]:
                    text += " BROKEN"
                parts.append(text)
            lines.append(f"  {c['name']}: {'; '.join(parts)}")
        elif c["kind"] == "coverage":
            indicator = c["indicator"]
            if indicator == "covered":
                text = f"{c['region']} covered by {', '.join(c['covered_by'])}"
            elif indicator == "reaching":
                text = f"{c['region']} not yet covered ({c['play']} called: reaching it)"
            elif indicator == "uncovered":
                text = f"{c['region']} NOT COVERED"
            else:
                text = f"{c['region']}: {c['play']} not called"
            if c["waiting"]:
                text += f"; {', '.join(c['waiting'])} waiting for a relief"
            lines.append(f"  {c['name']}: {text}")
        elif c["kind"] == "guarantee":
            lines.append(f"  {c['name']}: a guarantee of the joint controller")
        else:
            lines.append(f"  {c['name']}: an assumption about the environment")
    return "\n".join(lines) + "\n"
