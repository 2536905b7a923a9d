"""Small geometric facts that the controller, perception and the clients share, each defined once.

The cross-product matrix: `skew(w) @ x == w x x`.

The angle of a line in an image. A line has no direction, so its angle is defined modulo
pi; qpservo takes it in [-pi/2, pi/2). For a direction `d = (d_u, d_v)` [px] (u right,
v down)

    line_angle(d) = atan2(d_v, d_u) + k pi,   k in {-1, 0, 1} so that it lies in [-pi/2, pi/2)

so a vertical line is -pi/2 whichever way `d` points, and `wrap_line_angle` brings a
difference of two line angles into the same range.
"""

from __future__ import annotations

import math

import numpy as np


def skew(w: np.ndarray) -> np.ndarray:
    """Cross-product matrix: `skew(w) @ x == np.cross(w, x)`."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def line_angle(d_u: float, d_v: float) -> float:
    """Angle [rad] in [-pi/2, pi/2) of the image line along `(d_u, d_v)` [px]; an `atan2`
    already in range is returned unchanged (no rounding from a modulo)."""
    angle = math.atan2(d_v, d_u)
    if angle >= math.pi / 2:
        return angle - math.pi
    if angle < -math.pi / 2:
        return angle + math.pi
    return angle


def wrap_line_angle(angle_rad: np.ndarray | float) -> np.ndarray:
    """Wrap line angles (or their differences) to [-pi/2, pi/2) (a line's angle is defined modulo pi)."""
    return np.asarray((np.asarray(angle_rad) + np.pi / 2) % np.pi - np.pi / 2)
