"""Linear (DLT) triangulation of one point seen in two calibrated cameras.

A camera whose optical frame is at `p_wc` with rotation `R_wc` in the world has the 3x4
projection matrix `P = K [R_wc^T | -R_wc^T p_wc]`; OpenCV's `triangulatePoints` returns
the homogeneous world point `X` whose ideal pixels in both cameras are the given ones,
and the point is `X[:3] / X[3]`.

`triangulate_world` takes cameras posed in `world` (the evaluation's true cameras);
`triangulate` poses them with the robot model at its configuration (the position-based
baseline, `pbvs` mode). Stereo IBVS itself never reconstructs.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from qpservo.camera import PinholeCamera
from qpservo.control.features import camera_pose_world
from qpservo.errors import InvalidCameraError, InvalidInputError
from qpservo.robot import WORLD_FRAME, RobotModel

Pose = tuple[np.ndarray, np.ndarray]
"""An optical frame's world position (3,) [m] and rotation (3, 3)."""


def projection_matrix(camera: PinholeCamera, pose_world: Pose) -> np.ndarray:
    """3x4 `K [R | t]` mapping world points to ideal pixels of `camera` at `pose_world`."""
    p_wc, R_wc = pose_world
    return camera.K @ np.hstack([R_wc.T, (-R_wc.T @ p_wc)[:, None]])


def triangulate_posed(cameras: Sequence[PinholeCamera], poses_world: Sequence[Pose], left_px: np.ndarray,
                      right_px: np.ndarray) -> np.ndarray:
    """World point (3,) [m] whose ideal pixels are `left_px` and `right_px` in the (left,
    right) cameras at `poses_world`."""
    P_l, P_r = (projection_matrix(cam, pose) for cam, pose in zip(cameras, poses_world, strict=True))
    X = cv2.triangulatePoints(P_l, P_r, np.asarray(left_px, float).reshape(2, 1),
                              np.asarray(right_px, float).reshape(2, 1)).ravel()
    if abs(X[3]) < 1e-12:
        raise InvalidInputError("the two rays are parallel: the target cannot be triangulated")
    return np.asarray(X[:3] / X[3])


def triangulate_world(cameras: Sequence[PinholeCamera], left_px: np.ndarray, right_px: np.ndarray) -> np.ndarray:
    """`triangulate_posed` for cameras posed in `world` (`T_parent_cam` is their world pose).

    Raises:
        InvalidCameraError: a camera is posed in another frame (it needs `triangulate`).
    """
    for cam in cameras:
        if cam.parent_frame != WORLD_FRAME:
            raise InvalidCameraError(f"camera posed in {cam.parent_frame!r}, expected {WORLD_FRAME!r}: "
                                     "triangulate it with the robot model (`triangulate`)")
    poses = [(cam.T_parent_cam[:3, 3], cam.T_parent_cam[:3, :3]) for cam in cameras]
    return triangulate_posed(cameras, poses, left_px, right_px)


def triangulate(robot: RobotModel, cameras: Sequence[PinholeCamera], left_px: np.ndarray,
                right_px: np.ndarray) -> np.ndarray:
    """World point (3,) [m] whose ideal pixels are `left_px` and `right_px`, the cameras
    posed by the robot model at its configuration."""
    return triangulate_posed(cameras, [camera_pose_world(robot, cam) for cam in cameras], left_px, right_px)
