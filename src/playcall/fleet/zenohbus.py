"""The :class:`~playcall.fleet.bus.Bus` over Zenoh (eclipse-zenoh >= 1.0).

Configuration (:func:`zenoh_config`, docs/fleet.md "Zenoh"): multicast scouting off,
explicit endpoints (by default ``tcp/127.0.0.1:7447``, loopback only), a short lease so
that a vehicle that dies or freezes is reported lost within a second, and quick
reconnection. Roles:

* the operator (``playcall fleet``) is a peer listening on ``zenoh.listen``;
* vehicles are peers (``zenoh.mode``) connecting to ``zenoh.connect``;
* tools (``playcall call``, ``playcall status``) are clients connecting to
  ``zenoh.connect``: a Zenoh 1.x peer routes for its clients, while peers do not
  forward between other peers, so a tool reaches every vehicle connected to the
  operator even when the vehicles know only the operator's endpoint.

With ``zenoh.mode: client`` everybody is a client of the Zenoh router(s) at
``zenoh.connect`` (``zenohd``), for deployments over several networks.

In contracts mode (docs/team.md) the vehicles must hear each other, not only the
operator: :func:`mesh` turns gossip scouting on and gives each vehicle an ephemeral
listening endpoint on the address it reaches the operator by, so the peers learn each
other's locators from the operator and connect directly (the operator is not a relay).

With ``zenoh.tls`` (:mod:`playcall.fleet.tls`) every link is TLS with mutual
authentication: the endpoints must be ``tls/`` (also those given on the command line),
each participant presents the fleet's certificate, and Zenoh may open links of no other
protocol, so nothing listens or connects in plain TCP.
"""

from __future__ import annotations

import contextlib
import json
import threading
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any, Literal

from playcall.errors import PlaycallError
from playcall.fleet.bus import Callback, Handle, QueryHandler, TokenCallback
from playcall.fleet.model import ZenohSettings
from playcall.fleet.tls import PROTOCOL, require_tls, zenoh_tls_json

Role = Literal["operator", "vehicle", "tool"]


class ZenohUnavailable(PlaycallError):
    """eclipse-zenoh is not installed, or a session cannot be opened."""


def _zenoh() -> Any:
    try:
        import zenoh
    except ImportError:  # pragma: no cover - depends on the installation
        raise ZenohUnavailable(
            "Zenoh is not installed: `pip install eclipse-zenoh` (or run the fleet with "
            "--embedded, which needs no Zenoh)"
        ) from None
    return zenoh


def mesh(
    settings: ZenohSettings, role: Role, listen: Sequence[str] | None
) -> tuple[ZenohSettings, Sequence[str] | None]:
    """The settings and listening endpoints of a contracts-mode participant: gossip on,
    and for a vehicle without ``listen`` an ephemeral endpoint (port 0) on the host of
    its first connect endpoint. With ``zenoh.mode: client`` the routers route: nothing
    changes."""
    if settings.mode == "client":
        return settings, listen
    meshed = replace(settings, gossip=True)
    if role != "vehicle" or listen:
        return meshed, listen
    proto, host = "tcp", "127.0.0.1"
    if settings.connect:
        head, _, rest = settings.connect[0].partition("/")
        address = rest.split("#")[0]
        if rest and ":" in address:
            proto, host = head, address.rsplit(":", 1)[0]
    if settings.tls is not None:
        proto = PROTOCOL
    return meshed, (f"{proto}/{host}:0",)


def config_json(
    settings: ZenohSettings,
    role: Role,
    *,
    listen: Sequence[str] | None = None,
    connect: Sequence[str] | None = None,
) -> dict[str, Any]:
    """The Zenoh configuration of a participant, as the JSON values to insert.

    Raises :class:`~playcall.fleet.model.FleetError` when the fleet uses TLS and an
    endpoint (of the fleet file or given here) does not."""
    if settings.mode == "client":
        mode = "client"
        default_listen: Sequence[str] = ()
        default_connect: Sequence[str] = settings.connect
    elif role == "operator":
        mode, default_listen, default_connect = "peer", settings.listen, ()
    elif role == "vehicle":
        mode, default_listen, default_connect = "peer", (), settings.connect
    else:
        mode, default_listen, default_connect = "client", (), settings.connect
    listen_endpoints = list(listen if listen is not None else default_listen)
    connect_endpoints = list(connect if connect is not None else default_connect)
    tls: dict[str, Any] = {}
    if settings.tls is not None:
        require_tls(listen_endpoints + connect_endpoints)
        tls = {
            "transport/link/tls": zenoh_tls_json(settings.tls),
            "transport/link/protocols": [PROTOCOL],  # no link of another protocol
        }
    return {
        "mode": mode,
        "listen/endpoints": listen_endpoints,
        "connect/endpoints": connect_endpoints,
        "scouting/multicast/enabled": settings.multicast_scouting,
        "scouting/gossip/enabled": settings.gossip,
        "transport/link/tx/lease": settings.lease_ms,
        "transport/link/tx/keep_alive": 4,
        "connect/retry": {
            "period_init_ms": 200,
            "period_max_ms": 1000,
            "period_increase_factor": 2,
        },
        **tls,
    }


def zenoh_config(
    settings: ZenohSettings,
    role: Role,
    *,
    listen: Sequence[str] | None = None,
    connect: Sequence[str] | None = None,
) -> Any:
    """A ``zenoh.Config`` for ``role`` (see the module docstring)."""
    zenoh = _zenoh()
    config = zenoh.Config()
    for key, value in config_json(settings, role, listen=listen, connect=connect).items():
        config.insert_json5(key, json.dumps(value))
    return config


class _ZenohHandle:
    def __init__(self, bus: ZenohBus, obj: Any) -> None:
        self._bus = bus
        self._obj = obj

    def close(self) -> None:
        self._bus._forget(self)
        obj, self._obj = self._obj, None
        if obj is not None:
            with contextlib.suppress(Exception):  # closing twice, or after the session
                obj.undeclare()


class ZenohBus:
    """A :class:`~playcall.fleet.bus.Bus` on a Zenoh session."""

    def __init__(self, config: Any) -> None:
        zenoh = _zenoh()
        self._zenoh = zenoh
        try:
            self._session = zenoh.open(config)
        except zenoh.ZError as error:
            text = str(error).split(" at /")[0]  # drop the Rust source position
            raise ZenohUnavailable(f"cannot open a Zenoh session: {text}") from None
        self._lock = threading.Lock()
        self._handles: list[_ZenohHandle] = []
        self._publishers: dict[str, Any] = {}
        self.closed = False
        self.callback_errors = 0
        self.last_error = ""

    @classmethod
    def open(
        cls,
        settings: ZenohSettings,
        role: Role,
        *,
        listen: Sequence[str] | None = None,
        connect: Sequence[str] | None = None,
    ) -> ZenohBus:
        config = zenoh_config(settings, role, listen=listen, connect=connect)
        try:
            return cls(config)
        except ZenohUnavailable as error:
            values = config_json(settings, role, listen=listen, connect=connect)
            where = ", ".join(values["connect/endpoints"] or values["listen/endpoints"]) or "-"
            hint = (
                "is the operator (`playcall fleet --zenoh`, or a Zenoh router) running and "
                f"listening on {where}?"
                if values["mode"] == "client"
                else f"is another process already listening on {where}?"
            )
            raise ZenohUnavailable(f"{error} ({hint})") from None

    # --- Bus ----------------------------------------------------------------------

    def publish(self, key: str, payload: bytes) -> None:
        with self._lock:
            publisher = self._publishers.get(key)
            if publisher is None:
                publisher = self._session.declare_publisher(key)
                self._publishers[key] = publisher
        publisher.put(payload)

    def subscribe(self, key_expr: str, callback: Callback) -> Handle:
        def on_sample(sample: Any) -> None:
            self._guard(callback, str(sample.key_expr), sample.payload.to_bytes())

        return self._keep(self._session.declare_subscriber(key_expr, on_sample))

    def declare_token(self, key: str) -> Handle:
        return self._keep(self._session.liveliness().declare_token(key))

    def watch_tokens(self, key_expr: str, callback: TokenCallback) -> Handle:
        put = self._zenoh.SampleKind.PUT

        def on_sample(sample: Any) -> None:
            self._guard(callback, str(sample.key_expr), sample.kind == put)

        subscriber = self._session.liveliness().declare_subscriber(
            key_expr, on_sample, history=True
        )
        return self._keep(subscriber)

    def tokens(self, key_expr: str, timeout: float = 1.0) -> list[str]:
        found: list[str] = []
        for reply in self._session.liveliness().get(key_expr, timeout=timeout):
            sample = reply.ok
            if sample is not None:
                found.append(str(sample.key_expr))
        return sorted(set(found))

    def declare_queryable(self, key: str, handler: QueryHandler) -> Handle:
        def on_query(query: Any) -> None:
            try:
                answer = handler(key)
                if answer is not None:
                    query.reply(key, answer)
            except Exception as error:
                self._note(error)
            finally:
                query.drop()

        return self._keep(self._session.declare_queryable(key, on_query))

    def query(self, key_expr: str, timeout: float = 1.0) -> list[tuple[str, bytes]]:
        out: list[tuple[str, bytes]] = []
        for reply in self._session.get(key_expr, timeout=timeout):
            sample = reply.ok
            if sample is not None:
                out.append((str(sample.key_expr), sample.payload.to_bytes()))
        return out

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        with self._lock:
            handles = list(self._handles)
            publishers = list(self._publishers.values())
            self._publishers.clear()
        for handle in handles:
            handle.close()
        for publisher in publishers:
            with contextlib.suppress(Exception):
                publisher.undeclare()
        with contextlib.suppress(Exception):
            self._session.close()

    # --- extras -------------------------------------------------------------------

    def watch_links(self, callback: Callable[[str, bool], None]) -> Handle:
        """Call ``callback("<whatami>/<zid>", up)`` when a connection to another Zenoh
        node opens or closes (and for those open now)."""
        put = self._zenoh.SampleKind.PUT

        def on_event(event: Any) -> None:
            transport = event.transport
            self._guard(callback, f"{transport.whatami}/{transport.zid}", event.kind == put)

        declare = getattr(self._session.info, "declare_transport_events_listener", None)
        if declare is None:  # an older Zenoh without transport events: nothing to watch
            return _ZenohHandle(self, None)
        return self._keep(declare(on_event, history=True))

    def peers(self) -> int:
        """How many peers and routers this session is connected to."""
        info = self._session.info
        return len(info.peers_zid()) + len(info.routers_zid())

    # --- internals ----------------------------------------------------------------

    def _keep(self, obj: Any) -> Handle:
        handle = _ZenohHandle(self, obj)
        with self._lock:
            self._handles.append(handle)
        return handle

    def _forget(self, handle: _ZenohHandle) -> None:
        with self._lock:
            if handle in self._handles:
                self._handles.remove(handle)

    def _guard(self, callback: Callable[..., None], *args: Any) -> None:
        try:
            callback(*args)
        except Exception as error:
            self._note(error)

    def _note(self, error: Exception) -> None:
        self.callback_errors += 1
        self.last_error = f"{type(error).__name__}: {error}"


__all__ = ["ZenohBus", "ZenohUnavailable", "config_json", "mesh", "zenoh_config"]
