"""Zenoh session set-up shared by every networked subcommand.

Topology follows ROS 2's rmw_zenoh: one router on loopback, every other process a
client of it, multicast scouting off, so nothing leaves 127.0.0.1 unless the user
configures it (`--connect`, `--zenoh-config`).
"""

from __future__ import annotations

import argparse
import json
import socket
from pathlib import Path

import zenoh

from qpservo.errors import InvalidConfigError

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
JSON = zenoh.Encoding.APPLICATION_JSON
"""The encoding of every control message."""


def add_zenoh_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the `--connect EP` (repeatable) and `--zenoh-config FILE` options."""
    parser.add_argument(
        "--connect",
        action="append",
        metavar="EP",
        help=f"Zenoh endpoint to connect to (repeatable; default {DEFAULT_ENDPOINT})",
    )
    parser.add_argument(
        "--zenoh-config",
        type=Path,
        metavar="FILE",
        help="standard Zenoh JSON5 configuration file, applied last",
    )


def make_config(
    mode: str = "client",
    connect: list[str] | None = None,
    listen: list[str] | None = None,
    config_file: Path | None = None,
) -> zenoh.Config:
    """A Zenoh config: `mode`, endpoints and multicast scouting off, then `config_file`.

    The file is applied last: a key it sets to something other than Zenoh's default
    keeps the file's value.

    Raises:
        InvalidConfigError: the mode is unknown or the file cannot be read or parsed.
    """
    if mode not in ("client", "peer", "router"):
        raise InvalidConfigError(f"zenoh mode must be client, peer or router, got {mode!r}")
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
        "connect/endpoints": connect or ([DEFAULT_ENDPOINT] if mode != "router" else []),
    }
    if listen is not None:
        settings["listen/endpoints"] = listen
    for key, value in settings.items():
        if conf.get_json(key) == defaults.get_json(key):
            conf.insert_json5(key, json.dumps(value))
    return conf


def open_session(args: argparse.Namespace) -> zenoh.Session:
    """Open a client session from the parsed `--connect` / `--zenoh-config` options."""
    conf = make_config("client", connect=args.connect, config_file=args.zenoh_config)
    try:
        return zenoh.open(conf)
    except Exception as exc:
        raise InvalidConfigError(
            f"cannot open a Zenoh session to {args.connect or [DEFAULT_ENDPOINT]}: {exc}"
        ) from exc


def free_loopback_endpoint() -> str:
    """A `tcp/127.0.0.1:PORT` endpoint on a port that was free a moment ago."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    return f"tcp/127.0.0.1:{port}"


def namespace(name: str) -> str:
    """The key prefix `qpservo/{name}` of one robot."""
    if not name or any(c in name for c in "/*$?#") or name.strip() != name:
        raise InvalidConfigError(
            f"--name must be a non-empty key chunk without '/', '*', '$', '?', '#', got {name!r}"
        )
    return f"qpservo/{name}"
