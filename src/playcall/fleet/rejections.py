"""Rejected messages, logged at a bounded rate (docs/fleet.md, "Rejections").

A flood of garbage or forged messages on the bus must not grow the mission log by one
row per message. :class:`RejectionLog` aggregates rejections per (claimed sender,
reason): the first rejection of a pair is written at once (``count`` 1, with the
message's key, detail and first bytes); later ones are counted, and at most one
summary row per pair every :data:`INTERVAL_S` seconds carries their ``count`` (and the
last one's detail), so the counts of a pair's rows add up to its rejections. At most
:data:`MAX_PAIRS` pairs are followed at once; rejections of further senders are counted
under the sender :data:`OTHER_SENDER` (the claimed sender is whatever the message says,
so a flood with a new sender in every message still writes a bounded number of rows).

The writer calls :meth:`RejectionLog.flush_due` now and then (a vehicle agent at every
tick, the operator's monitor at every state it receives) and :meth:`RejectionLog.flush`
when it stops, so that no count is left unwritten.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

INTERVAL_S = 5.0
"""Seconds between two rows of one (sender, reason) pair, at least."""

MAX_PAIRS = 64
"""(sender, reason) pairs followed at once; the others are counted under
:data:`OTHER_SENDER`."""

OTHER_SENDER = "*"


@dataclass(slots=True)
class _Pair:
    last_row: float  # monotonic time of the pair's last row
    pending: int = 0  # rejections not yet written
    first_ms: int = 0  # wall clock of the first pending rejection
    last_ms: int = 0
    example: dict[str, Any] = field(default_factory=dict)


class RejectionLog:
    """See the module docstring. ``write(data)`` writes one ``rejected`` record; it is
    called outside the lock (from the thread that reports or flushes)."""

    def __init__(
        self,
        write: Callable[[dict[str, Any]], None],
        *,
        interval: float = INTERVAL_S,
        max_pairs: int = MAX_PAIRS,
        clock: Callable[[], float] = time.monotonic,
        wall: Callable[[], float] = time.time,
    ) -> None:
        self._write = write
        self.interval = interval
        self.max_pairs = max_pairs
        self.clock = clock
        self.wall = wall
        self._lock = threading.Lock()
        self._pairs: dict[tuple[str, str], _Pair] = {}
        self.total = 0
        self.rows = 0

    def add(self, sender: str, reason: str, fields: Mapping[str, Any]) -> None:
        """Count one rejection of ``reason`` from ``sender``; ``fields`` describe the
        message (channel, key, detail, message). Writes a row when the pair is new or its
        interval has passed."""
        now = self.clock()
        ms = int(self.wall() * 1000)
        rows: list[dict[str, Any]] = []
        with self._lock:
            self.total += 1
            pair = self._pairs.get((sender, reason))
            if pair is None and len(self._pairs) >= self.max_pairs:
                self._forget_idle(now)
                if len(self._pairs) >= self.max_pairs:
                    sender = OTHER_SENDER
                    pair = self._pairs.get((sender, reason))
            if pair is None:
                self._pairs[(sender, reason)] = _Pair(last_row=now)
                rows.append({**fields, "reason": reason, "sender": sender, "count": 1})
            else:
                if pair.pending == 0:
                    pair.first_ms = ms
                pair.pending += 1
                pair.last_ms = ms
                pair.example = dict(fields)
                if now - pair.last_row >= self.interval:
                    rows.append(self._summary(sender, reason, pair, now))
            self.rows += len(rows)
        for row in rows:
            self._write(row)

    def flush_due(self) -> None:
        """Write the summary of every pair whose interval has passed."""
        self._flush(everything=False)

    def flush(self) -> None:
        """Write every pending count (the writer stops)."""
        self._flush(everything=True)

    @property
    def pending(self) -> int:
        with self._lock:
            return sum(p.pending for p in self._pairs.values())

    def _flush(self, *, everything: bool) -> None:
        now = self.clock()
        with self._lock:
            rows = [
                self._summary(sender, reason, pair, now)
                for (sender, reason), pair in self._pairs.items()
                if pair.pending and (everything or now - pair.last_row >= self.interval)
            ]
            self.rows += len(rows)
        for row in rows:
            self._write(row)

    def _summary(self, sender: str, reason: str, pair: _Pair, now: float) -> dict[str, Any]:
        row = {
            **pair.example,
            "reason": reason,
            "sender": sender,
            "count": pair.pending,
            "summary": True,
            "first_ms": pair.first_ms,
            "last_ms": pair.last_ms,
        }
        pair.pending = 0
        pair.last_row = now
        pair.example = {}
        return row

    def _forget_idle(self, now: float) -> None:
        """Drop the pairs with nothing pending whose interval has passed (a new row for
        them later keeps the rate)."""
        for ident in [
            k for k, p in self._pairs.items() if not p.pending and now - p.last_row >= self.interval
        ]:
            del self._pairs[ident]


__all__ = ["INTERVAL_S", "MAX_PAIRS", "OTHER_SENDER", "RejectionLog"]
