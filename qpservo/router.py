"""`qpservo router`: a Zenoh router on loopback that every other process connects to.

Without `--secure` it listens on loopback only: a non-loopback `--listen` (anyone who
reaches it could drive the robot) is refused unless `--insecure` says so. With
`--secure DIR` it speaks mutual TLS as the `router` role and enforces the role table
(`qpservo.security.roles`), and may listen anywhere.
"""

from __future__ import annotations

import argparse
import signal
import threading
from pathlib import Path

import zenoh

from qpservo.errors import InvalidConfigError
from qpservo.security.credentials import Identity
from qpservo.transport import (
    DEFAULT_ENDPOINT,
    SECURE_ENDPOINT,
    add_zenoh_arguments,
    identity_of,
    is_loopback,
    make_config,
)

HELP = f"run a Zenoh router (default listening on {DEFAULT_ENDPOINT}, {SECURE_ENDPOINT} with --secure)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--listen", action="append", metavar="EP",
                        help=f"endpoint to listen on (repeatable; default {DEFAULT_ENDPOINT}, "
                             f"{SECURE_ENDPOINT} with --secure)")
    parser.add_argument("--insecure", action="store_true",
                        help="allow a non-loopback --listen without --secure (whoever reaches it can drive the robot)")
    add_zenoh_arguments(parser, "router", connect_help="another router to join; default none")


def check_listen(listen: list[str], secure: bool, insecure: bool) -> None:
    """Refuse a non-loopback endpoint unless the router is secure or `insecure` is set."""
    exposed = [ep for ep in listen if not is_loopback(ep)]
    if exposed and not secure and not insecure:
        raise InvalidConfigError(
            f"refusing to listen on {', '.join(exposed)} without --secure: any host that reaches it could "
            "command the robot. Use --secure DIR (see `qpservo secure init`), or --insecure if you mean it")


def serve_forever(listen: list[str], stop: threading.Event, connect: list[str] | None = None,
                  config_file: Path | None = None, identity: Identity | None = None) -> None:
    """Open a router session listening on `listen` and keep it until `stop` is set."""
    conf = make_config("router", connect=connect, listen=listen, config_file=config_file, identity=identity)
    try:
        session = zenoh.open(conf)
    except Exception as exc:  # zenoh raises its own ZError
        raise InvalidConfigError(f"cannot start a router on {', '.join(listen)}: {exc}") from exc
    with session:
        how = f", mutual TLS as {identity.role} of {identity.directory.path}" if identity is not None else ""
        print(f"qpservo router listening on {', '.join(listen)}{how}", flush=True)
        stop.wait()


def run(args: argparse.Namespace) -> int:
    identity = identity_of(args)
    if identity is not None and identity.mode != "router":
        raise InvalidConfigError(f"a router runs as the router role, not --role {identity.role}")
    listen = args.listen or [DEFAULT_ENDPOINT if identity is None else SECURE_ENDPOINT]
    check_listen(listen, identity is not None, args.insecure)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    serve_forever(listen, stop, args.connect, args.zenoh_config, identity)
    return 0
