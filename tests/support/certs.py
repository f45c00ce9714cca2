"""Throw-away X.509 material for the TLS tests (the ``cryptography`` package).

:func:`make_pki` writes, into a directory, a fresh CA (``<name>-ca.pem`` and its key)
and one certificate it signs for ``127.0.0.1`` and ``localhost``, valid for server and
client authentication (``<name>.pem``, ``<name>-key.pem``): the files a fleet file's
``zenoh.tls`` names. Keys are EC P-256; everything is valid for a day.
"""

from __future__ import annotations

import datetime
import ipaddress
from dataclasses import dataclass
from pathlib import Path

from cryptography import x509
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

HOSTS = ("127.0.0.1", "localhost")


@dataclass(frozen=True, slots=True)
class Pki:
    """The files of one throw-away CA and one certificate it issued."""

    ca: Path
    ca_key: Path
    cert: Path
    key: Path


def _name(common_name: str) -> x509.Name:
    return x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, common_name)])


def _key_pem(key: ec.EllipticCurvePrivateKey) -> bytes:
    return key.private_bytes(
        serialization.Encoding.PEM,
        serialization.PrivateFormat.PKCS8,
        serialization.NoEncryption(),
    )


def _cert_pem(cert: x509.Certificate) -> bytes:
    return cert.public_bytes(serialization.Encoding.PEM)


def make_pki(directory: Path, name: str = "fleet", hosts: tuple[str, ...] = HOSTS) -> Pki:
    """A CA and a certificate for ``hosts``, written into ``directory``."""
    directory.mkdir(parents=True, exist_ok=True)
    now = datetime.datetime.now(datetime.UTC)
    start, end = now - datetime.timedelta(minutes=5), now + datetime.timedelta(days=1)
    ca_key = ec.generate_private_key(ec.SECP256R1())
    ca = (
        x509.CertificateBuilder()
        .subject_name(_name(f"{name} test CA"))
        .issuer_name(_name(f"{name} test CA"))
        .public_key(ca_key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(start)
        .not_valid_after(end)
        .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
        .add_extension(
            x509.KeyUsage(
                digital_signature=True,
                content_commitment=False,
                key_encipherment=False,
                data_encipherment=False,
                key_agreement=False,
                key_cert_sign=True,
                crl_sign=True,
                encipher_only=False,
                decipher_only=False,
            ),
            critical=True,
        )
        .sign(ca_key, hashes.SHA256())
    )
    key = ec.generate_private_key(ec.SECP256R1())
    names: list[x509.GeneralName] = []
    for host in hosts:
        try:
            names.append(x509.IPAddress(ipaddress.ip_address(host)))
        except ValueError:
            names.append(x509.DNSName(host))
    cert = (
        x509.CertificateBuilder()
        .subject_name(_name(name))
        .issuer_name(ca.subject)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(start)
        .not_valid_after(end)
        .add_extension(x509.SubjectAlternativeName(names), critical=False)
        .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
        .add_extension(
            x509.ExtendedKeyUsage(
                [ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH]
            ),
            critical=False,
        )
        .sign(ca_key, hashes.SHA256())
    )
    pki = Pki(
        directory / f"{name}-ca.pem",
        directory / f"{name}-ca-key.pem",
        directory / f"{name}.pem",
        directory / f"{name}-key.pem",
    )
    pki.ca.write_bytes(_cert_pem(ca))
    pki.ca_key.write_bytes(_key_pem(ca_key))
    pki.cert.write_bytes(_cert_pem(cert))
    pki.key.write_bytes(_key_pem(key))
    pki.key.chmod(0o600)
    pki.ca_key.chmod(0o600)
    return pki


def encrypted_key_pem(path: Path, passphrase: bytes = b"secret") -> bytes:
    """The key at ``path`` re-encoded with a passphrase (PKCS#8, encrypted)."""
    key = serialization.load_pem_private_key(path.read_bytes(), password=None)
    return key.private_bytes(
        serialization.Encoding.PEM,
        serialization.PrivateFormat.PKCS8,
        serialization.BestAvailableEncryption(passphrase),
    )


def der_certificate(path: Path) -> bytes:
    """The certificate at ``path`` in DER (not PEM)."""
    return x509.load_pem_x509_certificate(path.read_bytes()).public_bytes(
        serialization.Encoding.DER
    )


__all__ = ["HOSTS", "Pki", "der_certificate", "encrypted_key_pem", "make_pki"]
