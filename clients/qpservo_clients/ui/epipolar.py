"""Epipolar geometry of a calibrated stereo pair: where a click in one view may land in the other.

For cameras with poses `T_parent_cam` in one parent frame, a point `X_l` in the left
optical frame is `X_r = R X_l + t` in the right one, with `[R t] = T_parent_r^-1 T_parent_l`.
The fundamental matrix `F = K_r^-T [t]x R K_l^-1` gives, for a left pixel `x_l = (u, v, 1)`,
the right epipolar line `l_r = F x_l` (`a u + b v + c = 0`); `F^T x_r` is the left line.
Ideal (undistorted) pixels: with lens distortion the lines are approximate.
"""

from __future__ import annotations

import numpy as np

from qpservo.camera import PinholeCamera
from qpservo.errors import InvalidCameraError
from qpservo.geometry import skew


def fundamental_matrix(left: PinholeCamera, right: PinholeCamera) -> np.ndarray:
    """`F` (3x3, scaled to unit Frobenius norm) with `x_r^T F x_l = 0` for matching pixels.

    Raises:
        InvalidCameraError: the cameras are posed in different parent frames, or share a centre.
    """
    if left.parent_frame != right.parent_frame:
        raise InvalidCameraError(
            f"cameras posed in different frames ({left.parent_frame!r}, {right.parent_frame!r}): no epipolar line"
        )
    T_r_l = np.linalg.inv(right.T_parent_cam) @ left.T_parent_cam
    R, t = T_r_l[:3, :3], T_r_l[:3, 3]
    if np.linalg.norm(t) < 1e-9:
        raise InvalidCameraError("the cameras share a centre: no epipolar geometry")
    F = np.linalg.inv(right.K).T @ skew(t) @ R @ np.linalg.inv(left.K)
    return np.asarray(F / np.linalg.norm(F))


def epipolar_line(F: np.ndarray, px: tuple[float, float]) -> np.ndarray:
    """The line `(a, b, c)` with `a^2 + b^2 = 1` in the other image for pixel `px` (`F` maps to it)."""
    line = np.asarray(F) @ np.array([px[0], px[1], 1.0])
    return np.asarray(line / np.hypot(line[0], line[1]))


def distance_to_line(line: np.ndarray, px: tuple[float, float]) -> float:
    """Distance [px] of `px` from a normalised line `(a, b, c)`."""
    return float(abs(line[0] * px[0] + line[1] * px[1] + line[2]))
