"""`qpservo calibrate {panda,atlas}`: each camera's pose in the robot frame, from the robot.

Examples:
    qpservo calibrate panda --out cams.json        # then: qpservo serve --robot panda --camera-info cams.json
    qpservo calibrate atlas --poses 20 --refine-intrinsics

The robot moves slowly through `--poses` still poses near where it stands (both fingertip
markers in both images, every joint inside its limits) and comes back; the published
camera info is the starting guess, and the result says per camera how far it moved the
pose, the reprojection error and the uncertainty. The service must not be running.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import zenoh
from tqdm import tqdm

from qpservo.camera import SIDES, PinholeCamera
from qpservo.camera_calibration import MarkerView, PoseEstimate, estimate_pose, pose_difference
from qpservo.camera_info_file import save_camera_infos
from qpservo.errors import InvalidConfigError, InvalidInputError
from qpservo.robot import RobotSpec
from qpservo.transport import add_zenoh_arguments, namespace, open_session
from qpservo_clients.calibrate.poses import plan_poses
from qpservo_clients.calibrate.routine import CalibrationRun
from qpservo_clients.scripted import query_cameras

HELP = "estimate each camera's pose from the robot's own fingertip markers (moves the robot)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `qpservo calibrate`."""
    parser.add_argument("robot", choices=("panda", "atlas"), help="robot kind")
    parser.add_argument("--name", metavar="ID", help="namespace qpservo/ID (default: the robot kind)")
    parser.add_argument("--out", type=Path, metavar="FILE",
                        help="camera info file to write (.json or .yaml; default cameras-ID.json)")
    parser.add_argument("--poses", type=int, default=16, metavar="N", help="still poses to visit (default 16)")
    parser.add_argument("--refine-intrinsics", action="store_true",
                        help="also estimate fx, fy, cx, cy and k1 (default: keep the published intrinsics)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the pose planner")
    parser.add_argument("--force", action="store_true", help="run even though a service seems to be running")
    add_zenoh_arguments(parser, "service")


def run(args: argparse.Namespace) -> int:
    if not 4 <= args.poses <= 200:
        raise InvalidConfigError(f"--poses must be in [4, 200], got {args.poses}")
    name = args.name or args.robot
    ns, out = namespace(name), args.out or Path(f"cameras-{name}.json")
    spec = RobotSpec.load(args.robot)
    session = open_session(args)
    try:
        if not args.force and _service_running(session, ns):
            raise InvalidInputError(f"a service publishes {ns}/status: stop it first (both would command the "
                                    "robot), or pass --force")
        cameras = dict(zip(SIDES, query_cameras(session, ns, 10.0), strict=True))
        estimates = _calibrate(session, ns, spec, cameras, args.poses, args.seed, args.refine_intrinsics)
    finally:
        session.close()
    save_camera_infos(out, {side: e.camera for side, e in estimates.items()})
    for side, estimate in estimates.items():
        print(_summary(side, cameras[side], estimate))
    print(f"wrote {out}: use it with `qpservo serve --robot {args.robot} --camera-info {out}`")
    return 0


def _calibrate(session: zenoh.Session, ns: str, spec: RobotSpec, cameras: dict[str, PinholeCamera], count: int,
               seed: int, refine_intrinsics: bool) -> dict[str, PoseEstimate]:
    run = CalibrationRun(session, ns, spec, cameras)
    views: dict[str, list[MarkerView]] = {side: [] for side in SIDES}
    try:
        q0 = run.q_now()
        poses = plan_poses(run.robot, q0, list(cameras.values()), count, np.random.default_rng(seed))
        for q in tqdm(poses, desc="calibration poses", unit="pose", file=sys.stderr):
            for side, view in (run.visit(q) or {}).items():
                views[side].append(view)
        run.mover.goal = q0
        run.visit(q0)  # back where it started
    finally:
        run.stop()
        run.close()
    return {side: estimate_pose(cameras[side], views[side], refine_intrinsics) for side in SIDES}


def _summary(side: str, published: PinholeCamera, estimate: PoseEstimate) -> str:
    moved_m, moved_deg = pose_difference(published.T_parent_cam, estimate.camera.T_parent_cam)
    sigma_mm = np.linalg.norm(estimate.sigma_position_m) * 1e3
    return (f"{side:5s}: {estimate.points_used} markers ({estimate.points_dropped} dropped), reprojection rms "
            f"{estimate.rms_px:.2f} px; pose moved {moved_m * 1e3:.1f} mm / {moved_deg:.2f} deg from the published "
            f"one (in {estimate.camera.parent_frame}); 1-sigma {sigma_mm:.1f} mm / "
            f"{estimate.sigma_rotation_deg:.2f} deg")


def _service_running(session: zenoh.Session, ns: str, listen_s: float = 0.5) -> bool:
    """Whether a `{ns}/status` message arrives within `listen_s` (a service at >= 10 Hz would)."""
    heard: list[bool] = []
    subscriber = session.declare_subscriber(f"{ns}/status", lambda _sample: heard.append(True))
    time.sleep(listen_s)
    subscriber.undeclare()
    return bool(heard)
