"""`qpservo router`: a Zenoh router on loopback that every other process connects to."""

from __future__ import annotations

import argparse
import signal
import threading
from pathlib import Path

import zenoh

from qpservo.transport import DEFAULT_ENDPOINT, make_config

HELP = f"run a Zenoh router (default listening on {DEFAULT_ENDPOINT})"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--listen",
        action="append",
        metavar="EP",
        help=f"endpoint to listen on (repeatable; default {DEFAULT_ENDPOINT})",
    )
    parser.add_argument(
        "--zenoh-config", type=Path, metavar="FILE", help="Zenoh JSON5 configuration, applied last"
    )


def serve_forever(listen: list[str], config_file: Path | None, stop: threading.Event) -> None:
    """Open a router session listening on `listen` and keep it until `stop` is set."""
    conf = make_config("router", listen=listen, config_file=config_file)
    with zenoh.open(conf):
        print(f"qpservo router listening on {', '.join(listen)}", flush=True)
        stop.wait()


def run(args: argparse.Namespace) -> int:
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    serve_forever(args.listen or [DEFAULT_ENDPOINT], args.zenoh_config, stop)
    return 0
