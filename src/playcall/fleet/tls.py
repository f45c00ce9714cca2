"""TLS for the fleet's Zenoh links (docs/fleet.md, "TLS").

A fleet file with ``zenoh.tls: {ca, cert, key}`` runs every Zenoh link over TLS with
mutual authentication: every listener and every connect endpoint is ``tls/HOST:PORT``,
each participant (operator, vehicles, tools) presents ``cert`` and accepts only peers
whose certificate the fleet's CA signed. Nothing listens on plain TCP: Zenoh is also
told to open no link of another protocol.

This module checks the three files strictly when the fleet file is read (a missing,
unreadable or non-PEM file is an error of the fleet file, with its line), checks
endpoints given on the command line, and builds Zenoh's ``transport/link/tls``
configuration. It parses PEM itself (armour and base64 only), so it needs nothing
beyond the standard library; whether a certificate is valid, signed by the CA and
names the right host is Zenoh's TLS handshake's business.
"""

from __future__ import annotations

import base64
import binascii
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from playcall.fleet.model import FleetError, TlsSettings

PROTOCOL = "tls"
PemRole = Literal["ca", "cert", "key"]

_BLOCK = re.compile(rb"-----BEGIN ([A-Z0-9 ]+)-----\r?\n(.*?)-----END ([A-Z0-9 ]+)-----", re.DOTALL)
_CERTIFICATE = "CERTIFICATE"
_ENCRYPTED = "ENCRYPTED PRIVATE KEY"
_KEYS = ("PRIVATE KEY", "RSA PRIVATE KEY", "EC PRIVATE KEY", _ENCRYPTED)
MAX_PEM_BYTES = 1 << 20
"""A certificate chain or key file larger than this is not one (1 MiB)."""


@dataclass(frozen=True, slots=True)
class PemProblem:
    """Why a file cannot serve as ``role``: a message and a fix for the diagnostic."""

    code: str
    message: str
    fix: str


@dataclass(frozen=True, slots=True)
class PemBlock:
    label: str
    der: bytes
    encrypted: bool = False


def pem_blocks(data: bytes) -> list[PemBlock] | None:
    """The PEM blocks of ``data``, or None when some block is malformed (mismatched
    armour, bad base64, not DER)."""
    out: list[PemBlock] = []
    for match in _BLOCK.finditer(data):
        label, body, end = match.group(1), match.group(2), match.group(3)
        if label != end:
            return None
        lines = body.splitlines()
        encrypted = any(line.startswith(b"Proc-Type:") and b"ENCRYPTED" in line for line in lines)
        payload = b"".join(line.strip() for line in lines if b":" not in line)
        try:
            der = base64.b64decode(payload, validate=True)
        except (binascii.Error, ValueError):
            return None
        if not der or der[0] != 0x30:  # every certificate and key is a DER SEQUENCE
            return None
        out.append(PemBlock(label.decode("ascii"), der, encrypted))
    return out


_WHAT = {
    "ca": "the CA certificate",
    "cert": "the certificate",
    "key": "the private key",
}
_MAKE = "see docs/fleet.md, section TLS, to make them with openssl"


def check_pem_file(path: Path, role: PemRole, shown: Path | None = None) -> PemProblem | None:
    """None when ``path`` is a readable PEM file fit for ``role``: ``ca`` and ``cert``
    hold certificates (and no private key: a CA's key must never travel to the
    vehicles), ``key`` exactly one unencrypted private key (Zenoh cannot ask for a
    passphrase). Messages name the file as ``shown`` (default: ``path``)."""
    what = _WHAT[role]
    real, path = path, shown if shown is not None else path
    if not real.exists():
        return PemProblem(
            "file-not-found",
            f"{what} file not found: {path}",
            f"check the path (relative to the fleet file), or make the files: {_MAKE}",
        )
    if not real.is_file():
        return PemProblem(
            "unreadable-file",
            f"{what} file {path} is not a regular file",
            "give the path of a PEM file",
        )
    try:
        with real.open("rb") as stream:
            data = stream.read(MAX_PEM_BYTES + 1)
    except OSError as error:
        return PemProblem(
            "unreadable-file",
            f"cannot read {what} file {path}: {error.strerror or error}",
            "make it readable by the user who runs playcall (e.g. chmod 600 and chown)",
        )
    blocks = pem_blocks(data) if len(data) <= MAX_PEM_BYTES else None
    if not blocks:
        hint = (
            "convert it: openssl x509 -inform DER -in FILE -out FILE.pem"
            if role != "key"
            else "convert it: openssl pkey -inform DER -in FILE -out FILE.pem"
        )
        return PemProblem(
            "not-pem",
            f"{what} file {path} is not PEM (no well-formed -----BEGIN ...----- block)",
            f"give a PEM file; if it is DER, {hint}",
        )
    labels = [b.label for b in blocks]
    has_key = any(label in _KEYS for label in labels)
    if role in ("ca", "cert"):
        if _CERTIFICATE not in labels:
            return PemProblem(
                "not-a-certificate",
                f"{what} file {path} holds no certificate "
                f"(it holds {', '.join(sorted({b.label for b in blocks}))})",
                "give the certificate file (-----BEGIN CERTIFICATE-----)"
                + ("; the key goes in key:" if has_key else ""),
            )
        if has_key:
            return PemProblem(
                "key-in-certificate",
                f"{what} file {path} also holds a private key",
                "keep only the certificate in it: "
                f"openssl x509 -in {path} -out {path.with_name(path.stem + '-cert.pem')}"
                + ("; never hand out the CA's key" if role == "ca" else "")
                + " (the participant's key goes in key:)",
            )
        return None
    keys = [b for b in blocks if b.label in _KEYS]
    if not keys:
        return PemProblem(
            "not-a-key",
            f"{what} file {path} holds no private key "
            f"(it holds {', '.join(sorted({b.label for b in blocks}))})",
            "give the key file (-----BEGIN PRIVATE KEY-----); the certificate goes in cert:",
        )
    if len(keys) > 1:
        return PemProblem(
            "not-a-key",
            f"{what} file {path} holds {len(keys)} private keys",
            "keep one key in it, the key of the certificate given in cert:",
        )
    if keys[0].encrypted or keys[0].label == _ENCRYPTED:
        return PemProblem(
            "encrypted-key",
            f"{what} {path} is encrypted; Zenoh cannot ask for its passphrase",
            f"decrypt it: openssl pkey -in {path} -out {path.with_name(path.stem + '-plain.pem')}"
            ", and protect the file instead (chmod 600)",
        )
    return None


def plain_endpoints(endpoints: Iterable[str]) -> list[str]:
    """The endpoints that would not use TLS."""
    return [e for e in endpoints if not e.startswith(f"{PROTOCOL}/")]


def tls_endpoint(endpoint: str) -> str:
    """``endpoint`` with the ``tls`` protocol (the suggestion of a fix)."""
    rest = endpoint.split("/", 1)[1] if "/" in endpoint else endpoint
    return f"{PROTOCOL}/{rest}"


def require_tls(endpoints: Iterable[str], source: Path | str | None = None) -> None:
    """Raise :class:`FleetError` when an endpoint (given on the command line, say) is
    not ``tls/`` although the fleet uses TLS: nothing may listen or connect in plain
    TCP."""
    plain = plain_endpoints(endpoints)
    if plain:
        where = f" ({source})" if source else ""
        raise FleetError(
            f"the fleet uses TLS (zenoh.tls in its file{where}), so every endpoint must be "
            f"tls/HOST:PORT, not {', '.join(plain)}; use {tls_endpoint(plain[0])}"
        )


def zenoh_tls_json(tls: TlsSettings) -> dict[str, Any]:
    """Zenoh's ``transport/link/tls`` section: the CA that authenticates peers, this
    participant's certificate and key on both sides of a link, mutual TLS, and the
    server's name checked against the endpoint's host."""
    return {
        "root_ca_certificate": str(tls.ca),
        "listen_certificate": str(tls.cert),
        "listen_private_key": str(tls.key),
        "connect_certificate": str(tls.cert),
        "connect_private_key": str(tls.key),
        "enable_mtls": True,
        "verify_name_on_connect": True,
    }


__all__ = [
    "PemProblem",
    "check_pem_file",
    "pem_blocks",
    "plain_endpoints",
    "require_tls",
    "tls_endpoint",
    "zenoh_tls_json",
]
