"""Linear (DLT) triangulation of one point seen in two calibrated cameras.

Used only by the position-based baseline (`pbvs` mode): stereo IBVS itself never
reconstructs. With `P_c = K [R_wc^T | -R_wc^T p_wc]` each camera's 3x4 projection
matrix, OpenCV's `triangulatePoints` returns the homogeneous world point.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from qpservo.camera import PinholeCamera
from qpservo.errors import InvalidInputError
from qpservo.features import camera_pose_world
from qpservo.robot import RobotModel


def projection_matrix(robot: RobotModel, camera: PinholeCamera) -> np.ndarray:
    """3x4 `K [R | t]` mapping world points to ideal pixels at the robot's configuration."""
    p_wc, R_wc = camera_pose_world(robot, camera)
    return camera.K @ np.hstack([R_wc.T, (-R_wc.T @ p_wc)[:, None]])


def triangulate(robot: RobotModel, cameras: Sequence[PinholeCamera], left_px: np.ndarray,
                right_px: np.ndarray) -> np.ndarray:
    """World point (3,) [m] whose ideal pixels are `left_px` and `right_px`."""
    P_l, P_r = (projection_matrix(robot, cam) for cam in cameras)
    X = cv2.triangulatePoints(P_l, P_r, np.asarray(left_px, float).reshape(2, 1),
                              np.asarray(right_px, float).reshape(2, 1)).ravel()
    if abs(X[3]) < 1e-12:
        raise InvalidInputError("the two rays are parallel: the target cannot be triangulated")
    return np.asarray(X[:3] / X[3])
