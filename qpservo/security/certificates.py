"""A private certificate authority and the certificates it signs (X.509, ECDSA P-256).

Every certificate names its role as the subject common name: the router's access
control matches sessions by it (`cert_common_names`). The router's certificate also
carries the host names and addresses a client may dial as subject alternative names,
since TLS clients check the name they connected to against them.
"""

from __future__ import annotations

import datetime as dt
import ipaddress
import os
from dataclasses import dataclass
from pathlib import Path

from cryptography import x509
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

from qpservo.errors import InvalidConfigError

PrivateKey = ec.EllipticCurvePrivateKey


@dataclass(frozen=True)
class Validity:
    """When a certificate may be used: [not_before, not_after] in UTC."""

    not_before: dt.datetime
    not_after: dt.datetime

    @staticmethod
    def days_from_now(days: int) -> Validity:
        """Valid from a minute ago (clock skew) for `days` days."""
        if days < 1:
            raise InvalidConfigError(f"certificates must be valid for at least 1 day, got --days {days}")
        now = dt.datetime.now(dt.UTC)
        return Validity(now - dt.timedelta(minutes=1), now + dt.timedelta(days=days))


@dataclass(frozen=True)
class Issued:
    """A certificate and its private key."""

    certificate: x509.Certificate
    key: PrivateKey

    def certificate_pem(self) -> bytes:
        return self.certificate.public_bytes(serialization.Encoding.PEM)

    def key_pem(self) -> bytes:
        return self.key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                                      serialization.NoEncryption())


def _name(common_name: str) -> x509.Name:
    return x509.Name([x509.NameAttribute(NameOID.ORGANIZATION_NAME, "qpservo"),
                      x509.NameAttribute(NameOID.COMMON_NAME, common_name)])


def _alt_name(host: str) -> x509.GeneralName:
    """An IP address entry when `host` parses as one, a DNS name otherwise."""
    try:
        return x509.IPAddress(ipaddress.ip_address(host))
    except ValueError:
        return x509.DNSName(host)


def make_ca(validity: Validity, common_name: str = "qpservo CA") -> Issued:
    """A self-signed CA that may sign end-entity certificates only (path length 0)."""
    key = ec.generate_private_key(ec.SECP256R1())
    certificate = (
        x509.CertificateBuilder()
        .subject_name(_name(common_name)).issuer_name(_name(common_name))
        .public_key(key.public_key()).serial_number(x509.random_serial_number())
        .not_valid_before(validity.not_before).not_valid_after(validity.not_after)
        .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
        .add_extension(x509.KeyUsage(digital_signature=True, key_cert_sign=True, crl_sign=True,
                                     content_commitment=False, key_encipherment=False, data_encipherment=False,
                                     key_agreement=False, encipher_only=False, decipher_only=False), critical=True)
        .add_extension(x509.SubjectKeyIdentifier.from_public_key(key.public_key()), critical=False)
        .sign(key, hashes.SHA256())
    )
    return Issued(certificate, key)


def issue(ca: Issued, common_name: str, hosts: list[str], validity: Validity) -> Issued:
    """An end-entity certificate for `common_name`, usable as TLS server and client,
    naming `hosts` (DNS names or IP addresses) as subject alternative names (at least the
    common name itself, which rustls requires of a well-formed certificate)."""
    key = ec.generate_private_key(ec.SECP256R1())
    names = [_alt_name(h) for h in dict.fromkeys(hosts or [common_name])]
    certificate = (
        x509.CertificateBuilder()
        .subject_name(_name(common_name)).issuer_name(ca.certificate.subject)
        .public_key(key.public_key()).serial_number(x509.random_serial_number())
        .not_valid_before(validity.not_before).not_valid_after(validity.not_after)
        .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
        .add_extension(x509.KeyUsage(digital_signature=True, key_encipherment=False, key_cert_sign=False,
                                     crl_sign=False, content_commitment=False, data_encipherment=False,
                                     key_agreement=False, encipher_only=False, decipher_only=False), critical=True)
        .add_extension(x509.ExtendedKeyUsage([ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH]),
                       critical=False)
        .add_extension(x509.SubjectAlternativeName(names), critical=False)
        .add_extension(x509.AuthorityKeyIdentifier.from_issuer_public_key(ca.key.public_key()), critical=False)
        .sign(ca.key, hashes.SHA256())
    )
    return Issued(certificate, key)


def write_private(path: Path, data: bytes) -> None:
    """Write `data` to `path` readable and writable by its owner only (mode 0600), from
    the first byte: the file is created with that mode, never widened afterwards."""
    path.unlink(missing_ok=True)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "wb") as out:
        out.write(data)
    os.chmod(path, 0o600)  # whatever the umask did


def write_issued(issued: Issued, certificate_path: Path, key_path: Path) -> None:
    """The certificate (world-readable PEM) and its key (0600 PEM)."""
    certificate_path.write_bytes(issued.certificate_pem())
    write_private(key_path, issued.key_pem())
