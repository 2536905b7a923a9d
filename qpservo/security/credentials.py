"""`SecureDir`: the folder `qpservo secure init` writes, and the Zenoh settings of a role.

    DIR/ca.crt                      the private CA every side trusts (and nothing else)
    DIR/<role>.crt, DIR/<role>.key  the role's certificate (CN = role) and its key (0600)
    DIR/<role>.json5                the same settings as a standard Zenoh configuration
    DIR/operator.token              what the web page asks for before an operator action (0600)

A session of role R presents R's certificate and accepts only peers whose certificate
DIR's CA signed (mutual TLS, `tls/` links only); the router's also carries the access
control list (`roles.access_control`).
"""

from __future__ import annotations

import hmac
from dataclasses import dataclass
from pathlib import Path

from qpservo.errors import InvalidConfigError
from qpservo.security.roles import ROUTER, access_control, check_role

ENV_VARIABLE = "QPSERVO_SECURE"
TOKEN_FILE = "operator.token"


@dataclass(frozen=True)
class SecureDir:
    """A folder of credentials (see the module docstring)."""

    path: Path

    @property
    def ca(self) -> Path:
        return self.path / "ca.crt"

    def certificate(self, role: str) -> Path:
        return self.path / f"{check_role(role)}.crt"

    def key(self, role: str) -> Path:
        return self.path / f"{check_role(role)}.key"

    def config(self, role: str) -> Path:
        return self.path / f"{check_role(role)}.json5"

    @property
    def token_path(self) -> Path:
        return self.path / TOKEN_FILE

    def identity(self, role: str) -> Identity:
        """Role `role`'s credentials; raises `InvalidConfigError` when a file is missing."""
        missing = [p for p in (self.ca, self.certificate(role), self.key(role)) if not p.is_file()]
        if missing:
            raise InvalidConfigError(
                f"--secure {self.path}: missing {', '.join(p.name for p in missing)} "
                f"(write them with `qpservo secure init {self.path}`)")
        return Identity(self, role)

    def operator_token(self) -> str:
        """The token an operator types into the web page."""
        try:
            return self.token_path.read_text().strip()
        except OSError as exc:
            raise InvalidConfigError(f"--secure {self.path}: cannot read {TOKEN_FILE} ({exc}); "
                                     f"rewrite it with `qpservo secure init --force {self.path}`") from exc

    def token_matches(self, offered: str) -> bool:
        """Whether `offered` is the operator token (compared in constant time)."""
        return hmac.compare_digest(offered.encode(), self.operator_token().encode())


@dataclass(frozen=True)
class Identity:
    """One role's credentials in a `SecureDir`: what a session is opened as."""

    directory: SecureDir
    role: str

    @property
    def mode(self) -> str:
        """Zenoh mode: the router role runs routers, every other role is a client."""
        return "router" if self.role == ROUTER else "client"

    def zenoh_settings(self) -> dict[str, object]:
        """Zenoh configuration keys (`a/b/c` paths) for mutual TLS as this role; the
        router's also listens with its certificate and enforces the access control list."""
        d = self.directory
        tls = "transport/link/tls"
        settings: dict[str, object] = {
            "transport/link/protocols": ["tls"],
            f"{tls}/root_ca_certificate": str(d.ca.resolve()),
            f"{tls}/enable_mtls": True,
            f"{tls}/verify_name_on_connect": True,
            f"{tls}/close_link_on_expiration": True,
            f"{tls}/connect_certificate": str(d.certificate(self.role).resolve()),
            f"{tls}/connect_private_key": str(d.key(self.role).resolve()),
        }
        if self.role == ROUTER:
            settings[f"{tls}/listen_certificate"] = str(d.certificate(ROUTER).resolve())
            settings[f"{tls}/listen_private_key"] = str(d.key(ROUTER).resolve())
            settings["access_control"] = access_control()
        return settings


def secure_dir(path: str | Path | None) -> SecureDir | None:
    """`--secure DIR` (None or '' when not given) as a `SecureDir` that exists."""
    if path is None or str(path) == "":
        return None
    folder = Path(path)
    if not folder.is_dir():
        raise InvalidConfigError(f"--secure {folder}: no such folder (create it with `qpservo secure init {folder}`)")
    return SecureDir(folder)
