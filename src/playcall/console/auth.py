"""Who may do what in the console: operators and observers.

An *operator* signs in with its name and its key (the fleet file's ``operators:``; a
fleet without that list has one operator, ``operator``, whose key is the fleet's
operator key, and the name given is only a label) and may call plays and inject faults,
each call signed with that operator's key; an *observer* (signed in as one, or not
signed in at all) sees everything and may do nothing. Keys are compared in constant
time. A sign-in gives a random session token, sent back as an HttpOnly, SameSite=Strict
cookie and usable as ``Authorization: Bearer``. Only a SHA-256 of each token is kept,
in memory: restarting the console signs everybody out.

Bounds, so that nobody can sign somebody else out or in:

* operator and observer sessions are kept apart: at most :data:`MAX_OPERATOR_SESSIONS`
  operator sessions (a new one replaces the oldest operator session) and
  :data:`MAX_OBSERVER_SESSIONS` observer sessions (a new one replaces the oldest
  observer session), so observer sign-ins never end an operator's session;
* observer sign-ins are rate-limited per address (:data:`OBSERVER_BURST`, refilled at
  :data:`OBSERVER_RATE` a second) and in all (:data:`OBSERVER_TOTAL_BURST`,
  :data:`OBSERVER_TOTAL_RATE`): 429 with the seconds to wait;
* wrong keys are counted per (operator, address): after :data:`FREE_FAILURES` wrong
  keys in a row that operator is locked out at that address for
  :data:`LOCKOUT_BASE_S` seconds, doubled at every further wrong key up to
  :data:`LOCKOUT_MAX_S` (429 with the seconds to wait); a right key clears the count.
  Guessing one operator's key does not lock out another operator, nor the same operator
  signing in from another address.
"""

from __future__ import annotations

import hashlib
import hmac
import math
import secrets
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Literal, TypeAlias

from playcall.fleet.messages import DEFAULT_OPERATOR

Role: TypeAlias = Literal["operator", "observer"]
ROLES: tuple[Role, ...] = ("operator", "observer")

COOKIE = "playcall_console"
SESSION_TTL_S = 12 * 3600.0
MAX_OPERATOR_SESSIONS = 1000
MAX_OBSERVER_SESSIONS = 500
MAX_SESSIONS = MAX_OPERATOR_SESSIONS + MAX_OBSERVER_SESSIONS
OBSERVER_BURST = 10
OBSERVER_RATE = 10 / 60.0
OBSERVER_TOTAL_BURST = 60
OBSERVER_TOTAL_RATE = 1.0
FREE_FAILURES = 5
LOCKOUT_BASE_S = 2.0
LOCKOUT_MAX_S = 900.0
FAILURE_MEMORY_S = 3600.0
"""A (operator, address) whose last wrong key is this old (and no longer locked) is
forgotten."""
MAX_FAILURE_ENTRIES = 10_000
MAX_NAME = 64


class AuthError(Exception):
    """A refused sign-in: ``status`` 400, 401 or 429 (with ``retry_after`` seconds)."""

    def __init__(self, status: int, message: str, *, retry_after: float | None = None) -> None:
        super().__init__(message)
        self.status = status
        self.message = message
        self.retry_after = retry_after

    @property
    def retry_after_header(self) -> str | None:
        """``Retry-After`` (whole seconds, at least 1), or None."""
        if self.retry_after is None:
            return None
        return str(max(1, math.ceil(self.retry_after)))


@dataclass(frozen=True, slots=True)
class Session:
    """A signed-in user: ``name`` (shown and logged), ``role``, the address it signed in
    from, and for an operator the fleet operator whose key signs its calls."""

    name: str
    role: Role
    remote: str
    created: float
    expires: float
    operator: str | None = None

    @property
    def may_act(self) -> bool:
        return self.role == "operator"

    def to_json(self) -> dict[str, object]:
        return {"name": self.name, "role": self.role, "remote": self.remote}


def _digest(token: str) -> str:
    return hashlib.sha256(token.encode("utf-8")).hexdigest()


def clean_name(name: object, role: Role) -> str:
    if name is None or name == "":
        return role
    if not isinstance(name, str):
        raise AuthError(400, "name must be a string")
    text = " ".join(name.split())
    if not text or len(text) > MAX_NAME or not text.isprintable():
        raise AuthError(400, f"name must be 1 to {MAX_NAME} printable characters")
    return text


class Bucket:
    """A token bucket: ``burst`` tokens, refilled at ``rate`` a second."""

    __slots__ = ("burst", "rate", "stamp", "tokens")

    def __init__(self, burst: float, rate: float, now: float) -> None:
        self.burst = burst
        self.rate = rate
        self.tokens = burst
        self.stamp = now

    def _refill(self, now: float) -> None:
        self.tokens = min(self.burst, self.tokens + (now - self.stamp) * self.rate)
        self.stamp = now

    def wait(self, now: float) -> float:
        """Seconds until a token is there (0: now)."""
        self._refill(now)
        return 0.0 if self.tokens >= 1 else (1 - self.tokens) / self.rate

    def take(self) -> None:
        self.tokens -= 1

    def full(self, now: float) -> bool:
        self._refill(now)
        return self.tokens >= self.burst


@dataclass(slots=True)
class _Failures:
    count: int
    last: float
    locked_until: float


class Sessions:
    """The signed-in sessions (see the module docstring).

    ``keys`` is either the fleet's single operator key (operator
    :data:`~playcall.fleet.messages.DEFAULT_OPERATOR`; the name given at sign-in is a
    label) or the fleet file's operators, name → key (the name given at sign-in says
    which operator signs in)."""

    def __init__(
        self,
        keys: bytes | Mapping[str, bytes],
        *,
        ttl: float = SESSION_TTL_S,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.named = not isinstance(keys, bytes)
        self._keys: dict[str, bytes] = (
            {DEFAULT_OPERATOR: keys} if isinstance(keys, bytes) else dict(keys)
        )
        self.ttl = ttl
        self.clock = clock
        self._lock = threading.Lock()
        self._operators: dict[str, Session] = {}
        self._observers: dict[str, Session] = {}
        self._failures: dict[tuple[str, str], _Failures] = {}
        self._buckets: dict[str, Bucket] = {}
        self._total: Bucket | None = None

    @property
    def operators(self) -> tuple[str, ...]:
        return tuple(self._keys)

    def check_key(self, candidate: str, operator: str = DEFAULT_OPERATOR) -> bool:
        """Whether ``candidate`` is ``operator``'s key (constant time; an unknown
        operator is compared against a dummy key)."""
        known = self._keys.get(operator)
        expected = known if known is not None else secrets.token_bytes(32)
        same = hmac.compare_digest(candidate.encode("utf-8"), expected)
        return same and known is not None

    def login(self, role: object, key: object, name: object, remote: str) -> tuple[str, Session]:
        """A new session; raises :class:`AuthError` (400 bad request, 401 wrong key,
        429 too many wrong keys or observer sign-ins)."""
        if role not in ROLES:
            raise AuthError(400, "role must be 'operator' or 'observer'")
        checked: Role = "operator" if role == "operator" else "observer"
        now = self.clock()
        if checked == "observer":
            who = clean_name(name, checked)
            with self._lock:
                self._admit_observer(remote, now)
            return self._open(Session(who, checked, remote, now, now + self.ttl, None), now)
        if not isinstance(key, str) or not key:
            raise AuthError(
                400,
                "an operator signs in with its name and key (operators: in the fleet file)"
                if self.named
                else "an operator signs in with the fleet's operator key",
            )
        if self.named:
            if name is None or name == "":
                raise AuthError(
                    400, "an operator signs in with its name (as listed under operators:)"
                )
            operator = clean_name(name, checked)
            who = operator
        else:
            operator = DEFAULT_OPERATOR
            who = clean_name(name, checked)
        pair = (operator, remote)
        with self._lock:
            failures = self._failures.get(pair)
            if failures is not None and failures.locked_until > now:
                raise AuthError(
                    429,
                    f"too many wrong keys for {operator} from this address; try again in "
                    f"{math.ceil(failures.locked_until - now)} s",
                    retry_after=failures.locked_until - now,
                )
        if not self.check_key(key, operator):
            with self._lock:
                if operator in self._keys:  # an unknown name can never sign in anyway
                    self._fail(pair, now)
            raise AuthError(
                401,
                "wrong operator key (or no such operator)" if self.named else "wrong operator key",
            )
        with self._lock:
            self._failures.pop(pair, None)
        return self._open(Session(who, checked, remote, now, now + self.ttl, operator), now)

    def _open(self, session: Session, now: float) -> tuple[str, Session]:
        token = secrets.token_urlsafe(32)
        with self._lock:
            self._expire(now)
            table, cap = (
                (self._operators, MAX_OPERATOR_SESSIONS)
                if session.may_act
                else (self._observers, MAX_OBSERVER_SESSIONS)
            )
            while len(table) >= cap:  # dicts keep insertion order: the first is the oldest
                del table[next(iter(table))]
            table[_digest(token)] = session
        return token, session

    def _admit_observer(self, remote: str, now: float) -> None:
        """Take a token of the address's bucket and of the total; 429 when either is
        empty (nothing is taken then)."""
        if self._total is None:
            self._total = Bucket(OBSERVER_TOTAL_BURST, OBSERVER_TOTAL_RATE, now)
        bucket = self._buckets.get(remote)
        if bucket is None:
            if len(self._buckets) >= MAX_FAILURE_ENTRIES:
                for address in [a for a, b in self._buckets.items() if b.full(now)]:
                    del self._buckets[address]
            bucket = self._buckets[remote] = Bucket(OBSERVER_BURST, OBSERVER_RATE, now)
        wait = max(bucket.wait(now), self._total.wait(now))
        if wait > 0:
            raise AuthError(
                429,
                "too many observer sign-ins; observers need not sign in to watch (try again "
                f"in {math.ceil(wait)} s)",
                retry_after=wait,
            )
        bucket.take()
        self._total.take()

    def _fail(self, pair: tuple[str, str], now: float) -> None:
        entry = self._failures.get(pair)
        if entry is None:
            if len(self._failures) >= MAX_FAILURE_ENTRIES:
                self._forget_failures(now)
            entry = self._failures[pair] = _Failures(0, now, now)
        entry.count += 1
        entry.last = now
        if entry.count >= FREE_FAILURES:
            lock = min(LOCKOUT_MAX_S, LOCKOUT_BASE_S * 2.0 ** (entry.count - FREE_FAILURES))
            entry.locked_until = now + lock

    def _forget_failures(self, now: float) -> None:
        stale = [
            p
            for p, f in self._failures.items()
            if f.locked_until <= now and f.last < now - FAILURE_MEMORY_S
        ]
        for pair in stale:
            del self._failures[pair]
        if len(self._failures) >= MAX_FAILURE_ENTRIES:  # still full: the least recent go
            ordered = sorted(self._failures, key=lambda p: self._failures[p].last)
            for pair in ordered[: len(ordered) // 10 + 1]:
                del self._failures[pair]

    def lockout(self, operator: str, remote: str) -> float:
        """Seconds ``operator`` remains locked out at ``remote`` (0: not locked)."""
        with self._lock:
            entry = self._failures.get((operator, remote))
            return 0.0 if entry is None else max(0.0, entry.locked_until - self.clock())

    def get(self, token: str | None) -> Session | None:
        if not token:
            return None
        digest = _digest(token)
        with self._lock:
            for table in (self._operators, self._observers):
                session = table.get(digest)
                if session is None:
                    continue
                if session.expires <= self.clock():
                    del table[digest]
                    return None
                return session
            return None

    def logout(self, token: str | None) -> bool:
        if not token:
            return False
        digest = _digest(token)
        with self._lock:
            return any(t.pop(digest, None) is not None for t in (self._operators, self._observers))

    def _expire(self, now: float) -> None:
        for table in (self._operators, self._observers):
            for digest in [d for d, s in table.items() if s.expires <= now]:
                del table[digest]

    def count(self, role: Role) -> int:
        with self._lock:
            return len(self._operators if role == "operator" else self._observers)

    def __len__(self) -> int:
        with self._lock:
            return len(self._operators) + len(self._observers)


__all__ = [
    "COOKIE",
    "FREE_FAILURES",
    "LOCKOUT_BASE_S",
    "LOCKOUT_MAX_S",
    "MAX_OBSERVER_SESSIONS",
    "MAX_OPERATOR_SESSIONS",
    "MAX_SESSIONS",
    "OBSERVER_BURST",
    "OBSERVER_TOTAL_BURST",
    "ROLES",
    "AuthError",
    "Role",
    "Session",
    "Sessions",
    "clean_name",
]
