"""Calibration error: the camera model the sim publishes when told to be wrong.

The perturbed pose is `T_parent_cam' = T_parent_cam * T_err` with `T_err` a rotation
of exactly `error_deg` about a random axis and a translation of exactly
`error_mm` in a random direction (both in the optical frame), drawn from a seeded
generator so a run is repeatable. Rendering keeps using the true cameras.
"""

from __future__ import annotations

import math

import numpy as np

from qpservo.camera import PinholeCamera


def _unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def rotation_about(axis: np.ndarray, angle_rad: float) -> np.ndarray:
    """Rodrigues: the 3x3 rotation by `angle_rad` about the unit `axis`."""
    x, y, z = axis
    K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + math.sin(angle_rad) * K + (1.0 - math.cos(angle_rad)) * K @ K


def perturb_camera(
    camera: PinholeCamera, error_mm: float, error_deg: float, rng: np.random.Generator
) -> PinholeCamera:
    """A copy of `camera` whose pose is off by `error_mm` [mm] and `error_deg` [deg]."""
    T_err = np.eye(4)
    T_err[:3, :3] = rotation_about(_unit(rng), math.radians(error_deg))
    T_err[:3, 3] = _unit(rng) * error_mm / 1000.0
    return PinholeCamera(
        camera.width, camera.height, camera.K, camera.D, camera.parent_frame,
        camera.T_parent_cam @ T_err,
    )
