"""A team coordinator's status as heard on the bus, for a station that does not run the
coordinator (a console joined to another operator's fleet with ``--connect``; docs/team.md,
"In the fleet"). The coordinator (:class:`~playcall.fleet.teamrun.TeamRuntime`) publishes
it; :class:`TeamStatusFeed` takes it, with the same interface
(:class:`~playcall.fleet.teamrun.TeamView`)."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

from playcall.fleet.bus import Bus, Handle
from playcall.fleet.directed import directed_vehicles
from playcall.fleet.messages import Keys, Rejected, decode, parse_team_status, verify
from playcall.fleet.model import Fleet
from playcall.fleet.operator import FleetMonitor
from playcall.fleet.teamrun import STATUS_STALE_S
from playcall.team.model import TeamConstraint


class TeamStatusFeed:
    """A team coordinator's status as a station that does not run it hears it on the bus
    (a console joined to another operator's fleet with ``--connect``).

    It subscribes to ``playcall/<fleet>/team/status`` and asks the coordinator's
    queryable there once at :meth:`start`. A message is taken when it is authentic
    (signed with the fleet key), well formed, of this fleet and fresh (within the
    fleet's ``security.window_s``); anything else is rejected and counted like any
    message the operator's monitor rejects (``FleetMonitor.rejected`` and ``rejected``
    records of its mission log, channel ``team-status``). An older status of the same
    coordinator (a late query answer) is dropped silently. :meth:`status` is the last
    status taken, with ``remote`` (who sent it, when, whether it is stale: nothing heard
    for :data:`STATUS_STALE_S`), or a placeholder naming the fleet file's constraints
    until one arrives; :attr:`alerts` are the coordinator's alerts heard so far. Same
    interface as :class:`TeamRuntime` for the console (:class:`TeamView`)."""

    def __init__(
        self,
        fleet: Fleet,
        bus: Bus,
        monitor: FleetMonitor,
        *,
        key: bytes,
        query_timeout: float = 1.0,
        clock: Callable[[], float] = time.monotonic,
        wall: Callable[[], float] = time.time,
    ) -> None:
        self.fleet = fleet
        self.bus = bus
        self.monitor = monitor
        self.key = key
        self.keys = Keys(fleet.name)
        self.query_timeout = query_timeout
        self.clock = clock
        self.wall = wall
        self.vehicles = directed_vehicles(fleet)
        self.constraints: tuple[TeamConstraint, ...] = fleet.constraints
        self.window_ms = int(fleet.security.window_s * 1000)
        self.received = 0
        self.rejected: dict[str, int] = {}
        self._lock = threading.Lock()
        self._status: dict[str, Any] | None = None
        self._sender: str | None = None
        self._seq = -1
        self._ts_ms = -1
        self._heard_at: float | None = None
        self._last_alert: dict[str, int] = {}
        self._alerts: list[dict[str, Any]] = []
        self._listeners: list[Callable[[dict[str, Any] | None], None]] = []
        self._handle: Handle | None = None

    def start(self) -> TeamStatusFeed:
        self._handle = self.bus.subscribe(self.keys.team_status, self._on_message)
        for key, payload in self.bus.query(self.keys.team_status, timeout=self.query_timeout):
            self._on_message(key, payload)
        return self

    def close(self) -> None:
        if self._handle is not None:
            self._handle.close()
            self._handle = None

    def on_change(self, listener: Callable[[dict[str, Any] | None], None]) -> None:
        """``listener(alert)`` after every status taken (once per new alert it brings,
        else with None), on a bus thread."""
        self._listeners.append(listener)

    @property
    def alerts(self) -> list[dict[str, Any]]:
        with self._lock:
            return list(self._alerts)

    def _reject(self, reason: str, key: str, detail: str) -> None:
        with self._lock:
            self.rejected[reason] = self.rejected.get(reason, 0) + 1
        self.monitor.reject(reason, key, detail, channel="team-status")
        for listener in list(self._listeners):
            listener(None)

    def _on_message(self, key: str, payload: bytes) -> None:
        try:
            data = decode(payload)
            verify(self.key, data)
            message = parse_team_status(data)
        except Rejected as rejected:
            self._reject(rejected.reason, key, rejected.detail)
            return
        if message.fleet != self.fleet.name:
            self._reject("wrong-fleet", key, f"a status of fleet {message.fleet}")
            return
        now_ms = int(self.wall() * 1000)
        if abs(now_ms - message.ts_ms) > self.window_ms:
            ahead = now_ms - message.ts_ms
            self._reject("stale", key, f"timestamp {message.ts_ms} is {ahead} ms from now")
            return
        new: list[dict[str, Any]] = []
        with self._lock:
            if message.sender == self._sender:
                if message.seq <= self._seq:
                    return  # older than the status we have (a late query answer)
            elif message.ts_ms < self._ts_ms:
                return  # an earlier coordinator's, sent before the one we follow
            self._sender, self._seq, self._ts_ms = message.sender, message.seq, message.ts_ms
            self._heard_at = self.clock()
            self._status = message.status
            self.received += 1
            last = self._last_alert.get(message.sender, -1)
            for alert in message.status["alerts"]:
                if alert["id"] > last:
                    new.append(dict(alert))
                    last = alert["id"]
            self._last_alert[message.sender] = last
            self._alerts.extend(new)
            del self._alerts[:-200]
        for listener in list(self._listeners):
            for alert in new:
                listener(alert)
            if not new:
                listener(None)

    def status(self) -> dict[str, Any]:
        """The last status heard (see the class docstring)."""
        with self._lock:
            heard = self._heard_at
            remote = {
                "received": self._status is not None,
                "coordinator": self._sender,
                "messages": self.received,
                "ts_ms": self._ts_ms if self._status is not None else None,
                "stale": heard is not None and self.clock() - heard > STATUS_STALE_S,
                "rejected": dict(self.rejected),
            }
            if self._status is not None:
                return {**self._status, "alerts": list(self._alerts), "remote": remote}
        return {
            "team": f"{self.fleet.name}/team",
            "vehicles": list(self.vehicles),
            "step": None,
            "state": None,
            "started": False,
            "joint_fallback": False,
            "fallback": False,
            "lost": {},
            "holds": {},
            "constraints": [
                {"name": c.name, "kind": c.kind, "summary": c.summary()} for c in self.constraints
            ],
            "alerts": [],
            "version": 0,
            "remote": remote,
        }


__all__ = ["TeamStatusFeed"]
