"""`qpservo serve`: run the servo service for one robot until SIGINT/SIGTERM."""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path

import cv2

from qpservo.camera_info_file import load_camera_infos
from qpservo.config import load_config
from qpservo.robot import RobotSpec
from qpservo.service.node import ServoNode
from qpservo.transport import add_zenoh_arguments, open_session

HELP = "run the stereo visual-servoing service (images + joint states in, joint commands out)"
ROBOTS = ("panda", "atlas")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--robot", choices=ROBOTS, required=True, help="robot kind")
    parser.add_argument("--name", help="namespace ID: keys are qpservo/{name}/... (default: the robot kind)")
    parser.add_argument("--config", type=Path, metavar="FILE",
                        help="TOML configuration ([controller], [service]); default: the robot's defaults")
    parser.add_argument("--camera-info", nargs="+", type=Path, metavar="FILE",
                        help="use these cameras instead of the published camera info: one stereo file "
                             "(e.g. from `qpservo calibrate`) or LEFT RIGHT files (.json, .yaml)")
    add_zenoh_arguments(parser, "service")


def run(args: argparse.Namespace) -> int:
    cv2.setNumThreads(1)  # perception works on small windows: waking OpenCV's pool costs more than it saves
    spec = RobotSpec.load(args.robot)
    config = load_config(args.config or spec.default_config_path)
    cameras = load_camera_infos(args.camera_info) if args.camera_info else None
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    session = open_session(args)
    service = ServoNode(session, spec, config, args.name or args.robot, cameras)
    print(f"qpservo serve: {spec.name} on {service.ns}/", file=sys.stderr, flush=True)
    try:
        service.run(stop)  # brakes to a stop and publishes it before returning
    finally:
        service.close()
        session.close()
    return 0
