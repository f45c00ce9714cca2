"""Serving the console with uvicorn: in the foreground (``playcall console``) or in a
background thread (tests, embedding).

The listening socket is bound before uvicorn starts, so that port 0 (any free port)
works and a port in use is a clear error. Binding to anything but a loopback address
must be asked for; the Host header is then not restricted.

Proxy headers (``X-Forwarded-For``, ``X-Forwarded-Proto``) are ignored unless the TCP
peer is one of the trusted proxies (``trust_proxy``; none by default, whatever
uvicorn's own default or ``FORWARDED_ALLOW_IPS`` say): the address a request is
attributed to, and that wrong keys are counted against, is the TCP peer's.
"""

from __future__ import annotations

import ipaddress
import signal
import socket
import threading
import time
from collections.abc import Iterable, Sequence
from typing import Any

from playcall.errors import PlaycallError

LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "::1")


class ConsoleError(PlaycallError):
    """The console cannot be served as asked (e.g. the port is in use). Exit code 2."""


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def allowed_hosts(host: str) -> list[str] | None:
    """The Host headers the console answers (against DNS rebinding): loopback names when
    it listens on loopback, anything otherwise (None)."""
    if is_loopback(host):
        return ["127.0.0.1", "localhost", "[::1]"]
    return None


def trusted_proxies(values: Iterable[str]) -> tuple[str, ...]:
    """The trusted proxies of ``--trust-proxy`` (each value an address or a network,
    several separated by commas), normalised; :class:`ConsoleError` for anything else."""
    out: list[str] = []
    for value in values:
        for item in value.split(","):
            text = item.strip()
            if not text:
                continue
            try:
                network = ipaddress.ip_network(text.strip("[]"), strict=False)
            except ValueError:
                raise ConsoleError(
                    f"--trust-proxy {text!r} is not an IP address or network; give the "
                    "address of the reverse proxy, e.g. --trust-proxy 127.0.0.1 or "
                    "--trust-proxy 10.0.0.0/24"
                ) from None
            single = network.num_addresses == 1
            normal = str(network.network_address) if single else str(network)
            if normal not in out:
                out.append(normal)
    return tuple(out)


def bind(host: str, port: int) -> socket.socket:
    try:
        infos = socket.getaddrinfo(host.strip("[]"), port, type=socket.SOCK_STREAM)
    except socket.gaierror as error:
        raise ConsoleError(f"cannot listen on {host}: {error.strerror}") from None
    family, kind, proto, _, address = infos[0]
    sock = socket.socket(family, kind, proto)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(address)
        sock.listen(128)
    except OSError as error:
        sock.close()
        raise ConsoleError(
            f"cannot listen on {host}:{port}: {error.strerror} (is another console or "
            "program using the port? choose another with --port)"
        ) from None
    sock.set_inheritable(True)
    return sock


def ws_protocol() -> str:
    """uvicorn's WebSocket implementation: the sans-I/O one on websockets (no deprecated
    legacy API), else whatever uvicorn finds."""
    try:
        import uvicorn.protocols.websockets.websockets_sansio_impl  # noqa: F401
        import websockets  # noqa: F401
    except ImportError:  # pragma: no cover - older uvicorn, or no websockets
        return "auto"
    return "websockets-sansio"


class ConsoleServer:
    """uvicorn serving an ASGI app on ``host:port`` (port 0: a free port); proxy
    headers are honoured only from the ``trust_proxy`` addresses or networks."""

    def __init__(
        self,
        app: Any,
        host: str = "127.0.0.1",
        port: int = 0,
        *,
        sock: socket.socket | None = None,
        trust_proxy: Sequence[str] = (),
    ) -> None:
        import uvicorn

        self.host = host
        self.trust_proxy = trusted_proxies(trust_proxy)
        self.sock = sock if sock is not None else bind(host, port)
        self.port = int(self.sock.getsockname()[1])
        self.config = uvicorn.Config(
            app,
            log_level="warning",
            access_log=False,
            ws=ws_protocol(),
            lifespan="on",
            timeout_graceful_shutdown=2,
            server_header=False,
            # uvicorn trusts X-Forwarded-For from loopback by default: not here
            proxy_headers=bool(self.trust_proxy),
            forwarded_allow_ips=list(self.trust_proxy) or None,
        )
        self.server = uvicorn.Server(self.config)
        self._thread: threading.Thread | None = None

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}"

    def run(self) -> int | None:
        """Serve until SIGINT (Ctrl-C) or SIGTERM, then shut down gracefully; return the
        signal that stopped it (None: the server stopped by itself). Call from the main
        thread (uvicorn itself runs in a background thread, without signal handlers)."""
        stopped: list[int] = []
        done = threading.Event()

        def handler(signum: int, frame: Any) -> None:
            del frame
            stopped.append(signum)
            done.set()

        previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            self.start()
            while not done.wait(0.25):
                if self._thread is None or not self._thread.is_alive():
                    break
        finally:
            self.stop()
            for sig, old in previous.items():
                signal.signal(sig, old)
        return stopped[0] if stopped else None

    def start(self, timeout: float = 10.0) -> ConsoleServer:
        """Serve in a background thread; return once it accepts connections."""
        self._thread = threading.Thread(
            target=self.server.run, kwargs={"sockets": [self.sock]}, daemon=True, name="console"
        )
        self._thread.start()
        deadline = time.monotonic() + timeout
        while not self.server.started:
            if not self._thread.is_alive() or time.monotonic() > deadline:
                raise ConsoleError("the console's server did not start")
            time.sleep(0.01)
        return self

    def stop(self, timeout: float = 10.0) -> None:
        self.server.should_exit = True
        if self._thread is not None:
            self._thread.join(timeout)
            self._thread = None
        self.sock.close()

    def __enter__(self) -> ConsoleServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


__all__ = [
    "ConsoleError",
    "ConsoleServer",
    "allowed_hosts",
    "bind",
    "is_loopback",
    "trusted_proxies",
    "ws_protocol",
]
