"""Where to move the robot for calibration: still poses that keep both fingertip markers
in both images and every joint inside its limits.

Candidates are the start configuration plus a uniform offset in [-amplitude, amplitude]
on every controlled joint; one is kept when every joint stays `limit_margin_rad` inside
its range, both markers project at least `margin_px` inside both images through the
published cameras (a margin for their error), at least `min_separation_px` apart, and no
fingertip goes lower than `max_drop_m` below the start's lowest one (the arm keeps clear
of the table it stands on). Of the kept ones, farthest-point sampling on the fingertip
centre spreads the poses through the workspace (PnP is best conditioned by points
spread in depth and across the image), and a nearest-neighbour tour from the start
orders them for short moves.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from qpservo.camera import PinholeCamera
from qpservo.errors import InvalidCameraError, InvalidInputError
from qpservo.robot import RobotModel


@dataclass(frozen=True)
class PosePlan:
    """How far and how carefully the calibration poses range (rad, px, m)."""

    amplitude_rad: float = 0.35
    limit_margin_rad: float = 0.1
    margin_px: float = 40.0
    min_separation_px: float = 15.0
    max_drop_m: float = 0.05
    candidates_per_pose: int = 30


def plan_poses(robot: RobotModel, q0: np.ndarray, cameras: Sequence[PinholeCamera], count: int,
               rng: np.random.Generator, plan: PosePlan = PosePlan()) -> list[np.ndarray]:
    """`count` controlled-joint configurations [rad], in visiting order from `q0`. The
    other joints of `robot` (a humanoid's back and neck) stay as they are set.

    Raises:
        InvalidInputError: fewer than `count` acceptable candidates were found.
    """
    lo, hi = robot.q_min + plan.limit_margin_rad, robot.q_max - plan.limit_margin_rad
    robot.set_controlled_positions(q0)
    floor_m = min(robot.site_position(s)[2] for s in robot.spec.fingertip_sites) - plan.max_drop_m
    kept: list[np.ndarray] = []
    centres: list[np.ndarray] = []
    for _ in range(plan.candidates_per_pose * count):
        q = q0 + rng.uniform(-plan.amplitude_rad, plan.amplitude_rad, size=q0.shape)
        if np.any(q < lo) or np.any(q > hi):
            continue
        robot.set_controlled_positions(q)
        tips = [robot.site_position(s) for s in robot.spec.fingertip_sites]
        if min(t[2] for t in tips) < floor_m or not all(_visible(robot, cam, plan) for cam in cameras):
            continue
        kept.append(q)
        centres.append(0.5 * (tips[0] + tips[1]))
    robot.set_controlled_positions(q0)
    if len(kept) < count:
        raise InvalidInputError(f"only {len(kept)} of {plan.candidates_per_pose * count} candidate poses keep the "
                                f"markers in view and the joints inside their limits; {count} needed (move the "
                                "robot to a start pose where both cameras see the gripper well)")
    chosen = _farthest_points(np.array(centres), count)
    return _tour(q0, [kept[i] for i in chosen])


def fingertips_in(robot: RobotModel, frame: str) -> np.ndarray:
    """(2, 3) the fingertip marker sites in `frame` at the robot's configuration [m]:
    P_frame = R_world_frame^T (P_world - p_world_frame)."""
    p_wf, R_wf = robot.frame_pose(frame)
    return np.array([R_wf.T @ (robot.site_position(site) - p_wf) for site in robot.spec.fingertip_sites])


def project(camera: PinholeCamera, points_parent: np.ndarray) -> np.ndarray:
    """(n, 2) ideal pixels of points given in the camera's parent frame (raises
    `InvalidCameraError` for a point behind the camera)."""
    T_cam_parent = np.linalg.inv(camera.T_parent_cam)
    return np.asarray(camera.project(points_parent @ T_cam_parent[:3, :3].T + T_cam_parent[:3, 3]))


def _visible(robot: RobotModel, camera: PinholeCamera, plan: PosePlan) -> bool:
    try:
        px = project(camera, fingertips_in(robot, camera.parent_frame))
    except InvalidCameraError:  # a marker behind the camera
        return False
    return bool(camera.contains(px, plan.margin_px).all() and np.linalg.norm(px[0] - px[1]) >= plan.min_separation_px)


def _farthest_points(points: np.ndarray, count: int) -> list[int]:
    chosen = [0]
    distance = np.linalg.norm(points - points[0], axis=1)
    while len(chosen) < count:
        index = int(np.argmax(distance))
        chosen.append(index)
        distance = np.minimum(distance, np.linalg.norm(points - points[index], axis=1))
    return chosen


def _tour(q0: np.ndarray, poses: list[np.ndarray]) -> list[np.ndarray]:
    order, here, left = [], q0, list(poses)
    while left:
        index = int(np.argmin([np.max(np.abs(q - here)) for q in left]))
        here = left.pop(index)
        order.append(here)
    return order
