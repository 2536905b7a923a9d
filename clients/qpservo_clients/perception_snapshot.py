"""`qpservo perception-snapshot`: detect the gripper in a stereo pair and save the overlay.

    qpservo sim panda --scene ball-1 --snapshot shots/          # the two camera PNGs
    qpservo perception-snapshot --left shots/ball-1_left.png --right shots/ball-1_right.png \\
        --target-left 430,260 --target-right 395,262 --out shots/ball-1_features.png

Prints p*, theta and the error per view; exits 1 if the gripper is not found in a view.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from qpservo.errors import InvalidInputError
from qpservo.perception.gripper import detect_gripper
from qpservo.perception.overlay import draw_stereo, save_png

HELP = "find the gripper in a stereo pair of image files and save the feature overlay PNG"


def _pixel(text: str) -> np.ndarray:
    try:
        u, v = (float(x) for x in text.split(","))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected U,V pixels, got {text!r}") from exc
    return np.array([u, v])


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--left", type=Path, required=True, help="left image (PNG/JPEG)")
    parser.add_argument("--right", type=Path, required=True, help="right image (PNG/JPEG)")
    parser.add_argument("--target-left", type=_pixel, metavar="U,V", help="clicked target, left")
    parser.add_argument("--target-right", type=_pixel, metavar="U,V", help="clicked target, right")
    parser.add_argument("--mono", action="store_true", help="convert to mono8 before detecting")
    parser.add_argument("--out", type=Path, required=True, help="output PNG")


def _read(path: Path, mono: bool) -> np.ndarray:
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise InvalidInputError(f"cannot read an image from {path}")
    return cv2.cvtColor(image, cv2.COLOR_BGR2GRAY if mono else cv2.COLOR_BGR2RGB)


def run(args: argparse.Namespace) -> int:
    images = (_read(args.left, args.mono), _read(args.right, args.mono))
    dets = (detect_gripper(images[0]), detect_gripper(images[1]))
    targets = (args.target_left, args.target_right)
    for side, det, tgt in zip(("left", "right"), dets, targets, strict=True):
        if det.found and det.centre_px is not None and det.angle_rad is not None:
            text = (f"{side}: p* = ({det.centre_px[0]:.2f}, {det.centre_px[1]:.2f}) px, theta = "
                    f"{np.degrees(det.angle_rad):.2f} deg, confidence {det.confidence:.2f}")
            if tgt is not None:
                e = det.centre_px - tgt
                text += f", e = ({e[0]:+.2f}, {e[1]:+.2f}) px"
            print(text)
        else:
            print(f"{side}: gripper not found ({det.reason})")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    save_png(str(args.out), draw_stereo(images, dets, targets))
    print(f"wrote {args.out}")
    return 0 if all(d.found for d in dets) else 1
