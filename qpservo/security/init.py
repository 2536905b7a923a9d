"""`qpservo secure init DIR [--host NAME_OR_IP ...] [--days N] [--force]`.

Writes a fresh private CA and, for every role, a certificate (CN = the role), its key
(mode 0600) and a Zenoh JSON5 configuration without endpoints (`credentials` lists the
files), plus the operator token of the web page. The router's certificate names
`localhost`, `127.0.0.1` and every `--host`, the names clients may dial it by.
"""

from __future__ import annotations

import argparse
import json
import secrets
from pathlib import Path

from qpservo.errors import InvalidConfigError
from qpservo.security.certificates import Issued, Validity, issue, make_ca, write_issued, write_private
from qpservo.security.credentials import SecureDir
from qpservo.security.roles import ROLE_NAMES, ROUTER

HELP = "manage the credentials of a secure network (`secure init DIR`: a CA and one certificate per role)"
LOOPBACK_NAMES = ("localhost", "127.0.0.1")
DEFAULT_DAYS = 365


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    init = sub.add_parser("init", help="write a private CA and per-role certificates, keys and Zenoh configurations")
    init.add_argument("directory", type=Path, metavar="DIR", help="folder to write (created if missing)")
    init.add_argument("--host", action="append", default=[], metavar="NAME_OR_IP",
                      help="another name or address the router is reached by (repeatable)")
    init.add_argument("--days", type=int, default=DEFAULT_DAYS, help=f"validity in days (default {DEFAULT_DAYS})")
    init.add_argument("--force", action="store_true", help="overwrite existing credentials in DIR")


def nested(settings: dict[str, object]) -> dict[str, object]:
    """`{"a/b": 1}` -> `{"a": {"b": 1}}`: Zenoh key paths as a configuration document."""
    document: dict[str, object] = {}
    for path, value in settings.items():
        *parents, leaf = path.split("/")
        node = document
        for part in parents:
            node = node.setdefault(part, {})  # type: ignore[assignment]
        node[leaf] = value
    return document


def write_credentials(directory: Path, hosts: list[str], validity: Validity, force: bool = False,
                      ca: Issued | None = None) -> SecureDir:
    """Write everything `secure init` writes into `directory`; `ca` defaults to a new one.

    Raises:
        InvalidConfigError: `directory` already holds credentials and `force` is False.
    """
    folder = SecureDir(directory)
    existing = [p.name for p in (folder.ca, *(folder.key(r) for r in ROLE_NAMES), folder.token_path) if p.exists()]
    if existing and not force:
        raise InvalidConfigError(f"{directory} already holds credentials ({', '.join(existing[:3])}...): "
                                 "pass --force to replace them (every party then needs the new files)")
    directory.mkdir(mode=0o700, parents=True, exist_ok=True)  # a new folder: its owner only
    ca = ca or make_ca(validity)
    folder.ca.write_bytes(ca.certificate_pem())
    for role in ROLE_NAMES:
        names = [*LOOPBACK_NAMES, *hosts] if role == ROUTER else [role]
        write_issued(issue(ca, role, names, validity), folder.certificate(role), folder.key(role))
        identity = folder.identity(role)
        document = nested({"mode": identity.mode, **identity.zenoh_settings()})
        folder.config(role).write_text(
            f"// qpservo role {role!r}: mutual TLS with {folder.ca.name}; add endpoints (tls/HOST:PORT)\n"
            + json.dumps(document, indent=2) + "\n")
    write_private(folder.token_path, (secrets.token_urlsafe(24) + "\n").encode())
    return folder


def run(args: argparse.Namespace) -> int:
    folder = write_credentials(args.directory, args.host, Validity.days_from_now(args.days), args.force)
    print(f"wrote a CA and the roles {', '.join(ROLE_NAMES)} to {folder.path} "
          f"(valid {args.days} days; router names: {', '.join([*LOOPBACK_NAMES, *args.host])})")
    print(f"operator token for the web page: {folder.token_path}")
    return 0
