"""Key expressions, message schemas and their authentication (docs/fleet.md).

Every message is one JSON object (UTF-8). Authenticated messages carry ``mac``: the
HMAC-SHA256, in lowercase hex, of the *canonical JSON* of the object without ``mac``
(keys sorted, no spaces, UTF-8, no NaN): play calls under the key of the operator they
name (``operator``; the fleet-wide key is operator :data:`DEFAULT_OPERATOR` when the
fleet file lists no ``operators:``), everything else under the fleet key. Each sender
numbers its messages (``seq``, from 0 for every sender ID); play calls and sensor
injections also carry a timestamp (``ts_ms``, milliseconds since the Unix epoch), a
random ``nonce``, and calls a ``call_id``, so that a receiver can drop duplicates,
reordered and replayed messages (:class:`Freshness`).

Why one module of this size: every message type's schema, parser and signing share the
envelope, the limits and the MAC rules; a receiver checks them all the same way.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import secrets
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from playcall.errors import PlaycallError
from playcall.team.model import CONSTRAINT_KINDS

MAX_MESSAGE_BYTES = 65536
MAX_LOG_MESSAGE_BYTES = 64 * 1024 * 1024  # a boot record carries the controller
MAX_NAME = 128
PREFIX = "playcall"
DEFAULT_OPERATOR = "operator"
"""The operator of a fleet without an ``operators:`` list: the fleet-wide key signs its
calls, and a call that names no operator is its."""


# --- key expressions ------------------------------------------------------------------


class Keys:
    """The key expressions of one fleet."""

    def __init__(self, fleet: str) -> None:
        self.fleet = fleet
        self.root = f"{PREFIX}/{fleet}"

    def call(self, vehicle: str) -> str:
        return f"{self.root}/{vehicle}/call"

    def team_call(self, team: str) -> str:
        return f"{self.root}/team/{team}/call"

    def sensors(self, vehicle: str) -> str:
        return f"{self.root}/{vehicle}/sensors"

    def state(self, vehicle: str) -> str:
        return f"{self.root}/{vehicle}/state"

    def tasks(self, vehicle: str) -> str:
        return f"{self.root}/{vehicle}/tasks"

    def alive(self, vehicle: str) -> str:
        return f"{self.root}/{vehicle}/alive"

    def directive(self, vehicle: str) -> str:
        """Where a team's coordinator sends a directed vehicle its part of the joint
        controller's answer (docs/team.md, "In the fleet")."""
        return f"{self.root}/{vehicle}/directive"

    @property
    def team_status(self) -> str:
        """Where a team's coordinator publishes its status (and answers queries for it)."""
        return f"{self.root}/team/status"

    @property
    def log(self) -> str:
        return f"{self.root}/log"

    @property
    def all_states(self) -> str:
        return f"{self.root}/*/state"

    @property
    def all_alive(self) -> str:
        return f"{self.root}/*/alive"

    @property
    def all_tasks(self) -> str:
        return f"{self.root}/*/tasks"

    def vehicle_of(self, key: str) -> str | None:
        """The vehicle of a per-vehicle key (``playcall/<fleet>/<vehicle>/...``)."""
        parts = key.split("/")
        if len(parts) == 4 and parts[0] == PREFIX and parts[1] == self.fleet:
            return parts[2]
        return None


# --- canonical JSON and HMAC --------------------------------------------------------------


def canonical(obj: Mapping[str, Any]) -> bytes:
    """The canonical JSON of ``obj``: sorted keys, no spaces, UTF-8, no NaN."""
    return json.dumps(
        obj, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False
    ).encode("utf-8")


def mac_of(key: bytes, body: Mapping[str, Any]) -> str:
    return hmac.new(key, canonical(body), hashlib.sha256).hexdigest()


def sign(key: bytes, body: Mapping[str, Any]) -> dict[str, Any]:
    """``body`` with its ``mac``."""
    unsigned = {k: v for k, v in body.items() if k != "mac"}
    return {**unsigned, "mac": mac_of(key, unsigned)}


def encode(obj: Mapping[str, Any]) -> bytes:
    return canonical(obj)


def new_nonce() -> str:
    return secrets.token_hex(12)


def new_id(prefix: str = "") -> str:
    return prefix + secrets.token_hex(8)


class Rejected(PlaycallError):
    """A message that is not accepted; ``reason`` is a stable word (docs/fleet.md)."""

    def __init__(self, reason: str, detail: str = "") -> None:
        self.reason = reason
        self.detail = detail
        super().__init__(f"{reason}: {detail}" if detail else reason)


def decode(payload: bytes, *, limit: int = MAX_MESSAGE_BYTES) -> dict[str, Any]:
    """Parse a message; :class:`Rejected` ("malformed") if it is not a JSON object (or
    longer than ``limit`` bytes)."""
    if len(payload) > limit:
        raise Rejected("malformed", f"message of {len(payload)} bytes (at most {limit})")
    try:
        data = json.loads(payload.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as error:
        raise Rejected("malformed", f"not JSON: {error}") from None
    if not isinstance(data, dict):
        raise Rejected("malformed", "not a JSON object")
    return data


def verify(key: bytes, data: Mapping[str, Any], *, whose: str = "the fleet key") -> None:
    """Check the message's ``mac`` under ``key`` (``whose`` names it in the detail):
    :class:`Rejected` ("unauthenticated", "forged")."""
    mac = data.get("mac")
    if mac is None:
        raise Rejected("unauthenticated", "no mac")
    if not isinstance(mac, str) or len(mac) != 64:
        raise Rejected("malformed", "mac must be 64 hex digits")
    body = {k: v for k, v in data.items() if k != "mac"}
    try:
        expected = mac_of(key, body)
    except (TypeError, ValueError) as error:
        raise Rejected("malformed", f"cannot canonicalise: {error}") from None
    if not hmac.compare_digest(expected, mac.lower()):
        raise Rejected("forged", f"the mac does not match {whose}")


def operator_of(data: Mapping[str, Any], default: str | None = DEFAULT_OPERATOR) -> str | None:
    """The operator a message names (``operator``), ``default`` when it names none;
    :class:`Rejected` ("malformed") when the field is not a name. Read before the MAC
    is checked, to choose the key: the name is only claimed until then."""
    name = data.get("operator")
    if name is None:
        return default
    if not isinstance(name, str) or not name or len(name) > MAX_NAME:
        raise Rejected("malformed", "operator must be an operator's name")
    return name


def claimed_sender(data: Mapping[str, Any] | None) -> str:
    """Who a (possibly rejected) message says it is from, for aggregating rejections:
    its ``operator``/``sender`` (or ``vehicle``), truncated; ``unknown`` when it names
    nobody. Never authenticated: only a label."""
    if data is None:
        return "unknown"
    parts = [
        value[:MAX_NAME]
        for value in (data.get("operator"), data.get("sender") or data.get("vehicle"))
        if isinstance(value, str) and value
    ]
    return "/".join(parts) or "unknown"


# --- schemas ----------------------------------------------------------------------------


def _require(data: Mapping[str, Any], name: str, kind: type) -> Any:
    if name not in data:
        raise Rejected("malformed", f"missing field {name!r}")
    value = data[name]
    if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
        raise Rejected("malformed", f"field {name!r} has the wrong type")
    if isinstance(value, str) and len(value) > MAX_NAME:
        raise Rejected("malformed", f"field {name!r} is too long")
    return value


def _envelope(data: Mapping[str, Any], *, vehicle: bool = False) -> dict[str, Any]:
    """The fields every signed message has (``fleet``, ``sender``, ``seq``, ``ts_ms``,
    ``nonce``; ``vehicle`` too when asked), checked, as keyword arguments."""
    seq = _require(data, "seq", int)
    ts = _require(data, "ts_ms", int)
    if seq < 0 or ts < 0:
        raise Rejected("malformed", "seq and ts_ms must be >= 0")
    fields = {"fleet": _require(data, "fleet", str)}
    if vehicle:
        fields["vehicle"] = _require(data, "vehicle", str)
    fields.update(sender=_require(data, "sender", str), seq=seq, ts_ms=ts)
    fields["nonce"] = _require(data, "nonce", str)
    return fields


class _Signed:
    """What every signed message has: the envelope's fields, and a signed body."""

    __slots__ = ()
    fleet: str
    sender: str
    seq: int
    ts_ms: int
    nonce: str

    def body(self) -> dict[str, Any]:
        raise NotImplementedError

    def head(self, kind: str) -> dict[str, Any]:
        """The start of the body: the message type and the envelope's fields."""
        return {
            "type": kind,
            "fleet": self.fleet,
            "sender": self.sender,
            "seq": self.seq,
            "ts_ms": self.ts_ms,
            "nonce": self.nonce,
        }

    def signed(self, key: bytes) -> dict[str, Any]:
        return sign(key, self.body())


@dataclass(frozen=True, slots=True)
class Call(_Signed):
    """An operator's play call (``play`` None cancels the play), signed with the key of
    ``operator``, the name it is attributed to."""

    fleet: str
    call_id: str
    sender: str
    seq: int
    ts_ms: int
    nonce: str
    play: str | None
    vehicle: str | None = None
    team: str | None = None
    operator: str = DEFAULT_OPERATOR

    @property
    def target(self) -> dict[str, str]:
        return {"vehicle": self.vehicle} if self.vehicle is not None else {"team": self.team or ""}

    def body(self) -> dict[str, Any]:
        return {
            **self.head("call"),
            "call_id": self.call_id,
            "target": self.target,
            "play": self.play,
            "operator": self.operator,
        }


def parse_call(data: Mapping[str, Any]) -> Call:
    if data.get("type") != "call":
        raise Rejected("malformed", "type is not 'call'")
    target = _require(data, "target", dict)
    vehicle = target.get("vehicle")
    team = target.get("team")
    if (vehicle is None) == (team is None) or len(target) != 1:
        raise Rejected("malformed", "target must be {'vehicle': ID} or {'team': NAME}")
    for value in (vehicle, team):
        if value is not None and (not isinstance(value, str) or len(value) > MAX_NAME):
            raise Rejected("malformed", "target names must be strings")
    play = data.get("play", ...)
    if play is ... or (play is not None and (not isinstance(play, str) or len(play) > MAX_NAME)):
        raise Rejected("malformed", "play must be a play name or null")
    return Call(
        **_envelope(data),
        call_id=_require(data, "call_id", str),
        play=play,
        vehicle=vehicle,
        team=team,
        operator=operator_of(data) or DEFAULT_OPERATOR,
    )


@dataclass(frozen=True, slots=True)
class SensorUpdate(_Signed):
    """Sensor readings (or a fault injection) for one vehicle; ``region`` optionally
    reports the region a real vehicle is in. An injection by an operator names it
    (``operator``) and is signed with its key; readings of the vehicle's own hardware
    name no operator and are signed with the fleet key."""

    fleet: str
    vehicle: str
    sender: str
    seq: int
    ts_ms: int
    nonce: str
    values: tuple[tuple[str, bool | None], ...]
    region: str | None = None
    operator: str | None = None

    def body(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            **self.head("sensors"),
            "vehicle": self.vehicle,
            "values": dict(self.values),
        }
        if self.region is not None:
            out["region"] = self.region
        if self.operator is not None:
            out["operator"] = self.operator
        return out


def parse_sensors(data: Mapping[str, Any]) -> SensorUpdate:
    if data.get("type") != "sensors":
        raise Rejected("malformed", "type is not 'sensors'")
    values = _require(data, "values", dict)
    if len(values) > 256:
        raise Rejected("malformed", "too many sensor values")
    checked: list[tuple[str, bool | None]] = []
    for name, value in values.items():
        if not isinstance(name, str) or len(name) > MAX_NAME:
            raise Rejected("malformed", "sensor names must be strings")
        if value is not None and not isinstance(value, bool):
            raise Rejected("malformed", f"sensor {name} must be true, false or null")
        checked.append((name, value))
    region = data.get("region")
    if region is not None and (not isinstance(region, str) or len(region) > MAX_NAME):
        raise Rejected("malformed", "region must be a region name")
    return SensorUpdate(
        **_envelope(data, vehicle=True),
        values=tuple(checked),
        region=region,
        operator=operator_of(data, None),
    )


@dataclass(frozen=True, slots=True)
class Directive(_Signed):
    """A coordinator's answer for one directed vehicle (docs/team.md, "In the fleet"):
    the values of the vehicle's outputs (its own names: ``region``, its behaviors) that
    the joint controller chose at joint ``step`` (controller ``state``, None in the joint
    controller's fallback), with the kinds of that step's executor ``events``. Signed
    with the fleet key: only the operator's station and the vehicles hold it, so an
    operator who can call plays cannot steer a vehicle by hand."""

    fleet: str
    vehicle: str
    sender: str
    seq: int
    ts_ms: int
    nonce: str
    step: int
    state: int | None
    values: tuple[tuple[str, int], ...]
    team: str = ""
    reason: str = ""
    events: tuple[str, ...] = ()

    def body(self) -> dict[str, Any]:
        return {
            **self.head("directive"),
            "vehicle": self.vehicle,
            "step": self.step,
            "state": self.state,
            "values": dict(self.values),
            "team": self.team,
            "reason": self.reason,
            "events": list(self.events),
        }


def parse_directive(data: Mapping[str, Any]) -> Directive:
    if data.get("type") != "directive":
        raise Rejected("malformed", "type is not 'directive'")
    values = _require(data, "values", dict)
    if len(values) > 256:
        raise Rejected("malformed", "too many output values")
    checked: list[tuple[str, int]] = []
    for name, value in values.items():
        if not isinstance(name, str) or len(name) > MAX_NAME:
            raise Rejected("malformed", "output names must be strings")
        if not isinstance(value, int) or isinstance(value, bool) or value < 0:
            raise Rejected("malformed", f"output {name} must be an integer >= 0")
        checked.append((name, value))
    state = data.get("state")
    if state is not None and (not isinstance(state, int) or isinstance(state, bool)):
        raise Rejected("malformed", "state must be an integer or null")
    events = data.get("events", [])
    if not isinstance(events, list) or not all(
        isinstance(e, str) and len(e) <= MAX_NAME for e in events
    ):
        raise Rejected("malformed", "events must be a list of names")
    envelope = _envelope(data, vehicle=True)
    step = _require(data, "step", int)
    if step < 0:
        raise Rejected("malformed", "step must be >= 0")
    team = data.get("team", "")
    reason = data.get("reason", "")
    for name, text in (("team", team), ("reason", reason)):
        if not isinstance(text, str) or len(text) > MAX_NAME:
            raise Rejected("malformed", f"field {name!r} must be a short string")
    return Directive(
        **envelope,
        step=step,
        state=state,
        values=tuple(sorted(checked)),
        team=team,
        reason=reason,
        events=tuple(events),
    )


def parse_state(data: Mapping[str, Any]) -> dict[str, Any]:
    """Check the fields of a state message that the operator relies on."""
    if data.get("type") != "state":
        raise Rejected("malformed", "type is not 'state'")
    for name, kind in (("vehicle", str), ("boot", str), ("fleet", str)):
        _require(data, name, kind)
    seq = _require(data, "seq", int)
    if seq < 0:
        raise Rejected("malformed", "seq must be >= 0")
    _require(data, "ts_ms", int)
    behaviors = _require(data, "behaviors", list)
    if not all(isinstance(b, str) for b in behaviors):
        raise Rejected("malformed", "behaviors must be names")
    return dict(data)


# --- the team coordinator's status ------------------------------------------------------

MAX_TEXT = 8192
"""The longest free text of a team status (a constraint's summary, an alert)."""

MAX_ITEMS = 256
"""The longest list (or mapping) of a team status."""

TEAM_INDICATORS = ("covered", "reaching", "uncovered", "not-called")
ALERT_LEVELS = ("info", "warning", "danger")


@dataclass(frozen=True, slots=True)
class TeamStatus(_Signed):
    """A team coordinator's picture of its constraints (docs/team.md, "In the fleet"):
    :meth:`playcall.fleet.teamrun.TeamRuntime.status` (the team, its joint step, the
    safe fallback, every constraint with its holders or its coverage indicator, the last
    alerts), published for the stations that do not run the coordinator, such as a
    console joined with ``--connect``. Signed with the fleet key."""

    fleet: str
    sender: str
    seq: int
    ts_ms: int
    nonce: str
    status: dict[str, Any]

    def body(self) -> dict[str, Any]:
        return {
            **self.head("team-status"),
            "status": self.status,
        }


def _field(data: Mapping[str, Any], name: str, where: str) -> Any:
    if name not in data:
        raise Rejected("malformed", f"{where}: missing field {name!r}")
    return data[name]


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _check(ok: bool, where: str, name: str, what: str) -> None:
    if not ok:
        raise Rejected("malformed", f"{where}: field {name!r} must be {what}")


def _name(data: Mapping[str, Any], name: str, where: str, *, null: bool = False) -> None:
    value = _field(data, name, where)
    ok = (value is None and null) or (isinstance(value, str) and len(value) <= MAX_NAME)
    _check(ok, where, name, "a name" + (" or null" if null else ""))


def _text(data: Mapping[str, Any], name: str, where: str) -> None:
    value = _field(data, name, where)
    _check(isinstance(value, str) and len(value) <= MAX_TEXT, where, name, "a text")


def _names(data: Mapping[str, Any], name: str, where: str) -> None:
    value = _field(data, name, where)
    ok = (
        isinstance(value, list)
        and len(value) <= MAX_ITEMS
        and all(isinstance(v, str) and len(v) <= MAX_NAME for v in value)
    )
    _check(ok, where, name, "a list of names")


def _flag(data: Mapping[str, Any], name: str, where: str) -> None:
    _check(isinstance(_field(data, name, where), bool), where, name, "true or false")


def _count(data: Mapping[str, Any], name: str, where: str, *, null: bool = False) -> None:
    value = _field(data, name, where)
    ok = (value is None and null) or (_is_int(value) and value >= 0)
    _check(ok, where, name, "an integer >= 0" + (" or null" if null else ""))


def _items(data: Mapping[str, Any], name: str, where: str) -> list[Mapping[str, Any]]:
    value = _field(data, name, where)
    ok = (
        isinstance(value, list)
        and len(value) <= MAX_ITEMS
        and all(isinstance(v, dict) for v in value)
    )
    _check(ok, where, name, "a list of objects")
    return list(value)


def _check_constraint(item: Mapping[str, Any], where: str) -> None:
    _name(item, "name", where)
    kind = _field(item, "kind", where)
    _check(kind in CONSTRAINT_KINDS, where, "kind", f"one of {', '.join(CONSTRAINT_KINDS)}")
    _text(item, "summary", where)
    if kind in ("at_most", "separation"):
        for j, region in enumerate(_items(item, "regions", where)):
            inner = f"{where}.regions[{j}]"
            _name(region, "region", inner)
            for name in ("holders", "arriving", "reserved", "waiting"):
                _names(region, name, inner)
            _count(region, "limit", inner)
            _flag(region, "ok", inner)
    elif kind == "coverage":
        for name in ("region", "play"):
            _name(item, name, where)
        _name(item, "team", where, null=True)
        for name in ("count", "gaps"):
            _count(item, name, where)
        for name in ("called", "covered"):
            _flag(item, name, where)
        for name in ("covered_by", "waiting"):
            _names(item, name, where)
        indicator = _field(item, "indicator", where)
        _check(indicator in TEAM_INDICATORS, where, "indicator", ", ".join(TEAM_INDICATORS))


def _check_alert(alert: Mapping[str, Any], where: str) -> None:
    _count(alert, "id", where)
    _count(alert, "ts_ms", where)
    t = _field(alert, "t", where)
    _check(isinstance(t, int | float) and not isinstance(t, bool), where, "t", "a number")
    _name(alert, "kind", where)
    level = _field(alert, "level", where)
    _check(level in ALERT_LEVELS, where, "level", ", ".join(ALERT_LEVELS))
    _name(alert, "vehicle", where, null=True)
    _names(alert, "constraints", where)
    _text(alert, "message", where)


def _check_team_status(status: Mapping[str, Any]) -> None:
    """The fields of a coordinator's status that a console reads (and draws)."""
    where = "status"
    _name(status, "team", where)
    _names(status, "vehicles", where)
    _count(status, "step", where, null=True)
    _count(status, "state", where, null=True)
    _count(status, "version", where)
    for name in ("started", "fallback", "joint_fallback"):
        _flag(status, name, where)
    lost = _field(status, "lost", where)
    _check(isinstance(lost, dict) and len(lost) <= MAX_ITEMS, where, "lost", "an object")
    for vehicle in lost:
        _name({"vehicle": vehicle}, "vehicle", f"{where}.lost")
        _names(lost, vehicle, f"{where}.lost")
    holds = _field(status, "holds", where)
    _check(isinstance(holds, dict) and len(holds) <= MAX_ITEMS, where, "holds", "an object")
    for vehicle in holds:
        _name({"vehicle": vehicle}, "vehicle", f"{where}.holds")
        _name(holds, vehicle, f"{where}.holds")
    for i, item in enumerate(_items(status, "constraints", where)):
        _check_constraint(item, f"{where}.constraints[{i}]")
    for i, alert in enumerate(_items(status, "alerts", where)):
        _check_alert(alert, f"{where}.alerts[{i}]")


def parse_team_status(data: Mapping[str, Any]) -> TeamStatus:
    """Check a ``team-status`` message (its MAC checked before, by :func:`verify`)."""
    if data.get("type") != "team-status":
        raise Rejected("malformed", "type is not 'team-status'")
    envelope = _envelope(data)
    status = _require(data, "status", dict)
    _check_team_status(status)
    return TeamStatus(**envelope, status=dict(status))


# --- freshness: duplicates, reordering, replays ---------------------------------------


class Freshness:
    """Accept each authenticated message at most once, in order, and only while fresh.

    A message is rejected as

    * ``stale`` if its timestamp is more than ``window_ms`` from the receiver's clock, or
      older than the receiver's start minus ``skew_ms`` (nothing sent before a restart is
      meant for the new run);
    * ``duplicate`` if its nonce (or call ID) was already seen within the window (a
      redelivery, or a replay of a captured message);
    * ``out-of-order`` if its sender already sent a later ``seq``, or, for play calls
      (``ordered`` by time across senders), if a later call was already applied.
    """

    def __init__(self, *, window_ms: int, skew_ms: int, started_ms: int) -> None:
        self.window_ms = window_ms
        self.skew_ms = skew_ms
        self.started_ms = started_ms
        self._seen: OrderedDict[str, int] = OrderedDict()  # nonce or call id -> ts
        self._last_seq: dict[str, int] = {}
        self._latest_ts: int | None = None

    def check(
        self,
        *,
        ids: tuple[str, ...],
        sender: str,
        seq: int,
        ts_ms: int,
        now_ms: int,
        ordered: bool = False,
    ) -> None:
        """Raise :class:`Rejected` or record the message as accepted."""
        self._expire(now_ms)
        if abs(now_ms - ts_ms) > self.window_ms:
            raise Rejected("stale", f"timestamp {ts_ms} is {now_ms - ts_ms} ms from now")
        if ts_ms < self.started_ms - self.skew_ms:
            raise Rejected("stale", "sent before this vehicle started")
        for ident in ids:
            if ident in self._seen:
                raise Rejected("duplicate", f"{ident} was already received")
        last = self._last_seq.get(sender)
        if last is not None and seq <= last:
            for ident in ids:
                self._remember(ident, ts_ms)
            raise Rejected("out-of-order", f"seq {seq} from {sender} after seq {last}")
        if ordered and self._latest_ts is not None and ts_ms < self._latest_ts:
            for ident in ids:
                self._remember(ident, ts_ms)
            raise Rejected("out-of-order", "a later call was already applied")
        for ident in ids:
            self._remember(ident, ts_ms)
        self._last_seq[sender] = seq
        if ordered:
            self._latest_ts = ts_ms if self._latest_ts is None else max(self._latest_ts, ts_ms)

    def preload(
        self, *, ids: tuple[str, ...], sender: str, seq: int, ts_ms: int, ordered: bool = False
    ) -> None:
        """Remember a message accepted before (e.g. by a previous run of this vehicle,
        read back from its mission log) so that it cannot be replayed."""
        for ident in ids:
            self._remember(ident, ts_ms)
        self._last_seq[sender] = max(seq, self._last_seq.get(sender, -1))
        if ordered:
            self._latest_ts = ts_ms if self._latest_ts is None else max(self._latest_ts, ts_ms)

    def _remember(self, ident: str, ts_ms: int) -> None:
        self._seen[ident] = ts_ms
        self._seen.move_to_end(ident)

    def _expire(self, now_ms: int) -> None:
        horizon = now_ms - 2 * self.window_ms
        while self._seen:
            ident, ts = next(iter(self._seen.items()))
            if ts >= horizon and len(self._seen) < 100_000:
                break
            del self._seen[ident]


__all__ = [
    "DEFAULT_OPERATOR",
    "MAX_MESSAGE_BYTES",
    "Call",
    "Directive",
    "Freshness",
    "Keys",
    "Rejected",
    "SensorUpdate",
    "TeamStatus",
    "canonical",
    "claimed_sender",
    "decode",
    "encode",
    "mac_of",
    "new_id",
    "new_nonce",
    "operator_of",
    "parse_call",
    "parse_directive",
    "parse_sensors",
    "parse_state",
    "parse_team_status",
    "sign",
    "verify",
]
