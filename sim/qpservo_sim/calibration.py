"""Calibration error: the camera model the sim publishes when told to be wrong.

The perturbed pose is `T_parent_cam' = T_parent_cam * T_err` with `T_err` a rotation
of exactly `error_deg` about a random axis and a translation of exactly
`error_mm` in a random direction (both in the optical frame), drawn from a seeded
generator so a run is repeatable. The perturbed intrinsics (`[cameras]` of
`qpservo_sim.perturbation`) are

    fx' = fx (1 + n_x),  fy' = fy (1 + n_y),  n ~ N(0, focal_error_frac^2),
    (cx', cy') = (cx, cy) + principal_error_px * (a random unit vector),

and the published distortion is zero whatever the true lens has. Rendering keeps
using the true cameras.
"""

from __future__ import annotations

import math

import numpy as np

from qpservo.camera import PinholeCamera
from qpservo_sim.perturbation import CameraErrors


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


def published_cameras(true_cameras: tuple[PinholeCamera, PinholeCamera], errors: CameraErrors,
                      seed: int) -> tuple[PinholeCamera, PinholeCamera]:
    """The (left, right) camera info the sim publishes for its true cameras: the poses off
    by the extrinsic error (drawn first, left then right, from `default_rng(seed)`, as
    `--calib-error-*` always drew them), then the intrinsics from a stream of their own."""
    pose_rng = np.random.default_rng(seed)
    posed = [perturb_camera(cam, errors.position_error_m * 1000.0, errors.rotation_error_deg, pose_rng)
             for cam in true_cameras]
    rng = np.random.default_rng([seed, 0xCA11])
    out = []
    for cam in posed:
        K = cam.K.copy()
        K[[0, 1], [0, 1]] *= 1.0 + rng.normal(0.0, errors.focal_error_frac, 2)
        angle = rng.uniform(0.0, 2.0 * math.pi)
        K[:2, 2] += errors.principal_error_px * np.array([math.cos(angle), math.sin(angle)])
        out.append(PinholeCamera(cam.width, cam.height, K, np.zeros(5), cam.parent_frame, cam.T_parent_cam))
    return out[0], out[1]
