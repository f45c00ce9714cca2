"""The fleet behind the console: simulated in this process, or reached over Zenoh.

* :class:`EmbeddedBackend` starts the fleet's vehicles in this process (every vehicle's
  body in the continuous simulator, on an in-process bus), optionally faster than real
  time (``time_scale``: simulated seconds per wall-clock second);
* :class:`ZenohBackend` joins a fleet whose vehicles run elsewhere: as the operator (a
  Zenoh peer listening on the fleet's ``zenoh.listen``, where ``playcall vehicle``
  processes connect), or as a client of another operator's peer (``connect``), e.g. a
  ``playcall fleet --zenoh``.

With team ``constraints:`` the backend has ``team``: the team's coordinator where the
console runs the fleet (embedded, or as the Zenoh operator), else the coordinator's
status as published on the bus by the operator that runs it
(:class:`~playcall.fleet.teamfeed.TeamStatusFeed`).

Both give the console a :class:`~playcall.fleet.operator.FleetMonitor` to watch, an
:class:`~playcall.fleet.operator.Operator` to call plays and inject sensor readings
with (holding every operator's key: each signed-in operator's calls are signed with its
own), and the mission log that calls are attributed in.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

from playcall.controller.symbolic import AnyController
from playcall.fleet.agent import ScaledAgent
from playcall.fleet.bus import Bus
from playcall.fleet.messages import new_id
from playcall.fleet.missionlog import MissionLog
from playcall.fleet.model import Fleet, FleetError
from playcall.fleet.operator import FleetMonitor, Operator
from playcall.fleet.runner import EmbeddedFleet
from playcall.fleet.teamfeed import TeamStatusFeed
from playcall.fleet.teamrun import TeamRuntime, TeamView

MIN_STATE_RATE = 5.0
"""State messages per second at least, in the embedded fleet (for smooth motion)."""

MAX_TIME_SCALE = 50.0


class ConsoleBackend:
    """What the console needs of a fleet (see the module docstring)."""

    mode: str = "embedded"
    fleet: Fleet
    key: bytes
    monitor: FleetMonitor
    operator: Operator
    log: MissionLog | None
    time_scale: float = 1.0
    team: TeamView | None = None  # the team's coordinator or its status (with constraints)

    def __init__(
        self, fleet: Fleet, key: bytes, operator_keys: Mapping[str, bytes] | None = None
    ) -> None:
        self.fleet = fleet
        self.key = key
        # every operator's key, name -> key (the fleet key as "operator" without a list)
        self.operator_keys: dict[str, bytes] = (
            dict(operator_keys) if operator_keys is not None else fleet.operator_keys(key)
        )
        self.default_operator = next(iter(self.operator_keys))
        self.sender = new_id("console-")
        self.started = time.monotonic()
        self._send_lock = threading.Lock()

    def _make_operator(self, bus: Bus) -> Operator:
        # No log: the console writes its own, attributed, call-sent records.
        name = self.default_operator
        return Operator(
            self.fleet,
            bus,
            key=self.operator_keys[name],
            name=name,
            credentials=self.operator_keys,
            sender=self.sender,
            log=None,
        )

    @property
    def send_lock(self) -> threading.Lock:
        """Held while a call or an injection is made and sent: a vehicle accepts one
        sender's messages in order only."""
        return self._send_lock

    def mission_time(self) -> float:
        """Seconds of mission (simulated) time since the console started."""
        return (time.monotonic() - self.started) * self.time_scale

    def start(self) -> ConsoleBackend:
        raise NotImplementedError

    def close(self) -> None:
        raise NotImplementedError

    def describe(self) -> str:
        raise NotImplementedError

    def wait_ready(self, timeout: float) -> bool:
        """Wait until every vehicle has been seen (up and with a state)."""
        return self.monitor.wait_until(
            lambda m: all(s.alive and s.state is not None for s in m.snapshot()), timeout
        )


class EmbeddedBackend(ConsoleBackend):
    """The fleet's vehicles simulated in this process (see the module docstring)."""

    mode = "embedded"

    def __init__(
        self,
        fleet: Fleet,
        *,
        key: bytes | None = None,
        log_path: str | Path | None = None,
        controllers: Mapping[str, AnyController] | None = None,
        time_scale: float = 1.0,
        state_rate: float | None = None,
        operator_keys: Mapping[str, bytes] | None = None,
        team_mode: str | None = None,
    ) -> None:
        if not 0 < time_scale <= MAX_TIME_SCALE:
            raise FleetError(f"the time scale must be in (0, {MAX_TIME_SCALE:g}]; got {time_scale}")
        for spec in fleet.vehicles:
            if spec.start is None or fleet.playbook_of(spec.id) is None:
                raise FleetError(
                    f"vehicle {spec.id} cannot be simulated: the fleet file must give its "
                    "playbook and a start position (or use --zenoh for real vehicles)"
                )
        super().__init__(fleet, key if key is not None else fleet.key(), operator_keys)
        self.time_scale = time_scale
        rate = state_rate if state_rate is not None else max(fleet.state_rate, MIN_STATE_RATE)
        self.runner = EmbeddedFleet(
            fleet,
            agent_class=ScaledAgent,
            key=self.key,
            log_path=log_path,
            controllers=controllers,
            state_rate=rate,
            time_scale=time_scale,
            operator_keys=self.operator_keys,
            team_mode=team_mode,
        )
        self.log = self.runner.log
        self.monitor = self.runner.monitor
        self.team = self.runner.team
        self.operator = self._make_operator(self.runner.bus)

    def start(self) -> EmbeddedBackend:
        self.started = time.monotonic()
        self.runner.start()
        return self

    def close(self) -> None:
        self.runner.close()

    def describe(self) -> str:
        scale = f", time x{self.time_scale:g}" if self.time_scale != 1 else ""
        return f"embedded: {len(self.fleet.vehicles)} simulated vehicles in this process{scale}"


class ZenohBackend(ConsoleBackend):
    """Vehicles elsewhere, over Zenoh (see the module docstring)."""

    mode = "zenoh"

    def __init__(
        self,
        fleet: Fleet,
        *,
        key: bytes | None = None,
        log_path: str | Path | None = None,
        connect: Sequence[str] | None = None,
        listen: Sequence[str] | None = None,
        operator_keys: Mapping[str, bytes] | None = None,
        team_mode: str | None = None,
    ) -> None:
        from playcall.fleet.contractrun import ContractsRuntime, fleet_team_mode
        from playcall.fleet.zenohbus import ZenohBus, mesh

        super().__init__(fleet, key if key is not None else fleet.key(), operator_keys)
        mode = fleet_team_mode(fleet, team_mode)[0] if fleet.constraints else None
        settings = fleet.zenoh
        if mode == "contracts":  # the vehicles hear each other: gossip (fleet.zenohbus)
            settings, _ = mesh(settings, "operator", None)
        self.connect = tuple(connect) if connect else ()
        if self.connect:
            self.role = "tool"
            self.endpoints = self.connect
            bus = ZenohBus.open(settings, "tool", connect=self.connect)
        else:
            self.role = "operator"
            self.endpoints = tuple(listen) if listen else fleet.zenoh.listen
            bus = ZenohBus.open(settings, "operator", listen=self.endpoints)
        self.bus = bus
        self.log = MissionLog(log_path, synchronous=fleet.log.synchronous) if log_path else None
        self.monitor = FleetMonitor(
            fleet, bus, key=self.key, log=self.log, record_feed=self.log is not None
        )
        self.operator = self._make_operator(bus)
        # as the fleet's operator the console directs a constrained team; joined to
        # another operator's fleet, that operator does and publishes its status
        if self.role == "operator" and mode == "contracts":
            # the vehicles run their own contract controllers: the console only watches
            self.team = ContractsRuntime(fleet, bus, self.monitor, key=self.key, log=self.log)
        elif self.role == "operator" and fleet.constraints:
            self.team = TeamRuntime(fleet, bus, self.monitor, key=self.key, log=self.log)
        elif fleet.constraints:
            self.team = TeamStatusFeed(fleet, bus, self.monitor, key=self.key)

    def start(self) -> ZenohBackend:
        self.started = time.monotonic()
        self.monitor.start()
        if self.team is not None:
            self.team.start()
        self.monitor.refresh(timeout=1.0)
        return self

    def close(self) -> None:
        if self.team is not None:
            self.team.close()
        self.monitor.close()
        self.bus.close()
        if self.log is not None:
            self.log.close()

    def describe(self) -> str:
        how = "connected to" if self.role == "tool" else "listening on"
        return f"zenoh: {how} {', '.join(self.endpoints)}"


__all__ = [
    "ConsoleBackend",
    "EmbeddedBackend",
    "ScaledAgent",
    "ZenohBackend",
]
