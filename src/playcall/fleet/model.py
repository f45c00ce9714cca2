"""The validated fleet file (docs/fleet.md): vehicles, teams, world, Zenoh, security."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, TypeAlias

from playcall.errors import PlaycallError, SourceLocation
from playcall.fleet.messages import DEFAULT_OPERATOR
from playcall.playbook.model import Playbook
from playcall.sim.continuous import WorldSettings
from playcall.team.model import TeamConstraint

Point: TypeAlias = tuple[float, float]
Synchronous: TypeAlias = Literal["NORMAL", "FULL"]

DEFAULT_KEY_ENV = "PLAYCALL_FLEET_KEY"
MIN_KEY_BYTES = 16
DEFAULT_PORT = 7447
DEFAULT_ENDPOINT = f"tcp/127.0.0.1:{DEFAULT_PORT}"
DEFAULT_TLS_ENDPOINT = f"tls/127.0.0.1:{DEFAULT_PORT}"


class FleetError(PlaycallError):
    """A fleet cannot be used as asked (unknown vehicle, missing key ...). Exit code 2."""


@dataclass(frozen=True, slots=True)
class VehicleSpec:
    id: str
    playbook: Path | None
    controller: Path | None
    start: Point | None
    speed: float | None = None
    location: SourceLocation | None = None


@dataclass(frozen=True, slots=True)
class ZenohSettings:
    """How the fleet's participants find each other (docs/fleet.md, "Zenoh").

    ``listen`` are the endpoints the operator (``playcall fleet``) listens on;
    ``connect`` the endpoints vehicles and tools connect to. Vehicles are Zenoh peers
    (``mode``), tools (``playcall call``, ``status``) clients, which the operator's peer
    routes for.
    """

    mode: Literal["peer", "client"] = "peer"
    listen: tuple[str, ...] = (DEFAULT_ENDPOINT,)
    connect: tuple[str, ...] = (DEFAULT_ENDPOINT,)
    multicast_scouting: bool = False
    gossip: bool = False
    lease_ms: int = 1000
    tls: TlsSettings | None = None  # given: every endpoint is tls/, mutual TLS


@dataclass(frozen=True, slots=True)
class TlsSettings:
    """Zenoh's TLS transport (``zenoh.tls``, docs/fleet.md "TLS"): the fleet's CA
    certificate and this participant's certificate and private key, PEM files (absolute
    paths, resolved against the fleet file). Every participant presents ``cert`` and
    accepts only peers whose certificate the CA signed (mutual TLS), so a node without a
    certificate of the fleet's CA cannot join the bus, whatever it knows of the key."""

    ca: Path
    cert: Path
    key: Path


@dataclass(frozen=True, slots=True)
class SecuritySettings:
    """Freshness of authenticated messages: a message is accepted only if its timestamp
    is within ``window_s`` of the receiver's clock (and not older than the receiver's
    start minus ``max_skew_s``); nonces are remembered for the window."""

    window_s: float = 30.0
    max_skew_s: float = 1.0


@dataclass(frozen=True, slots=True)
class LogSettings:
    synchronous: Synchronous = "NORMAL"
    states: Literal["changes", "all"] = "changes"


@dataclass(frozen=True, slots=True)
class ScriptCall:
    """A scripted play call of ``playcall fleet``: at ``at`` seconds after the start."""

    at: float
    play: str | None
    vehicle: str | None = None
    team: str | None = None


@dataclass(frozen=True, slots=True)
class KeySource:
    """Where the operator key comes from: the file itself, a key file, or a variable."""

    kind: Literal["inline", "file", "env"]
    value: str = ""  # the key (inline), the file's path (file) or the variable (env)
    location: SourceLocation | None = None

    def read(self, what: str, fleet_source: Path | str) -> bytes:
        """The key's bytes (at least :data:`MIN_KEY_BYTES`); :class:`FleetError` naming
        ``what`` (e.g. "the operator key", "operator alice's key") when it cannot be read."""
        if self.kind == "inline":
            data = self.value.encode("utf-8")
        elif self.kind == "file":
            try:
                data = Path(self.value).read_bytes().strip()
            except OSError as error:
                raise FleetError(
                    f"cannot read the key file {self.value} ({what}): {error.strerror}"
                ) from None
        else:
            value = os.environ.get(self.value)
            if not value:
                raise FleetError(
                    f"cannot read {what}: the environment variable {self.value} is not set "
                    f"(fleet {fleet_source}); set it, or give `key_file:` in the fleet file"
                )
            data = value.encode("utf-8")
        if len(data) < MIN_KEY_BYTES:
            raise FleetError(
                f"{what} of fleet {fleet_source} is {len(data)} bytes; use at least "
                f"{MIN_KEY_BYTES} (for example `python -c 'import secrets; "
                "print(secrets.token_hex(32))'`)"
            )
        return data


@dataclass(frozen=True, slots=True)
class OperatorSpec:
    """An operator listed in the fleet file (``operators:``): a name that calls are
    attributed to and the key that signs them. Removing the entry revokes the operator
    (vehicles and consoles read the list when they start)."""

    name: str
    key_source: KeySource
    location: SourceLocation | None = None


@dataclass(frozen=True)
class Fleet:
    name: str
    source: Path
    vehicles: tuple[VehicleSpec, ...]
    teams: tuple[tuple[str, tuple[str, ...]], ...] = ()
    world: WorldSettings = field(default_factory=WorldSettings)
    zenoh: ZenohSettings = field(default_factory=ZenohSettings)
    security: SecuritySettings = field(default_factory=SecuritySettings)
    log: LogSettings = field(default_factory=LogSettings)
    key_source: KeySource = field(default_factory=lambda: KeySource("env", DEFAULT_KEY_ENV))
    state_rate: float = 2.0
    script: tuple[ScriptCall, ...] = ()
    description: str = ""
    playbooks: tuple[tuple[Path, Playbook], ...] = ()
    operators: tuple[OperatorSpec, ...] = ()
    constraints: tuple[TeamConstraint, ...] = ()  # team constraints (docs/team.md)

    # --- lookups ------------------------------------------------------------------

    @property
    def vehicle_ids(self) -> tuple[str, ...]:
        return tuple(v.id for v in self.vehicles)

    @property
    def team_names(self) -> tuple[str, ...]:
        return tuple(name for name, _ in self.teams)

    def vehicle(self, vehicle_id: str) -> VehicleSpec:
        for spec in self.vehicles:
            if spec.id == vehicle_id:
                return spec
        raise FleetError(
            f"vehicle {vehicle_id!r} is not in fleet {self.name!r} ({self.source}); "
            f"its vehicles are {', '.join(self.vehicle_ids)}"
        )

    def team(self, name: str) -> tuple[str, ...]:
        for team, members in self.teams:
            if team == name:
                return members
        known = ", ".join(self.team_names) or "none"
        raise FleetError(f"team {name!r} is not in fleet {self.name!r}; its teams are {known}")

    def teams_of(self, vehicle_id: str) -> tuple[str, ...]:
        return tuple(name for name, members in self.teams if vehicle_id in members)

    def playbook_of(self, vehicle_id: str) -> Playbook | None:
        path = self.vehicle(vehicle_id).playbook
        for known, playbook in self.playbooks:
            if known == path:
                return playbook
        return None

    def key(self) -> bytes:
        """The operator key (HMAC-SHA256 key of every authenticated message)."""
        return self.key_source.read("the operator key", self.source)

    # --- operators ----------------------------------------------------------------

    @property
    def operator_names(self) -> tuple[str, ...]:
        """Who may call plays: the operators listed (``operators:``), else the single
        operator :data:`~playcall.fleet.messages.DEFAULT_OPERATOR` of the fleet key."""
        return tuple(o.name for o in self.operators) or (DEFAULT_OPERATOR,)

    @property
    def default_operator(self) -> str:
        """The operator that signs the fleet file's scripted calls: the first listed."""
        return self.operator_names[0]

    def operator_key(self, name: str, fleet_key: bytes | None = None) -> bytes:
        """The key that signs ``name``'s calls (only this one is read: a station needs
        only its own operator's key). Without ``operators:`` it is the fleet key
        (``fleet_key`` if given, else :meth:`key`)."""
        if not self.operators:
            if name != DEFAULT_OPERATOR:
                raise FleetError(
                    f"fleet {self.source} lists no operators, so calls are signed by the "
                    f"fleet key as operator {DEFAULT_OPERATOR!r}, not {name!r}; list "
                    "`operators:` in the fleet file to give each operator a key"
                )
            return fleet_key if fleet_key is not None else self.key()
        for spec in self.operators:
            if spec.name == name:
                return spec.key_source.read(f"operator {name}'s key", self.source)
        raise FleetError(
            f"{name!r} is not an operator of fleet {self.source}; its operators are "
            f"{', '.join(self.operator_names)}"
        )

    def operator_keys(self, fleet_key: bytes | None = None) -> dict[str, bytes]:
        """Every operator's key by name (what a vehicle verifies calls with): the listed
        operators' keys, else :data:`~playcall.fleet.messages.DEFAULT_OPERATOR` with the
        fleet key. Two operators with one key are refused: their calls could not be told
        apart."""
        if not self.operators:
            return {DEFAULT_OPERATOR: self.operator_key(DEFAULT_OPERATOR, fleet_key)}
        out: dict[str, bytes] = {}
        owners: dict[bytes, str] = {}
        for spec in self.operators:
            key = self.operator_key(spec.name)
            if key in owners:
                raise FleetError(
                    f"operators {owners[key]} and {spec.name} of fleet {self.source} have "
                    "the same key; give each operator a key of its own (calls are "
                    "attributed by the key that signs them)"
                )
            owners[key] = spec.name
            out[spec.name] = key
        return out
