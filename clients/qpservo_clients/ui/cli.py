"""`qpservo ui [--port P] [--bind ADDR] [--name ID]`: serve the point-and-click page for one robot's service.

It binds 127.0.0.1 unless told otherwise. Any other address needs `--secure DIR`: the
page then talks to the robot as the `operator` role, and every action needs the
operator token of DIR (`qpservo secure init`), which the page asks for.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading

from qpservo.errors import InvalidConfigError
from qpservo.transport import add_zenoh_arguments, identity_of, is_loopback_host, namespace, open_session
from qpservo_clients.ui.app import UIApp

HELP = "serve the point-and-click web page: both camera views, click a target in each, go"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--port", type=int, default=8765, help="HTTP port (default 8765; 0 picks a free one)")
    parser.add_argument("--bind", "--host", dest="host", default="127.0.0.1", metavar="ADDR",
                        help="address to bind (default 127.0.0.1: only this machine can open the page; "
                             "any other needs --secure, and the page then asks for the operator token)")
    parser.add_argument("--name", default="panda",
                        help="namespace ID of the robot: keys qpservo/{name}/... (default panda)")
    parser.add_argument("--fps", type=float, default=15.0,
                        help="camera frames per second sent to the page (default 15)")
    parser.add_argument("--jpeg-quality", type=int, default=80, help="JPEG quality 1-100 (default 80)")
    add_zenoh_arguments(parser, "operator")


def operator_token(args: argparse.Namespace) -> str | None:
    """The token actions must carry: DIR's under `--secure`; none on loopback without it.

    Raises:
        InvalidConfigError: a non-loopback `--bind` without `--secure`.
    """
    identity = identity_of(args)
    if identity is None:
        if not is_loopback_host(args.host):
            raise InvalidConfigError(f"refusing to serve the page on {args.host} without --secure: anyone reaching "
                                     "it could command the robot. Add --secure DIR (see `qpservo secure init`)")
        return None
    return identity.directory.operator_token()


def run(args: argparse.Namespace) -> int:
    namespace(args.name)  # a bad --name fails before anything opens
    token = operator_token(args)
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    session = open_session(args)
    try:
        app = UIApp(session, args.name, args.host, args.port, args.fps, args.jpeg_quality, operator_token=token)
        try:
            secured = " (operator token required)" if token is not None else ""
            print(f"qpservo ui: {app.ns}/ on {app.url}{secured}", file=sys.stderr, flush=True)
            stop.wait()
        finally:
            app.close()
    finally:
        session.close()
    return 0
