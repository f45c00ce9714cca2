"""Who may do what in the console: operators and observers.

An *operator* signs in with the fleet's operator key (compared in constant time) and
may call plays and inject faults; an *observer* (signed in as one, or not signed in at
all) sees everything and may do nothing. A sign-in gives a random session token, sent
back as an HttpOnly, SameSite=Strict cookie and usable as ``Authorization: Bearer``.
Only a SHA-256 of each token is kept, in memory: restarting the console signs everybody
out. Repeated wrong keys from one address are slowed down (:data:`MAX_FAILURES` per
:data:`FAILURE_WINDOW_S`, then 429).
"""

from __future__ import annotations

import hashlib
import hmac
import secrets
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, TypeAlias

Role: TypeAlias = Literal["operator", "observer"]
ROLES: tuple[Role, ...] = ("operator", "observer")

COOKIE = "playcall_console"
SESSION_TTL_S = 12 * 3600.0
MAX_SESSIONS = 1000
MAX_FAILURES = 5
FAILURE_WINDOW_S = 60.0
MAX_NAME = 64


class AuthError(Exception):
    def __init__(self, status: int, message: str) -> None:
        super().__init__(message)
        self.status = status
        self.message = message


@dataclass(frozen=True, slots=True)
class Session:
    name: str
    role: Role
    remote: str
    created: float
    expires: float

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


class Sessions:
    """The signed-in sessions (see the module docstring)."""

    def __init__(
        self,
        key: bytes,
        *,
        ttl: float = SESSION_TTL_S,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self._key = key
        self.ttl = ttl
        self.clock = clock
        self._lock = threading.Lock()
        self._sessions: dict[str, Session] = {}
        self._failures: dict[str, deque[float]] = {}

    def check_key(self, candidate: str) -> bool:
        return hmac.compare_digest(candidate.encode("utf-8"), self._key)

    def login(self, role: object, key: object, name: object, remote: str) -> tuple[str, Session]:
        """A new session; raises :class:`AuthError` (400 bad request, 401 wrong key,
        429 too many wrong keys)."""
        if role not in ROLES:
            raise AuthError(400, "role must be 'operator' or 'observer'")
        checked: Role = "operator" if role == "operator" else "observer"
        who = clean_name(name, checked)
        now = self.clock()
        if checked == "operator":
            if not isinstance(key, str) or not key:
                raise AuthError(400, "an operator signs in with the fleet's operator key")
            with self._lock:
                failures = self._failures.setdefault(remote, deque())
                while failures and failures[0] < now - FAILURE_WINDOW_S:
                    failures.popleft()
                if len(failures) >= MAX_FAILURES:
                    raise AuthError(429, "too many wrong keys from this address; wait a minute")
            if not self.check_key(key):
                with self._lock:
                    self._failures.setdefault(remote, deque()).append(now)
                raise AuthError(401, "wrong operator key")
        token = secrets.token_urlsafe(32)
        session = Session(who, checked, remote, now, now + self.ttl)
        with self._lock:
            self._expire(now)
            if len(self._sessions) >= MAX_SESSIONS:
                oldest = min(self._sessions, key=lambda d: self._sessions[d].created)
                del self._sessions[oldest]
            self._sessions[_digest(token)] = session
        return token, session

    def get(self, token: str | None) -> Session | None:
        if not token:
            return None
        with self._lock:
            session = self._sessions.get(_digest(token))
            if session is None:
                return None
            if session.expires <= self.clock():
                del self._sessions[_digest(token)]
                return None
            return session

    def logout(self, token: str | None) -> bool:
        if not token:
            return False
        with self._lock:
            return self._sessions.pop(_digest(token), None) is not None

    def _expire(self, now: float) -> None:
        for digest in [d for d, s in self._sessions.items() if s.expires <= now]:
            del self._sessions[digest]

    def __len__(self) -> int:
        with self._lock:
            return len(self._sessions)


__all__ = ["COOKIE", "ROLES", "AuthError", "Role", "Session", "Sessions", "clean_name"]
