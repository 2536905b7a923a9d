"""`qpservo camera`: publish a stereo pair from camera devices or video files.

Examples:
    qpservo camera --device 0 2 --info cams.yaml                 # two USB cameras
    qpservo camera --video left.mkv right.mkv --info cams.json   # files made by `qpservo sim --record`
    qpservo camera --video l.mp4 r.mp4 --info left.yaml right.yaml --rate 10 --loop --name panda

The camera info is one stereo file (`left:` and `right:` sections) or one file per camera,
JSON (INTERFACE.md section 2's fields) or the YAML that ROS and OpenCV calibration tools
write, with `parent_frame` and `T_parent_camera` added (see `qpservo.camera_info_file`).
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path

from qpservo.camera import SIDES
from qpservo.camera_info_file import load_camera_infos
from qpservo.errors import InvalidConfigError
from qpservo.transport import add_zenoh_arguments, namespace, open_session
from qpservo_clients.camera.capture import Source, StereoCapture
from qpservo_clients.camera.node import CONVERSIONS, CameraNode

HELP = "publish stereo images from camera devices or video files, with their camera info"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `qpservo camera`."""
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--device", nargs=2, metavar=("LEFT", "RIGHT"),
                        help="OpenCV camera device indices (e.g. 0 2)")
    source.add_argument("--video", nargs=2, type=Path, metavar=("LEFT", "RIGHT"), help="two video files")
    parser.add_argument("--info", nargs="+", type=Path, required=True, metavar="FILE",
                        help="camera info: one stereo file, or LEFT RIGHT files (.json, .yaml)")
    parser.add_argument("--name", default="panda", metavar="ID", help="namespace qpservo/ID (default panda)")
    parser.add_argument("--encoding", choices=sorted(CONVERSIONS), default="rgb8",
                        help="pixel encoding on the wire (default rgb8)")
    parser.add_argument("--rate", type=float, metavar="HZ",
                        help="pace the pairs at HZ (default: a video's own frame rate; devices: as delivered)")
    parser.add_argument("--loop", action="store_true", help="replay the videos from the start at their end")
    parser.add_argument("--frames", type=int, metavar="N", help="stop after N pairs")
    add_zenoh_arguments(parser, "sim")


def run(args: argparse.Namespace) -> int:
    """Publish until the videos end, `--frames`, or SIGINT/SIGTERM."""
    if args.rate is not None and not 0.0 < args.rate <= 1000.0:
        raise InvalidConfigError(f"--rate must be in (0, 1000] Hz, got {args.rate}")
    if args.frames is not None and args.frames <= 0:
        raise InvalidConfigError(f"--frames must be a positive number of pairs, got {args.frames}")
    if len(args.info) > 2:
        raise InvalidConfigError(f"--info takes one stereo file or two files (left, right), got {len(args.info)}")
    cameras = load_camera_infos(args.info)
    specs = args.device if args.device is not None else [str(p) for p in args.video]
    if args.device is not None and not all(s.isdigit() for s in specs):
        raise InvalidConfigError(f"--device takes two camera indices (e.g. 0 2), got {' '.join(specs)}")
    capture = StereoCapture([Source(s) for s in specs], [cameras[s] for s in SIDES], loop=args.loop)
    rate_hz = args.rate or (capture.fps if args.video is not None and capture.fps > 0 else None)
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    session = open_session(args)
    node = CameraNode(session, namespace(args.name), capture, cameras, args.encoding)
    print(f"qpservo camera: {' + '.join(specs)} on {namespace(args.name)}/camera/*, "
          f"{f'{rate_hz:g} Hz' if rate_hz else 'as delivered'}", file=sys.stderr, flush=True)
    try:
        published = node.run(stop, rate_hz, args.frames)
    finally:
        node.close()
        capture.close()
        session.close()
    print(f"qpservo camera: published {published} stereo pairs", file=sys.stderr)
    return 0
