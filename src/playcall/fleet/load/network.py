"""The fleet file's ``zenoh:`` (with ``tls:``), ``security:`` and ``log:`` (docs/fleet.md),
read by the first pass of the fleet loader: settings that refer to no other section."""

from __future__ import annotations

from pathlib import Path

from playcall.fleet.load.context import (
    ENDPOINT,
    LOG_KEYS,
    SECURITY_KEYS,
    TLS_KEYS,
    ZENOH_KEYS,
    Context,
)
from playcall.fleet.model import (
    DEFAULT_TLS_ENDPOINT,
    LogSettings,
    SecuritySettings,
    TlsSettings,
    ZenohSettings,
)
from playcall.nodereader import Entry


def read_zenoh(ctx: Context, top: dict[str, Entry]) -> ZenohSettings:
    default = ZenohSettings()
    entries = ctx.section(top, "zenoh", "zenoh", ZENOH_KEYS, "{listen: [tcp/127.0.0.1:7447]}")
    if entries is None:
        return default
    mode = default.mode
    if "mode" in entries:
        word = ctx.word(
            entries["mode"].value,
            "zenoh.mode",
            ("peer", "client"),
            "write mode: peer (vehicles are peers) or client (with a Zenoh router)",
        )
        if word is not None:
            mode = word  # type: ignore[assignment]
    tls = read_tls(ctx, entries)
    if tls is not None:  # nothing listens or connects in plain TCP
        default = ZenohSettings(
            listen=(DEFAULT_TLS_ENDPOINT,), connect=(DEFAULT_TLS_ENDPOINT,), tls=tls
        )
    listen = read_endpoints(ctx, entries, "listen", default.listen, tls="tls" in entries)
    connect = read_endpoints(ctx, entries, "connect", default.connect, tls="tls" in entries)

    def flag(key: str, default: bool) -> bool:
        if key not in entries:
            return default
        value = ctx.boolean(entries[key].value, f"zenoh.{key}", f"zenoh.{key}", "false")
        return bool(value) if value is not None else default

    multicast = flag("multicast_scouting", default.multicast_scouting)
    gossip = flag("gossip", default.gossip)
    lease = default.lease_ms
    if "lease_ms" in entries:
        number = ctx.integer(
            entries["lease_ms"].value, "zenoh.lease_ms", "zenoh.lease_ms", "1000", low=100
        )
        lease = number if number is not None else lease
    return ZenohSettings(mode, listen, connect, multicast, gossip, lease, tls)


def read_tls(ctx: Context, entries: dict[str, Entry]) -> TlsSettings | None:
    """``zenoh.tls: {ca, cert, key}``: PEM files relative to the fleet file, each
    checked now (exists, readable, PEM of the right kind; docs/fleet.md "TLS")."""
    from playcall.fleet.tls import check_pem_file

    example = "{ca: certs/ca.pem, cert: certs/fleet.pem, key: certs/fleet-key.pem}"
    section = ctx.section(entries, "tls", "zenoh.tls", TLS_KEYS, example, null_ok=False)
    if section is None:
        return None
    node = entries["tls"].value
    paths: dict[str, Path] = {}
    for field in TLS_KEYS:
        path = f"zenoh.tls.{field}"
        value = ctx.required(
            section,
            field,
            node,
            "zenoh.tls",
            f"zenoh.tls has no '{field}' (it needs ca, cert and key)",
            f"add '{field}: FILE.pem' (see docs/fleet.md, section TLS)",
        )
        if value is None:
            continue
        text = ctx.string(value, path, path, f"certs/{field}.pem")
        if text is None:
            continue
        resolved = (ctx.base / text).resolve()
        problem = check_pem_file(resolved, field, ctx.base / text)  # type: ignore[arg-type]
        if problem is not None:
            ctx.error(value, path, problem.code, problem.message, problem.fix)
            continue
        paths[field] = resolved
    if len(paths) != len(TLS_KEYS):
        return None
    return TlsSettings(paths["ca"], paths["cert"], paths["key"])


def read_endpoints(
    ctx: Context,
    entries: dict[str, Entry],
    key: str,
    default: tuple[str, ...],
    *,
    tls: bool = False,
) -> tuple[str, ...]:
    if key not in entries:
        return default
    path = f"zenoh.{key}"
    out: list[str] = []
    items = ctx.seq(entries[key].value, path, path, "[tcp/127.0.0.1:7447]")
    for index, item in enumerate(items or []):
        text = ctx.string(item, f"{path}[{index}]", "an endpoint", "tcp/127.0.0.1:7447")
        if text is None:
            continue
        match = ENDPOINT.match(text)
        if match is None or int(match.group(3)) > 65535:
            ctx.error(
                item,
                f"{path}[{index}]",
                "bad-endpoint",
                f"'{text}' is not a Zenoh endpoint PROTOCOL/HOST:PORT",
                "for example tcp/127.0.0.1:7447",
            )
            continue
        if tls and match.group(1) != "tls":
            ctx.error(
                item,
                f"{path}[{index}]",
                "plain-endpoint",
                f"'{text}' is not a TLS endpoint, and with zenoh.tls nothing may "
                f"{'listen' if key == 'listen' else 'connect'} in plain "
                f"{match.group(1).upper()}",
                f"write tls/{text.split('/', 1)[1]}",
            )
            continue
        out.append(text)
    return tuple(out)


def read_security(ctx: Context, top: dict[str, Entry]) -> SecuritySettings:
    default = SecuritySettings()
    entries = ctx.section(top, "security", "security", SECURITY_KEYS, "{window_s: 30}")
    if entries is None:
        return default
    window = (
        ctx.number_at(
            entries, "window_s", "security", "security.window_s", "30", low=0.1, high=3600
        )
        or default.window_s
    )
    skew = ctx.number_at(
        entries, "max_skew_s", "security", "security.max_skew_s", "1.0", low=0.0, high=3600
    )
    return SecuritySettings(window, skew if skew is not None else default.max_skew_s)


def read_log(ctx: Context, top: dict[str, Entry]) -> LogSettings:
    default = LogSettings()
    entries = ctx.section(top, "log", "log", LOG_KEYS, "{synchronous: NORMAL}")
    if entries is None:
        return default
    synchronous = default.synchronous
    states = default.states
    if "synchronous" in entries:
        word = ctx.word(
            entries["synchronous"].value,
            "log.synchronous",
            ("NORMAL", "FULL"),
            "write synchronous: NORMAL (survives a crash of the process) "
            "or FULL (also a power loss)",
            fold=True,
        )
        if word is not None:
            synchronous = word  # type: ignore[assignment]
    if "states" in entries:
        word = ctx.word(
            entries["states"].value,
            "log.states",
            ("changes", "all"),
            "write states: changes (log a state when it changes) or all",
        )
        if word is not None:
            states = word  # type: ignore[assignment]
    return LogSettings(synchronous, states)
