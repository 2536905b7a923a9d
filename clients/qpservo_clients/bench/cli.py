"""`qpservo bench`: performance figures, measured side by side in one run.

QP figures replay one recorded closed-loop servo run of the 7-DoF stereo task with
every limit (velocity, acceleration, braking position, field of view, fingertip
separation) and time, on the same states: our controller's build + solve per backend
(`osqp` is the persistent warm-started workspace, `qpsolvers-X` and plain names go
through qpsolvers), the whole `Controller.step`, and a plain `mink.solve_ik` call on
the same tasks and limits with the same backend. Sim, perception and service figures come from their own modules.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import json
import platform
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import mink
import numpy as np
from qpsolvers.warnings import SparseConversionWarning

from qpservo.config import ControllerConfig
from qpservo.control.controller import Controller, Observation, StereoTarget
from qpservo.control.qp_backends import QPSOLVERS_PREFIX, WARM_OSQP, available_solvers
from qpservo.robot import RobotModel
from qpservo_clients.bench.stats import summarize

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


def record_servo_run(frames: int) -> tuple[Any, list[Observation], StereoTarget]:
    """A closed-loop kinematic servo run: the observations a real run would feed the QP."""
    from qpservo_sim.kinematic import KinematicWorld  # evaluation-side world, not the controller

    world = KinematicWorld()
    goal = KinematicWorld(np.array([0.5, 0.25, 0.1, -1.8, 0.1, 2.1, 1.0]), world.cameras)
    obs_goal = goal.observe()
    centre = [px.mean(axis=0) for px in obs_goal.fingertips_px if px is not None]
    target = StereoTarget(tuple(centre[0]), tuple(centre[1]))
    controller = Controller(RobotModel(world.spec), world.cameras)
    controller.set_target(target)
    observations = []
    for _ in range(frames):
        obs = world.observe()
        observations.append(obs)
        command, status = controller.step(obs)
        world.apply(command, controller.dt_s)
        if not status.code.is_moving_to_target:  # restart so every frame is a real solve
            world = KinematicWorld(cameras=world.cameras)
            controller.reset()
            controller.set_target(target)
    return world, observations, target


def bench_qp(frames: int) -> dict[str, Any]:
    """`qp_solve_us` per solver, `controller_step_us`, and `mink_solve_ik_us` on the same states."""
    world, observations, target = record_servo_run(frames)
    results: dict[str, Any] = {"frames": len(observations), "solvers": {}}
    for solver in available_solvers():
        controller = Controller(RobotModel(world.spec), world.cameras, ControllerConfig(solver=solver))
        solve_us, step_us, mink_us = [], [], []
        for obs in observations:
            controller.reset()
            controller.set_target(target)
            t0 = time.perf_counter()
            _, status = controller.step(obs)
            step_us.append(time.perf_counter() - t0)
            solve_us.append(status.solve_us * 1e-6)
            mink_s = _time_mink_solve_ik(controller, solver.removeprefix(QPSOLVERS_PREFIX)
                                         if solver != WARM_OSQP else "osqp")
            if mink_s is not None:
                mink_us.append(mink_s)
        results["solvers"][solver] = {
            "qp_solve_us": summarize(solve_us, 1e6),
            "controller_step_us": summarize(step_us, 1e6),
            "mink_solve_ik_us": summarize(mink_us, 1e6),
        }
        ratio = results["solvers"][solver]["qp_solve_us"]["p50"] / results["solvers"][solver]["mink_solve_ik_us"]["p50"]
        results["solvers"][solver]["qp_solve_over_mink_p50"] = ratio
    return results


def _time_mink_solve_ik(controller: Controller, solver: str) -> float | None:
    """One plain `mink.solve_ik` on the tasks and limits of the controller's last QP [s]
    (None when that frame built none)."""
    qp = controller.last_qp
    if qp is None:
        return None
    t0 = time.perf_counter()
    with contextlib.suppress(mink.NoSolutionFound), warnings.catch_warnings():
        # the peer as a user runs it: qpsolvers converts the dense matrices for OSQP and says so
        warnings.simplefilter("ignore", SparseConversionWarning)
        mink.solve_ik(
            controller.robot.configuration, qp.tasks, controller.dt_s, solver, damping=1e-9,
            limits=qp.limits, constraints=list(qp.constraints) or None,
        )
    return time.perf_counter() - t0


def _section(name: str) -> Callable[[argparse.Namespace], dict[str, Any]]:
    """The benchmark function of a section (modules imported only when run)."""
    if name == "qp":
        return lambda args: bench_qp(args.frames)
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
