"""The message bus the agents and the operator share, and its in-process implementation.

:class:`Bus` is what an agent needs of Zenoh: publish and subscribe on key expressions,
liveliness tokens (declared by a participant, gone when it closes or dies) and a
queryable answering the current value of a key. :class:`EmbeddedBus` implements it in
one process with the same semantics (:class:`EmbeddedNetwork` is the shared medium);
:class:`~playcall.fleet.zenohbus.ZenohBus` implements it over Zenoh. Agents do not know
which one they have.

Key expressions follow Zenoh: ``/``-separated chunks, ``*`` matches one chunk and
``**`` any number of chunks (also none).

Callbacks run on a thread of the bus (Zenoh's, or the publisher's for the embedded
bus); they must be quick and must not block: the agent and the monitor only queue or
record what they receive.
"""

from __future__ import annotations

import itertools
import threading
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache, lru_cache
from typing import Protocol

Callback = Callable[[str, bytes], None]
TokenCallback = Callable[[str, bool], None]
QueryHandler = Callable[[str], bytes | None]


class Handle(Protocol):
    def close(self) -> None: ...


class Bus(Protocol):
    """A participant's connection to the fleet's messages."""

    def publish(self, key: str, payload: bytes) -> None: ...

    def subscribe(self, key_expr: str, callback: Callback) -> Handle: ...

    def declare_token(self, key: str) -> Handle:
        """A liveliness token: present while this participant lives."""
        ...

    def watch_tokens(self, key_expr: str, callback: TokenCallback) -> Handle:
        """Call ``callback(key, alive)`` for every token present now (alive True) and
        for every later appearance and disappearance."""
        ...

    def tokens(self, key_expr: str, timeout: float = 1.0) -> list[str]:
        """The keys of the liveliness tokens present now that match ``key_expr``."""
        ...

    def declare_queryable(self, key: str, handler: QueryHandler) -> Handle:
        """Answer queries matching ``key`` with ``handler(key)`` (None: no answer)."""
        ...

    def query(self, key_expr: str, timeout: float = 1.0) -> list[tuple[str, bytes]]:
        """The answers of every queryable matching ``key_expr`` (within ``timeout``)."""
        ...

    def close(self) -> None: ...


@lru_cache(maxsize=4096)
def matches(expr: str, key: str) -> bool:
    """Whether the key expression ``expr`` matches the concrete key ``key``."""
    pattern = expr.split("/")
    chunks = key.split("/")

    @cache
    def match(i: int, j: int) -> bool:
        if i == len(pattern):
            return j == len(chunks)
        if pattern[i] == "**":
            return any(match(i + 1, k) for k in range(j, len(chunks) + 1))
        if j == len(chunks):
            return False
        if pattern[i] == "*" or pattern[i] == chunks[j]:
            return match(i + 1, j + 1)
        return False

    return match(0, 0)


# --- the in-process implementation ---------------------------------------------------


@dataclass(frozen=True, slots=True)
class _Entry:
    ident: int
    owner: int
    expr: str


class EmbeddedNetwork:
    """The medium of embedded buses: every bus attached to one network sees the others."""

    def __init__(self) -> None:
        self._lock = threading.RLock()
        self._ids = itertools.count(1)
        self._subs: dict[int, tuple[_Entry, Callback]] = {}
        # subscriptions by key for those without wildcards (most), the others in a list
        self._exact: dict[str, dict[int, Callback]] = {}
        self._wild: dict[int, tuple[_Entry, Callback]] = {}
        self._watchers: dict[int, tuple[_Entry, TokenCallback]] = {}
        self._queryables: dict[int, tuple[_Entry, QueryHandler]] = {}
        self._tokens: dict[int, _Entry] = {}

    def bus(self) -> EmbeddedBus:
        return EmbeddedBus(self)

    def _next(self) -> int:
        return next(self._ids)

    # --- operations (called by the buses) ------------------------------------------

    def publish(self, key: str, payload: bytes) -> None:
        with self._lock:
            targets = list(self._exact.get(key, {}).values())
            targets += [cb for entry, cb in self._wild.values() if matches(entry.expr, key)]
        for callback in targets:
            callback(key, payload)

    def subscribe(self, owner: int, expr: str, callback: Callback) -> int:
        ident = self._next()
        entry = _Entry(ident, owner, expr)
        with self._lock:
            self._subs[ident] = (entry, callback)
            if "*" in expr:
                self._wild[ident] = (entry, callback)
            else:
                self._exact.setdefault(expr, {})[ident] = callback
        return ident

    def _drop_subscription(self, ident: int) -> None:
        found = self._subs.pop(ident, None)
        if found is None:
            return
        self._wild.pop(ident, None)
        exact = self._exact.get(found[0].expr)
        if exact is not None:
            exact.pop(ident, None)
            if not exact:
                del self._exact[found[0].expr]

    def declare_token(self, owner: int, key: str) -> int:
        ident = self._next()
        with self._lock:
            self._tokens[ident] = _Entry(ident, owner, key)
            watchers = [cb for e, cb in self._watchers.values() if matches(e.expr, key)]
        for callback in watchers:
            callback(key, True)
        return ident

    def present(self, expr: str) -> list[str]:
        with self._lock:
            return sorted({t.expr for t in self._tokens.values() if matches(expr, t.expr)})

    def watch(self, owner: int, expr: str, callback: TokenCallback) -> int:
        ident = self._next()
        with self._lock:
            self._watchers[ident] = (_Entry(ident, owner, expr), callback)
            present = sorted({t.expr for t in self._tokens.values() if matches(expr, t.expr)})
        for key in present:
            callback(key, True)
        return ident

    def declare_queryable(self, owner: int, key: str, handler: QueryHandler) -> int:
        ident = self._next()
        with self._lock:
            self._queryables[ident] = (_Entry(ident, owner, key), handler)
        return ident

    def query(self, expr: str) -> list[tuple[str, bytes]]:
        with self._lock:
            handlers = [(e.expr, h) for e, h in self._queryables.values() if matches(expr, e.expr)]
        out: list[tuple[str, bytes]] = []
        for key, handler in handlers:
            answer = handler(key)
            if answer is not None:
                out.append((key, answer))
        return out

    def undeclare(self, ident: int) -> None:
        gone: _Entry | None = None
        with self._lock:
            self._drop_subscription(ident)
            self._watchers.pop(ident, None)
            self._queryables.pop(ident, None)
            gone = self._tokens.pop(ident, None)
        if gone is not None:
            self._token_gone(gone.expr)

    def _token_gone(self, key: str) -> None:
        with self._lock:
            still = any(t.expr == key for t in self._tokens.values())
            watchers = [cb for e, cb in self._watchers.values() if matches(e.expr, key)]
        if not still:
            for callback in watchers:
                callback(key, False)

    def detach(self, owner: int) -> None:
        """Drop everything a bus declared (its tokens disappear for the watchers)."""
        with self._lock:
            mine = [
                i
                for table in (self._subs, self._watchers, self._queryables)
                for i, (e, _) in table.items()
                if e.owner == owner
            ]
            for ident in mine:
                self._drop_subscription(ident)
                self._watchers.pop(ident, None)
                self._queryables.pop(ident, None)
            tokens = [i for i, e in self._tokens.items() if e.owner == owner]
            gone = [self._tokens.pop(i).expr for i in tokens]
        for key in gone:
            self._token_gone(key)


class _EmbeddedHandle:
    def __init__(self, network: EmbeddedNetwork, ident: int) -> None:
        self._network = network
        self._ident = ident

    def close(self) -> None:
        self._network.undeclare(self._ident)


class BusClosed(RuntimeError):
    """An operation on a closed bus."""


class EmbeddedBus:
    """One participant of an :class:`EmbeddedNetwork` (see :class:`Bus`)."""

    def __init__(self, network: EmbeddedNetwork) -> None:
        self.network = network
        self._owner = network._next()
        self.closed = False

    def _check(self) -> None:
        if self.closed:
            raise BusClosed("the bus is closed")

    def publish(self, key: str, payload: bytes) -> None:
        self._check()
        self.network.publish(key, payload)

    def subscribe(self, key_expr: str, callback: Callback) -> Handle:
        self._check()
        return _EmbeddedHandle(
            self.network, self.network.subscribe(self._owner, key_expr, callback)
        )

    def declare_token(self, key: str) -> Handle:
        self._check()
        return _EmbeddedHandle(self.network, self.network.declare_token(self._owner, key))

    def watch_tokens(self, key_expr: str, callback: TokenCallback) -> Handle:
        self._check()
        return _EmbeddedHandle(self.network, self.network.watch(self._owner, key_expr, callback))

    def tokens(self, key_expr: str, timeout: float = 1.0) -> list[str]:
        self._check()
        del timeout  # the embedded network knows at once
        return self.network.present(key_expr)

    def declare_queryable(self, key: str, handler: QueryHandler) -> Handle:
        self._check()
        return _EmbeddedHandle(
            self.network, self.network.declare_queryable(self._owner, key, handler)
        )

    def query(self, key_expr: str, timeout: float = 1.0) -> list[tuple[str, bytes]]:
        self._check()
        del timeout  # answers are immediate in-process
        return self.network.query(key_expr)

    def close(self) -> None:
        """Leave the network; this participant's liveliness tokens disappear (the
        embedded equivalent of a process that exits or is killed)."""
        if not self.closed:
            self.closed = True
            self.network.detach(self._owner)


__all__ = ["Bus", "BusClosed", "EmbeddedBus", "EmbeddedNetwork", "Handle", "matches"]
