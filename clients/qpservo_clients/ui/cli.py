"""`qpservo ui [--port P] [--name ID]`: serve the point-and-click page for one robot's service."""

from __future__ import annotations

import argparse
import signal
import sys
import threading

from qpservo.transport import add_zenoh_arguments, namespace, open_session
from qpservo_clients.ui.app import UIApp

HELP = "serve the point-and-click web page: both camera views, click a target in each, go"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--port", type=int, default=8765, help="HTTP port (default 8765; 0 picks a free one)")
    parser.add_argument("--host", default="127.0.0.1",
                        help="address to bind (default 127.0.0.1: only this machine can open the page)")
    parser.add_argument("--name", default="panda",
                        help="namespace ID of the robot: keys qpservo/{name}/... (default panda)")
    parser.add_argument("--fps", type=float, default=15.0,
                        help="camera frames per second sent to the page (default 15)")
    parser.add_argument("--jpeg-quality", type=int, default=80, help="JPEG quality 1-100 (default 80)")
    add_zenoh_arguments(parser)


def run(args: argparse.Namespace) -> int:
    namespace(args.name)  # a bad --name fails before anything opens
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    session = open_session(args)
    try:
        app = UIApp(session, args.name, args.host, args.port, args.fps, args.jpeg_quality)
        try:
            print(f"qpservo ui: {app.ns}/ on {app.url}", file=sys.stderr, flush=True)
            stop.wait()
        finally:
            app.close()
    finally:
        session.close()
    return 0
