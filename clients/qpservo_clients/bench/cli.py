"""`qpservo bench`: performance figures, measured side by side in one run.

QP figures (`bench.qp`) replay a recorded closed-loop servo run per robot and time, on
the same states, the controller per solver and its peers (mink, Pink). Sim, perception
and service figures come from their own modules.
"""

from __future__ import annotations

import argparse
import importlib
import json
import platform
from collections.abc import Callable
from pathlib import Path
from typing import Any

HELP = "run the performance benchmarks and print (or save with --json) their figures"

SECTIONS = ("qp", "sim", "perception", "service")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", type=Path, metavar="FILE", help="also write the figures to FILE as JSON")
    parser.add_argument(
        "--only", choices=SECTIONS, action="append", help="run only these sections (repeatable; default all)"
    )
    parser.add_argument("--frames", type=int, default=300, help="servo frames replayed per QP figure (default 300)")
    parser.add_argument("--resolution", type=_resolution, metavar="WxH",
                        help="service section: render the cameras at W x H px (default: the scene's 640x480)")
    parser.add_argument("--robots", type=_count, default=1, metavar="N",
                        help="service section: N services and N simulated robots on one router, "
                             "their frames in phase (default 1)")
    parser.add_argument("--stagger", action="store_true",
                        help="service section, with --robots N: spread the robots' frames evenly over the period")
    parser.add_argument("--no-tls", action="store_true",
                        help="service section: the plain path only (default: plain, then mutual TLS, side by side)")


def _count(text: str) -> int:
    """A whole number >= 1."""
    if not text.isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"need a whole number >= 1, got {text!r}")
    return int(text)


def _resolution(text: str) -> tuple[int, int]:
    """`WxH` -> (W, H) [px]."""
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"resolution must be WxH in pixels (e.g. 1280x960), got {text!r}") from None
    if not (16 <= width <= 8192 and 16 <= height <= 8192):
        raise argparse.ArgumentTypeError(f"resolution sides must be 16..8192 px, got {width}x{height}")
    return width, height


def _section(name: str) -> Callable[[argparse.Namespace], dict[str, Any]]:
    """The benchmark function of a section (modules imported only when run)."""
    if name == "qp":
        qp_bench = importlib.import_module("qpservo_clients.bench.qp")
        return lambda args: qp_bench.bench_qp(args.frames)
    if name == "sim":
        sim_bench = importlib.import_module("qpservo_clients.bench.sim")
        return lambda args: {**sim_bench.bench_render_stereo(), **sim_bench.bench_sim_step()}
    if name == "perception":
        return lambda args: _bench_perception_on_rendered_pair()
    service_bench = importlib.import_module("qpservo_clients.bench.service")
    return lambda args: (service_bench.bench_image_to_command if args.no_tls else service_bench.bench_tls_cost)(
        resolution=args.resolution, robots=args.robots, stagger=args.stagger)


def _bench_perception_on_rendered_pair() -> dict[str, Any]:
    """Perception timed on a real MuJoCo render of `ball-1` (gripper + taped ball)."""
    perception_bench = importlib.import_module("qpservo_clients.bench.perception")
    world = importlib.import_module("qpservo_sim.world").World("ball-1")
    try:
        images = world.render_stereo()
        marker = world.truth()["objects"]["ball"]["marker_px"]
    finally:
        world.close()
    targets = (tuple(marker["left"]), tuple(marker["right"]))
    return dict(perception_bench.bench_perception_stereo(images=images, targets_px=targets))


def run(args: argparse.Namespace) -> int:
    figures: dict[str, Any] = {"machine": {"python": platform.python_version(), "cpu": platform.processor()}}
    for name in args.only or SECTIONS:
        try:
            figures[name] = _section(name)(args)
        except ImportError as exc:  # a section whose module has not landed yet
            figures[name] = {"skipped": f"not available: {exc}"}
        print(json.dumps({name: figures[name]}, indent=2), flush=True)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(figures, indent=2))
    return 0
