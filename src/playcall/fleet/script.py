"""The fleet file's ``script`` of play calls, played so that no call is lost.

* **Mission time starts when the fleet is up**: when every vehicle is alive with a state
  (or after ``start_within`` seconds, whichever comes first), not when the runner started
  the agents: on a loaded machine agents can take seconds to come up.
* **A call is sent again until every target acknowledged it** (its state names the call;
  vehicles apply a call ID once, so the repeats are harmless), every ``resend_every``
  seconds, for as long as the fleet runs: a vehicle that comes up late still gets it.
* **A restarted vehicle gets its play back** (:class:`PlayKeeper`): the play a vehicle
  last ran (its states say which; a state names only applied, so acknowledged, plays),
  whoever called it (the script, `playcall call`, the console), is called on it again
  when it comes back with a new boot and no play (a new call: the restarted agent knows
  the old call ID as spent). A cancelled play is not restored.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from playcall.fleet.messages import Call
from playcall.fleet.model import Fleet, ScriptCall
from playcall.fleet.operator import FleetMonitor, Operator

__all__ = ["PlayKeeper", "ScriptRunner"]


@dataclass
class PlayKeeper:
    """Says which restarted vehicles should get their play back (:meth:`restarted`): the
    monitor keeps, per vehicle, the play of the last state of its previous boot
    (``VehicleStatus.previous_play``), so no state in between is missed."""

    monitor: FleetMonitor
    _restored: set[tuple[str, str | None]] = field(default_factory=set)

    def restarted(self) -> list[tuple[str, str]]:
        """(vehicle, play) for each vehicle back from a restart with no play whose previous
        boot last ran ``play``; each boot is returned once (the caller calls the play)."""
        due: list[tuple[str, str]] = []
        for status in self.monitor.snapshot():
            if not status.alive or status.state is None or status.boots < 2:
                continue
            key = (status.vehicle, status.boot)
            if key in self._restored:
                continue
            self._restored.add(key)
            if status.previous_play is not None and status.play is None:
                due.append((status.vehicle, status.previous_play))
        return due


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
    keeper: PlayKeeper | None = None
    _created: float = 0.0

    def __post_init__(self) -> None:
        self._pending = sorted(self.fleet.script, key=lambda c: c.at)
        self._created = self.clock()
        if self.keeper is None:
            self.keeper = PlayKeeper(self.monitor)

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
        assert self.keeper is not None
        for member, play in self.keeper.restarted():
            if any(member in e.members for e in self._outstanding):
                continue  # a newer call is on its way to it
            call = self.operator.call(play, vehicle=member)
            self._outstanding.append(_Outstanding(call, (member,), now + self.resend_every, None))

    @property
    def outstanding(self) -> Sequence[str]:
        """The vehicles that have not acknowledged a call sent to them yet."""
        return sorted({m for e in self._outstanding for m in e.members})
