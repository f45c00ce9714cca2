"""The fleet file's ``script`` of play calls, played so that no call is lost.

* **Mission time starts when the fleet is up**: when every vehicle is alive with a state
  (or after ``start_within`` seconds, whichever comes first), not when the runner started
  the agents: on a loaded machine agents can take seconds to come up.
* **A call is sent again until every target acknowledged it** (its state names the call;
  vehicles apply a call ID once, so the repeats are harmless), every ``resend_every``
  seconds, for as long as the fleet runs: a vehicle that comes up late still gets it.
* **A restarted vehicle gets its play back**: when a vehicle's boot changes after it
  acknowledged a scripted call, the runner calls that play on it again (a new call: the
  restarted agent knows the old call ID as spent).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from playcall.fleet.messages import Call
from playcall.fleet.model import Fleet, ScriptCall
from playcall.fleet.operator import FleetMonitor, Operator

__all__ = ["ScriptRunner"]


@dataclass
class _Outstanding:
    call: Call
    members: tuple[str, ...]
    next_send: float
    scripted: ScriptCall | None  # None: a restored play


@dataclass
class ScriptRunner:
    fleet: Fleet
    operator: Operator
    monitor: FleetMonitor
    resend_every: float = 0.5
    start_within: float = 60.0
    clock: Callable[[], float] = time.monotonic
    started_at: float | None = None
    _pending: list[ScriptCall] = field(default_factory=list)
    _outstanding: list[_Outstanding] = field(default_factory=list)
    _plays: dict[str, tuple[str | None, str | None]] = field(default_factory=dict)
    _created: float = 0.0

    def __post_init__(self) -> None:
        self._pending = sorted(self.fleet.script, key=lambda c: c.at)
        self._created = self.clock()

    @property
    def mission_time(self) -> float | None:
        """Seconds since the fleet came up (None before)."""
        return None if self.started_at is None else self.clock() - self.started_at

    def _fleet_up(self) -> bool:
        return all(s.alive and s.state is not None for s in self.monitor.snapshot())

    def tick(self) -> list[ScriptCall]:
        """Send what is due, resend what is not acknowledged, restore restarted vehicles'
        plays; returns the scripted calls sent for the first time."""
        now = self.clock()
        if self.started_at is None:
            if not self._fleet_up() and now - self._created < self.start_within:
                return []
            self.started_at = now
        elapsed = now - self.started_at
        first: list[ScriptCall] = []
        while self._pending and self._pending[0].at <= elapsed:
            item = self._pending.pop(0)
            call = self.operator.call(item.play, vehicle=item.vehicle, team=item.team)
            members = self.operator.members(call)
            self._outstanding.append(_Outstanding(call, members, now + self.resend_every, item))
            for member in members:  # a newer call replaces an older one not yet applied
                self._forget(member, keep=call)
            first.append(item)
        self._restore(now)
        still: list[_Outstanding] = []
        for entry in self._outstanding:
            acked = self.monitor.acknowledged(entry.call, entry.members)
            for member, done in acked.items():
                if done:
                    boot = self.monitor.status(member).boot
                    self._plays[member] = (entry.call.play, boot)
            if all(acked.values()):
                continue
            if now >= entry.next_send:
                self.operator.send(entry.call)
                entry.next_send = now + self.resend_every
            still.append(entry)
        self._outstanding = still
        return first

    def _forget(self, member: str, *, keep: Call) -> None:
        """Stop resending older calls to ``member``: applied after ``keep`` they would
        undo it."""
        for entry in self._outstanding:
            if entry.call is not keep:
                entry.members = tuple(m for m in entry.members if m != member)
        self._outstanding = [e for e in self._outstanding if e.members]

    def _restore(self, now: float) -> None:
        for member, (play, boot) in list(self._plays.items()):
            status = self.monitor.status(member)
            if play is None or not status.alive or status.state is None or status.boot == boot:
                continue
            if any(member in e.members for e in self._outstanding):
                continue
            call = self.operator.call(play, vehicle=member)
            self._outstanding.append(_Outstanding(call, (member,), now + self.resend_every, None))
            self._plays[member] = (play, status.boot)

    @property
    def outstanding(self) -> Sequence[str]:
        """The vehicles that have not acknowledged a call sent to them yet."""
        return sorted({m for e in self._outstanding for m in e.members})
