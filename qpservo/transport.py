"""Zenoh session set-up shared by every networked subcommand.

Topology follows ROS 2's rmw_zenoh: one router on loopback, every other process a
client of it, multicast scouting off, so nothing leaves 127.0.0.1 unless the user
configures it (`--connect`, `--zenoh-config`). With `--secure DIR` (or `QPSERVO_SECURE`)
a session is opened as one role of `qpservo secure init DIR` (the subcommand's own, or
`--role`): mutual TLS on `tls/` endpoints only (`qpservo.security`).
"""

from __future__ import annotations

import argparse
import ipaddress
import json
import os
import socket
from pathlib import Path

import zenoh

from qpservo.errors import InvalidConfigError
from qpservo.security.credentials import ENV_VARIABLE, Identity, secure_dir
from qpservo.security.roles import ROLE_NAMES

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
JSON = zenoh.Encoding.APPLICATION_JSON
"""The encoding of every control message."""
SECURE_ENDPOINT = "tls/127.0.0.1:7447"
"""The default endpoint under `--secure`."""


def add_zenoh_arguments(parser: argparse.ArgumentParser, role: str,
                        connect_help: str = f"default {DEFAULT_ENDPOINT}, {SECURE_ENDPOINT} with --secure") -> None:
    """Add `--connect EP` (repeatable), `--zenoh-config FILE`, `--secure DIR` and `--role NAME`
    (default `role`, this subcommand's row of the role table)."""
    parser.add_argument("--connect", action="append", metavar="EP",
                        help=f"Zenoh endpoint to connect to (repeatable; {connect_help})")
    parser.add_argument("--zenoh-config", type=Path, metavar="FILE",
                        help="standard Zenoh JSON5 configuration file, applied last")
    parser.add_argument("--secure", metavar="DIR", default=os.environ.get(ENV_VARIABLE) or None,
                        help=f"mutual TLS and access control with the credentials of `qpservo secure init DIR` "
                             f"(default: ${ENV_VARIABLE})")
    parser.add_argument("--role", default=role, choices=ROLE_NAMES,
                        help=f"with --secure: the role whose certificate to use (default {role})")


def identity_of(args: argparse.Namespace) -> Identity | None:
    """The credentials `--secure DIR --role NAME` name, or None without `--secure`."""
    folder = secure_dir(args.secure)
    return folder.identity(args.role) if folder is not None else None


def is_loopback(endpoint: str) -> bool:
    """Whether `proto/HOST:PORT[#...]` names a loopback address (or `localhost`)."""
    address = endpoint.split("/", 1)[-1].split("#", 1)[0]
    return is_loopback_host(address.rsplit(":", 1)[0])


def is_loopback_host(host: str) -> bool:
    """Whether `host` (an address, `[v6]` or `localhost`) is this machine's loopback."""
    host = host.strip("[]")
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def make_config(
    mode: str = "client",
    connect: list[str] | None = None,
    listen: list[str] | None = None,
    config_file: Path | None = None,
    identity: Identity | None = None,
) -> zenoh.Config:
    """A Zenoh config: `mode`, endpoints and multicast scouting off, then `config_file`;
    with `identity`, mutual TLS as its role (`Identity.zenoh_settings`), `tls/` only.

    The file is applied last: a key it sets to something other than Zenoh's default
    keeps the file's value.

    Raises:
        InvalidConfigError: the mode is unknown, the file cannot be read or parsed, or a
            secure configuration names an endpoint that is not `tls/`.
    """
    if mode not in ("client", "peer", "router"):
        raise InvalidConfigError(f"zenoh mode must be client, peer or router, got {mode!r}")
    default_endpoint = DEFAULT_ENDPOINT if identity is None else SECURE_ENDPOINT
    connect = connect or ([default_endpoint] if mode != "router" else [])
    if identity is not None:
        plain = [ep for ep in [*connect, *(listen or [])] if not ep.startswith("tls/")]
        if plain:
            raise InvalidConfigError(f"--secure: every endpoint must be tls/HOST:PORT, got {', '.join(plain)}")
    conf = zenoh.Config()
    if config_file is not None:
        try:
            conf = zenoh.Config.from_file(str(config_file))
        except Exception as exc:  # zenoh raises its own ZError
            raise InvalidConfigError(
                f"cannot load Zenoh configuration {config_file}: {exc}"
            ) from exc
    defaults = zenoh.Config()
    settings: dict[str, object] = {
        "mode": mode,
        "scouting/multicast/enabled": False,
        "connect/endpoints": connect,
        **(identity.zenoh_settings() if identity is not None else {}),
    }
    if listen is not None:
        settings["listen/endpoints"] = listen
    for key, value in settings.items():
        if conf.get_json(key) == defaults.get_json(key):
            conf.insert_json5(key, json.dumps(value))
    return conf


def open_session(args: argparse.Namespace) -> zenoh.Session:
    """Open a client session from the parsed `add_zenoh_arguments` options."""
    return open_client(args.connect, args.zenoh_config, identity_of(args))


def open_client(connect: list[str] | None = None, config_file: Path | None = None,
                identity: Identity | None = None) -> zenoh.Session:
    """Open a client session (`make_config`); a refusal (no router, or a secure router that
    does not accept these credentials) raises `InvalidConfigError` saying where and as whom."""
    conf = make_config("client", connect=connect, config_file=config_file, identity=identity)
    try:
        return zenoh.open(conf)
    except Exception as exc:
        endpoints = json.loads(conf.get_json("connect/endpoints"))
        who = f" as role {identity.role} of {identity.directory.path}" if identity is not None else ""
        raise InvalidConfigError(f"cannot open a Zenoh session to {endpoints}{who}: {exc}") from exc


def free_loopback_endpoint(protocol: str = "tcp") -> str:
    """A `PROTOCOL/127.0.0.1:PORT` endpoint (`tcp` or `tls`) on a port that was free a moment ago."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    return f"{protocol}/127.0.0.1:{port}"


def namespace(name: str) -> str:
    """The key prefix `qpservo/{name}` of one robot."""
    if not name or any(c in name for c in "/*$?#") or name.strip() != name:
        raise InvalidConfigError(
            f"--name must be a non-empty key chunk without '/', '*', '$', '?', '#', got {name!r}"
        )
    return f"qpservo/{name}"
