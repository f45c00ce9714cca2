"""The fleet over Zenoh's TLS transport (docs/fleet.md, "TLS").

The fleet file's ``zenoh.tls`` is checked strictly (located errors with fixes, exit 2);
with it, vehicles and operator run over mutual TLS on loopback end to end, nothing
listens in plain TCP, and a node without a certificate of the fleet's CA can neither
join nor deliver a call, although it holds the operator key. The certificates are made
for each test session by :mod:`tests.support.certs` (and, for the documented openssl
commands, by openssl itself).
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import pytest
from click.testing import CliRunner

pytest.importorskip("cryptography")
pytest.importorskip("zenoh")

import psutil

from playcall.cli import main
from playcall.errors import InputError
from playcall.fleet.loader import load_fleet, parse_fleet
from playcall.fleet.model import FleetError, TlsSettings, ZenohSettings
from playcall.fleet.operator import Operator
from playcall.fleet.runner import ProcessFleet
from playcall.fleet.tls import check_pem_file
from playcall.fleet.zenohbus import ZenohBus, ZenohUnavailable, config_json
from tests.support.certs import Pki, der_certificate, encrypted_key_pem, make_pki
from tests.test_fleet_helpers import (
    ROOT,
    controller_file,
    eventually,
    fleet_yaml,
    free_port,
    isr_controller,
)

WAIT = 8.0
VEHICLES = ("uav-1", "uav-2", "uav-3")
TLS_LINE = "  tls: {ca: certs/fleet-ca.pem, cert: certs/fleet.pem, key: certs/fleet-key.pem}\n"


def tls_fleet_text(directory: Path, port: int, tls_line: str = TLS_LINE) -> str:
    """The helpers' ISR fleet with tls/ endpoints and ``zenoh.tls``."""
    text = fleet_yaml(controller=controller_file(directory), port=port, extra=tls_line)
    return text.replace(f"tcp/127.0.0.1:{port}", f"tls/127.0.0.1:{port}")


def write_tls_fleet(directory: Path, port: int, tls_line: str = TLS_LINE) -> Path:
    path = directory / "fleet.yaml"
    path.write_text(tls_fleet_text(directory, port, tls_line), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def pki(tmp_path_factory: pytest.TempPathFactory) -> Pki:
    return make_pki(tmp_path_factory.mktemp("pki") / "certs")


def _with_certs(directory: Path, pki: Pki) -> Path:
    """``directory`` with a copy of the certificates in ``certs/``."""
    certs = directory / "certs"
    if not certs.exists():
        shutil.copytree(pki.cert.parent, certs)
    return directory


def _errors(directory: Path, text: str) -> list[tuple[int, str, str, str]]:
    path = directory / "fleet.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as caught:
        load_fleet(path)
    out = []
    for d in caught.value.diagnostics:
        assert d.location.file == str(path)
        out.append((d.location.line, d.location.field, d.code, d.message + " | " + d.fix))
    return out


# --- the fleet file ------------------------------------------------------------------


def test_tls_paths_are_relative_to_the_fleet_file_and_endpoints_default_to_tls(
    tmp_path: Path, pki: Pki
) -> None:
    directory = _with_certs(tmp_path, pki)
    text = tls_fleet_text(directory, 7447)
    text = re.sub(r"  (listen|connect): \[tls/[^\]]*\]\n", "", text)
    fleet = parse_fleet(text, str(directory / "fleet.yaml"))
    tls = fleet.zenoh.tls
    assert tls == TlsSettings(
        (directory / "certs" / "fleet-ca.pem").resolve(),
        (directory / "certs" / "fleet.pem").resolve(),
        (directory / "certs" / "fleet-key.pem").resolve(),
    )
    assert fleet.zenoh.listen == ("tls/127.0.0.1:7447",)
    assert fleet.zenoh.connect == ("tls/127.0.0.1:7447",)
    # without tls nothing changes
    plain = parse_fleet(fleet_yaml(port=7447), str(directory / "plain.yaml"))
    assert plain.zenoh.tls is None and plain.zenoh.listen == ("tcp/127.0.0.1:7447",)


def test_every_participant_is_configured_for_mutual_tls_only(tmp_path: Path, pki: Pki) -> None:
    fleet = load_fleet(write_tls_fleet(_with_certs(tmp_path, pki), 7447))
    for role in ("operator", "vehicle", "tool"):
        config = config_json(fleet.zenoh, role)  # type: ignore[arg-type]
        assert config["transport/link/protocols"] == ["tls"]
        section = config["transport/link/tls"]
        assert section["enable_mtls"] is True and section["verify_name_on_connect"] is True
        assert section["root_ca_certificate"] == str(fleet.zenoh.tls.ca)  # type: ignore[union-attr]
        assert section["connect_certificate"] == section["listen_certificate"]
        assert all(
            e.startswith("tls/") for e in config["listen/endpoints"] + config["connect/endpoints"]
        )
    assert config_json(fleet.zenoh, "operator")["listen/endpoints"] == ["tls/127.0.0.1:7447"]
    with pytest.raises(FleetError, match=r"tls/HOST:PORT, not tcp/127\.0\.0\.1:9; use tls/127"):
        config_json(fleet.zenoh, "vehicle", connect=["tcp/127.0.0.1:9"])
    with pytest.raises(FleetError, match=r"not udp/127\.0\.0\.1:9"):
        config_json(fleet.zenoh, "operator", listen=["udp/127.0.0.1:9"])
    assert "transport/link/tls" not in config_json(ZenohSettings(), "operator")


def _line_of(text: str, needle: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


@pytest.mark.parametrize(
    ("case", "field", "code", "says"),
    [
        ("missing", "zenoh.tls.ca", "file-not-found", "CA certificate file not found"),
        ("directory", "zenoh.tls.cert", "unreadable-file", "is not a regular file"),
        ("garbage", "zenoh.tls.cert", "not-pem", "is not PEM"),
        ("der", "zenoh.tls.ca", "not-pem", "if it is DER, convert it: openssl x509 -inform DER"),
        ("bad-base64", "zenoh.tls.key", "not-pem", "is not PEM"),
        ("key-as-cert", "zenoh.tls.cert", "not-a-certificate", "holds no certificate"),
        ("cert-as-key", "zenoh.tls.key", "not-a-key", "holds no private key"),
        ("ca-with-key", "zenoh.tls.ca", "key-in-certificate", "never hand out the CA's key"),
        ("encrypted", "zenoh.tls.key", "encrypted-key", "openssl pkey -in"),
        ("no-key", "zenoh.tls.key", "missing-key", "it needs ca, cert and key"),
        ("typo", "zenoh.tls.crt", "unknown-key", "did you mean 'cert'?"),
        ("not-a-mapping", "zenoh.tls", "wrong-type", "zenoh.tls must be a mapping"),
        ("tcp-listen", "zenoh.listen[0]", "plain-endpoint", "write tls/127.0.0.1:"),
    ],
)
def test_a_bad_tls_section_is_an_error_of_the_fleet_file(
    tmp_path: Path, pki: Pki, case: str, field: str, code: str, says: str
) -> None:
    directory = _with_certs(tmp_path, pki)
    certs = directory / "certs"
    line = TLS_LINE
    if case == "missing":
        line = line.replace("certs/fleet-ca.pem", "certs/nowhere.pem")
    elif case == "directory":
        line = line.replace("certs/fleet.pem", "certs")
    elif case == "garbage":
        (certs / "fleet.pem").write_text("just some text\n", encoding="utf-8")
    elif case == "der":
        (certs / "fleet-ca.pem").write_bytes(der_certificate(pki.ca))
    elif case == "bad-base64":
        (certs / "fleet-key.pem").write_text(
            "-----BEGIN PRIVATE KEY-----\n!!!!\n-----END PRIVATE KEY-----\n", encoding="utf-8"
        )
    elif case == "key-as-cert":
        line = line.replace("cert: certs/fleet.pem", "cert: certs/fleet-key.pem")
    elif case == "cert-as-key":
        line = line.replace("key: certs/fleet-key.pem", "key: certs/fleet.pem")
    elif case == "ca-with-key":
        (certs / "fleet-ca.pem").write_bytes(pki.ca.read_bytes() + pki.ca_key.read_bytes())
    elif case == "encrypted":
        (certs / "fleet-key.pem").write_bytes(encrypted_key_pem(pki.key))
    elif case == "no-key":
        line = line.replace(", key: certs/fleet-key.pem", "")
    elif case == "typo":
        line = line.replace("cert:", "crt:")
    elif case == "not-a-mapping":
        line = "  tls: certs/fleet.pem\n"
    port = free_port()
    text = tls_fleet_text(directory, port, line)
    if case == "tcp-listen":
        text = text.replace(f"listen: [tls/127.0.0.1:{port}]", f"listen: [tcp/127.0.0.1:{port}]")
    errors = _errors(directory, text)
    if case == "typo":  # the unknown key, and the one it should have been
        assert errors[0][1:3] == ("zenoh.tls.cert", "missing-key")
        errors = errors[1:]
    assert [(f, c) for _, f, c, _ in errors] == [(field, code)], errors
    where, _, _, message = errors[0]
    needle = "listen:" if case == "tcp-listen" else "tls:"
    assert where == _line_of(text, needle)
    assert says in message
    assert " | " in message and not message.endswith(" | ")  # every error has a fix


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads files whatever their mode")
def test_an_unreadable_key_is_reported(tmp_path: Path, pki: Pki) -> None:
    directory = _with_certs(tmp_path, pki)
    (directory / "certs" / "fleet-key.pem").chmod(0)
    errors = _errors(directory, tls_fleet_text(directory, free_port()))
    assert [(f, c) for _, f, c, _ in errors] == [("zenoh.tls.key", "unreadable-file")]
    assert "cannot read the private key file" in errors[0][3]


def test_the_cli_exits_2_with_located_errors_and_no_traceback(tmp_path: Path, pki: Pki) -> None:
    directory = _with_certs(tmp_path, pki)
    (directory / "certs" / "fleet-key.pem").write_text("not a key\n", encoding="utf-8")
    path = write_tls_fleet(directory, free_port())
    line = _line_of(path.read_text(encoding="utf-8"), "tls:")
    result = CliRunner().invoke(main, ["status", "--fleet", str(path)])
    assert result.exit_code == 2, result.output
    assert re.search(rf"fleet\.yaml:{line}:\d+: error \[zenoh\.tls\.key\]: ", result.output)
    assert "fix: give a PEM file" in result.output
    assert "Traceback" not in result.output
    # a plain endpoint on the command line of a TLS fleet: exit 2, nothing opened
    (directory / "certs" / "fleet-key.pem").write_bytes(pki.key.read_bytes())
    result = CliRunner().invoke(
        main,
        [
            "call",
            "SearchForest",
            "--vehicle",
            "uav-1",
            "--fleet",
            str(path),
            "--connect",
            "tcp/127.0.0.1:9",
        ],
    )
    assert result.exit_code == 2, result.output
    assert "the fleet uses TLS" in result.output and "use tls/127.0.0.1:9" in result.output


def test_the_documented_openssl_commands_make_certificates_zenoh_accepts(
    tmp_path: Path,
) -> None:
    """docs/fleet.md's openssl recipe, run as written: its files pass the fleet file's
    checks and carry a message between two Zenoh sessions over mutual TLS."""
    if shutil.which("openssl") is None:
        pytest.skip("openssl is not installed")
    docs = (ROOT / "docs" / "fleet.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```sh\n(.*?)```", docs, re.S)
    recipe = next(b for b in blocks if "openssl req" in b)
    done = subprocess.run(
        ["bash", "-euc", recipe],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    certs = tmp_path / "certs"
    for role, name in (("ca", "ca.pem"), ("cert", "fleet.pem"), ("key", "fleet-key.pem")):
        assert check_pem_file(certs / name, role) is None, name  # type: ignore[arg-type]
    port = free_port()
    settings = ZenohSettings(
        listen=(f"tls/127.0.0.1:{port}",),
        connect=(f"tls/127.0.0.1:{port}",),
        tls=TlsSettings(certs / "ca.pem", certs / "fleet.pem", certs / "fleet-key.pem"),
    )
    _assert_delivers(settings, port)


def _assert_delivers(settings: ZenohSettings, port: int) -> None:
    hub = ZenohBus.open(settings, "operator")
    got: list[bytes] = []
    try:
        hub.subscribe("tls-test/**", lambda key, payload: got.append(payload))
        tool = ZenohBus.open(settings, "tool")
        try:
            assert eventually(lambda: (tool.publish("tls-test/x", b"hello"), bool(got))[1], 5.0)
        finally:
            tool.close()
    finally:
        hub.close()
    assert got[0] == b"hello"


# --- a fleet over TLS, end to end ------------------------------------------------------------


@pytest.fixture(scope="module")
def field(tmp_path_factory: pytest.TempPathFactory, pki: Pki) -> Iterator[ProcessFleet]:
    directory = _with_certs(tmp_path_factory.mktemp("tls-fleet"), pki)
    fleet = load_fleet(write_tls_fleet(directory, free_port()))
    controller = isr_controller()
    runner = ProcessFleet(
        fleet,
        workdir=directory / "work",
        log_path=directory / "mission.db",
        controllers={v: controller for v in VEHICLES},
    )
    try:
        runner.start()
        up = runner.monitor.wait_until(
            lambda m: all(s.alive and s.state is not None for s in m.snapshot()), 30.0
        )
        assert up, "\n".join(runner.stderr_of(v) for v in VEHICLES)
        yield runner
    finally:
        runner.close()


def test_calls_are_acknowledged_and_states_flow_over_tls(field: ProcessFleet) -> None:
    assert field.listen[0].startswith("tls/127.0.0.1:")
    assert field.bus.peers() == 3  # each vehicle's TLS link to the operator
    monitor = field.monitor
    call = field.operator.call("SearchForest", vehicle="uav-3")
    assert monitor.wait_until(lambda m: m.acknowledged(call, ["uav-3"])["uav-3"], WAIT)
    assert monitor.status("uav-3").play == "SearchForest"
    before = {v: (monitor.status(v).state or {}).get("seq", -1) for v in VEHICLES}
    assert monitor.wait_until(
        lambda m: all((m.status(v).state or {}).get("seq", -1) >= before[v] + 2 for v in VEHICLES),
        WAIT,
    ), "periodic states keep arriving from every vehicle"


def test_nothing_listens_in_plain_tcp(field: ProcessFleet) -> None:
    port = int(field.listen[0].rsplit(":", 1)[1])
    for vehicle in VEHICLES:
        process = psutil.Process(field.processes[vehicle].pid)
        listening = [c for c in process.net_connections("inet") if c.status == "LISTEN"]
        assert listening == [], f"{vehicle} listens on {listening}"
    mine = [
        c.laddr
        for c in psutil.Process().net_connections("inet")
        if c.status == "LISTEN" and c.laddr.port == port
    ]
    assert [a.ip for a in mine] == ["127.0.0.1"]
    # a plain-TCP Zenoh client at the operator's port gets no session ...
    plain = ZenohSettings(mode="client", connect=(f"tcp/127.0.0.1:{port}",))
    with pytest.raises(ZenohUnavailable):
        ZenohBus.open(plain, "tool").close()
    assert field.bus.peers() == 3


def test_a_node_without_a_certificate_of_the_fleet_ca_cannot_join_or_deliver_a_call(
    field: ProcessFleet, tmp_path: Path, pki: Pki
) -> None:
    """Three outsiders, all holding the operator key: a stranger with its own CA, one
    that trusts the fleet's CA but shows its own certificate (mutual TLS refuses it),
    and one with no certificate at all. None joins; a member with the fleet's files,
    run the same way, delivers its call (the control)."""
    rogue = make_pki(tmp_path / "rogue", name="rogue")
    settings = field.fleet.zenoh
    assert settings.tls is not None
    outsiders = {
        "own CA": replace(settings, tls=TlsSettings(rogue.ca, rogue.cert, rogue.key)),
        "trusts our CA": replace(settings, tls=TlsSettings(settings.tls.ca, rogue.cert, rogue.key)),
    }
    for name, outsider in outsiders.items():
        with pytest.raises(ZenohUnavailable):  # a client needs its link: refused
            ZenohBus.open(outsider, "tool").close()
        bus = ZenohBus.open(outsider, "vehicle")  # a peer opens, but no link comes up
        try:
            operator = Operator(field.fleet, bus, key=field.key)
            call = operator.make_call("SearchForest", vehicle="uav-1")
            deadline = time.monotonic() + 1.5
            while time.monotonic() < deadline:
                operator.send(call)
                time.sleep(0.1)
            assert bus.peers() == 0, name
            assert not field.monitor.acknowledged(call, ["uav-1"])["uav-1"], name
        finally:
            bus.close()
    assert field.bus.peers() == 3
    bare = ZenohSettings(mode="client", connect=settings.connect)  # TLS without a certificate
    with pytest.raises(ZenohUnavailable):
        ZenohBus.open(bare, "tool").close()
    member = ZenohBus.open(settings, "tool")
    try:
        call = Operator(field.fleet, member, key=field.key).call("SearchForest", vehicle="uav-1")
        assert field.monitor.wait_until(lambda m: m.acknowledged(call, ["uav-1"])["uav-1"], WAIT)
    finally:
        member.close()


def test_playcall_call_and_status_run_over_tls(field: ProcessFleet) -> None:
    fleet_file = str(field.fleet.source)
    command = [sys.executable, "-m", "playcall.cli"]
    call = subprocess.run(
        [
            *command,
            "call",
            "TrackTargetBC",
            "--team",
            "bc-team",
            "--fleet",
            fleet_file,
            "--wait",
            "5",
        ],
        capture_output=True,
        text=True,
        timeout=30,
        check=False,
    )
    assert call.returncode == 0, call.stdout + call.stderr
    assert "uav-1: accepted; play TrackTargetBC" in call.stdout
    assert "uav-2: accepted; play TrackTargetBC" in call.stdout
    status = subprocess.run(
        [*command, "status", "--fleet", fleet_file, "--format", "json"],
        capture_output=True,
        text=True,
        timeout=30,
        check=False,
    )
    assert status.returncode == 0, status.stdout + status.stderr
    assert '"alive": true' in status.stdout and "TrackTargetBC" in status.stdout


def test_contracts_mode_vehicles_mesh_over_tls_only(tmp_path: Path, pki: Pki) -> None:
    """In contracts mode the vehicles hear each other directly (fleet.zenohbus.mesh): each
    listens on an ephemeral port, over TLS like everything else, and a message of one
    reaches the other through no relay but the gossip the operator spreads."""
    from playcall.fleet.zenohbus import mesh

    directory = _with_certs(tmp_path, pki)
    settings = load_fleet(write_tls_fleet(directory, free_port())).zenoh
    hub_settings, _ = mesh(settings, "operator", None)
    vehicle_settings, listen = mesh(settings, "vehicle", None)
    assert hub_settings.gossip and vehicle_settings.gossip
    assert listen is not None and [e.split(":")[0] for e in listen] == ["tls/127.0.0.1"]
    assert config_json(vehicle_settings, "vehicle", listen=listen)["transport/link/protocols"] == [
        "tls"
    ]
    hub = ZenohBus.open(hub_settings, "operator")
    a = ZenohBus.open(vehicle_settings, "vehicle", listen=listen)
    b = ZenohBus.open(vehicle_settings, "vehicle", listen=listen)
    got: list[bytes] = []
    try:
        b.subscribe("mesh-test/**", lambda key, payload: got.append(payload))
        assert eventually(lambda: (a.publish("mesh-test/x", b"token"), bool(got))[1], 10.0)
        hub.close()  # the operator gone: the vehicles still hear each other
        got.clear()
        assert eventually(lambda: (a.publish("mesh-test/x", b"token"), bool(got))[1], 10.0)
    finally:
        for bus in (a, b, hub):
            with contextlib.suppress(Exception):
                bus.close()
