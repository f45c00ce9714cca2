"""``playcall console FLEET``: the operator console in a browser (docs/console.md).

Exit codes as everywhere: 0 ok,
2 invalid input or usage (a bad fleet file, a port in use), 3 internal error.
"""

from __future__ import annotations

import sys

import click

from playcall.cli._common import TEAM_MODE_OPTION

DEFAULT_PORT = 7480


@click.command("console")
@click.argument("fleet_file", type=click.Path(dir_okay=False))
@click.option(
    "--port",
    type=click.IntRange(0, 65535),
    default=DEFAULT_PORT,
    show_default=True,
    help="TCP port of the console (0: any free port).",
)
@click.option(
    "--host",
    default="127.0.0.1",
    show_default=True,
    help="Address to listen on. Anything but loopback exposes the console (and the "
    "operator key, over plain HTTP) to the network.",
)
@click.option(
    "--embedded/--zenoh",
    default=True,
    show_default=True,
    help="--embedded: simulate the fleet's vehicles in this process; --zenoh: join "
    "vehicles running elsewhere over Zenoh.",
)
@click.option(
    "--connect",
    multiple=True,
    metavar="ENDPOINT",
    help="--zenoh: connect as a client to this endpoint (e.g. a `playcall fleet --zenoh`) "
    "instead of listening on the fleet's zenoh.listen for vehicles (repeatable).",
)
@click.option(
    "--listen", multiple=True, metavar="ENDPOINT", help="--zenoh: listen here for vehicles."
)
@click.option(
    "--time-scale",
    type=click.FloatRange(0.01, 50.0),
    default=1.0,
    show_default=True,
    help="--embedded: simulated seconds per second (e.g. 5: five times faster).",
)
@click.option(
    "--log",
    "log_file",
    type=click.Path(dir_okay=False),
    help="Mission log (SQLite; default: <fleet>-console.db here).",
)
@click.option(
    "--design",
    multiple=True,
    type=click.Path(dir_okay=False),
    help="Also show this playbook in the design view (repeatable; e.g. a draft).",
)
@click.option("--script", is_flag=True, help="Play the fleet file's script of calls.")
@click.option(
    "--trust-proxy",
    multiple=True,
    metavar="ADDR",
    help="Honour X-Forwarded-For/-Proto only from this reverse proxy (an address or a "
    "network; repeatable, or a comma list). Default: trust no proxy headers.",
)
@click.option(
    "--cookie-secure",
    is_flag=True,
    help="Give the session cookie the Secure attribute (behind a TLS proxy).",
)
@TEAM_MODE_OPTION
def console_command(
    fleet_file: str,
    port: int,
    host: str,
    embedded: bool,
    connect: tuple[str, ...],
    listen: tuple[str, ...],
    time_scale: float,
    log_file: str | None,
    design: tuple[str, ...],
    script: bool,
    trust_proxy: tuple[str, ...],
    cookie_secure: bool,
    team_mode: str | None = None,
) -> None:
    """Serve the operator console of FLEET_FILE: call plays in a browser and watch the
    team react (map, vehicle cards, alerts, timelines), and read the playbooks'
    tables, specifications and realizability.

    Operators sign in with their name and key (the fleet file's operators:, else
    the fleet's operator key); observers see everything and can call nothing. Every
    call is signed with its operator's key and logged with who made it. Stop with
    Ctrl-C.
    """
    from pathlib import Path

    from playcall.console.app import Console
    from playcall.console.backend import ConsoleBackend, EmbeddedBackend, ZenohBackend
    from playcall.console.server import (
        ConsoleServer,
        allowed_hosts,
        bind,
        is_loopback,
        trusted_proxies,
    )
    from playcall.errors import plural
    from playcall.fleet.loader import load_fleet
    from playcall.playbook import load_playbook

    if embedded and (connect or listen):
        raise click.UsageError("--connect and --listen go with --zenoh")
    if not embedded and time_scale != 1.0:
        raise click.UsageError("--time-scale goes with --embedded (simulated vehicles)")
    proxies = trusted_proxies(trust_proxy)  # a bad address is a usage error, first
    fleet = load_fleet(fleet_file)
    key = fleet.key()
    operator_keys = fleet.operator_keys(key)
    extra = [load_playbook(path) for path in design]
    log_path = Path(log_file) if log_file else Path(f"{fleet.name}-console.db")
    if not is_loopback(host):
        click.echo(
            f"warning: the console listens on {host}, reachable from other machines; the "
            "operator key and the session cookie travel unencrypted over HTTP",
            err=True,
        )
    sock = bind(host, port)  # first: a port in use fails before the fleet starts
    backend: ConsoleBackend | None = None
    try:
        if embedded:
            count = plural(len(fleet.vehicles), "vehicle")
            click.echo(f"fleet {fleet.name}: preparing {count}", err=True)
            backend = EmbeddedBackend(
                fleet,
                key=key,
                log_path=log_path,
                time_scale=time_scale,
                operator_keys=operator_keys,
                team_mode=team_mode,
            )
        else:
            backend = ZenohBackend(
                fleet,
                key=key,
                log_path=log_path,
                connect=connect or None,
                listen=listen or None,
                operator_keys=operator_keys,
                team_mode=team_mode,
            )
        backend.start()
        console = Console(
            backend,
            design=extra,
            allowed_hosts=allowed_hosts(host),
            play_script=script,
            secure_cookie=cookie_secure,
        )
        server = ConsoleServer(console.app, host, sock=sock, trust_proxy=proxies)
        click.echo(f"fleet {fleet.name}: {backend.describe()}; mission log {log_path}")
        click.echo(f"console: {server.url}/  (Ctrl-C to stop)", nl=True)
        sys.stdout.flush()
        server.run()
    finally:
        sock.close()
        if backend is not None:
            backend.close()
    click.echo("console: stopped", err=True)


__all__ = ["console_command"]
