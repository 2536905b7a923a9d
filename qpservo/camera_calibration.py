"""A camera's pose in a robot frame from the robot's own fingertip markers.

At each of several still poses of the robot, forward kinematics places the two
fingertip marker centres at `P_i` in the camera's parent frame, and the image shows them
at `p_i` [px]. The pose `T_cam_parent = (R, t)` minimises the reprojection error

    sum_i || pi(K, D, R P_i + t) - p_i ||^2

(OpenCV: `solvePnP` from the published pose, then Levenberg-Marquardt refinement, after
dropping points whose residual exceeds `OUTLIER_FACTOR` times the median). The markers
look alike, so each pose's detections are matched to the model's markers by the
assignment that reprojects best through the current estimate. With `refine_intrinsics`,
fx, fy, cx, cy and k1 are estimated too (`calibrateCamera` from the published K, one view
of non-planar points).

Uncertainty: with J the Jacobian of the residuals in (rvec, tvec) and the residual
variance s^2 = r.r / (2n - 6), cov(rvec, tvec) = s^2 (J^T J)^-1, propagated linearly to
the camera centre c = -R^T t [m] and to the rotation angle [deg] (1 sigma).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from qpservo.camera import PinholeCamera
from qpservo.errors import InvalidInputError

OUTLIER_FACTOR = 4.0
"""A point whose residual exceeds this times the median residual (and 1 px) is dropped."""
MIN_POSES = 4


@dataclass(frozen=True)
class MarkerView:
    """One still pose as one camera saw it.

    Attributes:
        points_parent: (2, 3) the two fingertip marker centres in the camera's parent frame [m].
        pixels: (2, 2) the two detected marker centres [px], in any order.
    """

    points_parent: np.ndarray
    pixels: np.ndarray


@dataclass(frozen=True)
class PoseEstimate:
    """The calibrated camera and how well it fits.

    Attributes:
        camera: the input camera with the estimated `T_parent_cam` (and intrinsics, if refined).
        rms_px: root-mean-square reprojection error of the points kept [px].
        points_used, points_dropped: how many marker observations were fitted / rejected.
        sigma_position_m: 1-sigma uncertainty of the camera centre per parent axis [m].
        sigma_rotation_deg: 1-sigma uncertainty of the orientation (norm of the rotation-vector sigmas) [deg].
    """

    camera: PinholeCamera
    rms_px: float
    points_used: int
    points_dropped: int
    sigma_position_m: np.ndarray
    sigma_rotation_deg: float


def estimate_pose(guess: PinholeCamera, views: Sequence[MarkerView], refine_intrinsics: bool = False) -> PoseEstimate:
    """Fit the camera pose (and optionally intrinsics) to `views`, starting from `guess`.

    Raises:
        InvalidInputError: fewer than `MIN_POSES` views, or a view of the wrong shape.
    """
    if len(views) < MIN_POSES:
        raise InvalidInputError(f"camera calibration needs marker views from at least {MIN_POSES} poses, "
                                f"got {len(views)}")
    for view in views:
        if np.shape(view.points_parent) != (2, 3) or np.shape(view.pixels) != (2, 2):
            raise InvalidInputError("a marker view needs (2, 3) points and (2, 2) pixels")
    K, D = guess.K.copy(), guess.D.copy()
    rvec, tvec = _pose_vectors(np.linalg.inv(guess.T_parent_cam))
    keep = np.ones(2 * len(views), dtype=bool)
    for _ in range(3):  # match, fit, drop outliers; twice more from the new estimate
        points, pixels = _matched(views, K, D, rvec, tvec)
        if refine_intrinsics:
            K, D, rvec, tvec = _fit_intrinsics(points[keep], pixels[keep], guess, K, D, rvec, tvec)
        else:
            _ok, rvec, tvec = cv2.solvePnP(points[keep], pixels[keep], K, D, rvec, tvec, useExtrinsicGuess=True,
                                           flags=cv2.SOLVEPNP_ITERATIVE)
            rvec, tvec = cv2.solvePnPRefineLM(points[keep], pixels[keep], K, D, rvec, tvec)
        residual = _residuals(points, pixels, K, D, rvec, tvec)
        keep = residual <= max(1.0, OUTLIER_FACTOR * float(np.median(residual)))
    points, pixels = _matched(views, K, D, rvec, tvec)
    residual = _residuals(points, pixels, K, D, rvec, tvec)
    sigma_c, sigma_r = _uncertainty(points[keep], K, D, rvec, tvec, residual[keep])
    T_cam_parent = np.eye(4)
    T_cam_parent[:3, :3] = cv2.Rodrigues(rvec)[0]
    T_cam_parent[:3, 3] = tvec.ravel()
    camera = PinholeCamera(guess.width, guess.height, K, D, guess.parent_frame, _rigid_inverse(T_cam_parent))
    return PoseEstimate(camera, float(np.sqrt(np.mean(residual[keep] ** 2))), int(keep.sum()),
                        int((~keep).sum()), sigma_c, sigma_r)


def pose_difference(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """(distance [m], rotation angle [deg]) between two 4x4 poses."""
    R = a[:3, :3].T @ b[:3, :3]
    angle = math.degrees(math.acos(max(-1.0, min(1.0, (float(np.trace(R)) - 1.0) / 2.0))))
    return float(np.linalg.norm(a[:3, 3] - b[:3, 3])), angle


def _pose_vectors(T_cam_parent: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return cv2.Rodrigues(T_cam_parent[:3, :3])[0], T_cam_parent[:3, 3].reshape(3, 1).copy()


def _rigid_inverse(T: np.ndarray) -> np.ndarray:
    inverse = np.eye(4)
    inverse[:3, :3] = T[:3, :3].T
    inverse[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return inverse


def _project(points: np.ndarray, K: np.ndarray, D: np.ndarray, rvec: np.ndarray, tvec: np.ndarray) -> np.ndarray:
    return cv2.projectPoints(points, rvec, tvec, K, D)[0].reshape(-1, 2)


def _matched(views: Sequence[MarkerView], K: np.ndarray, D: np.ndarray, rvec: np.ndarray,
             tvec: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(2n, 3) points and (2n, 2) pixels, each view's two detections in the order that
    reprojects best."""
    points = np.concatenate([np.asarray(v.points_parent, float) for v in views])
    predicted = _project(points, K, D, rvec, tvec).reshape(-1, 2, 2)
    pixels = []
    for view, model in zip(views, predicted, strict=True):
        seen = np.asarray(view.pixels, float)
        swapped = seen[::-1]
        pixels.append(seen if np.sum((seen - model) ** 2) <= np.sum((swapped - model) ** 2) else swapped)
    return points, np.concatenate(pixels)


def _residuals(points: np.ndarray, pixels: np.ndarray, K: np.ndarray, D: np.ndarray, rvec: np.ndarray,
               tvec: np.ndarray) -> np.ndarray:
    return np.asarray(np.linalg.norm(_project(points, K, D, rvec, tvec) - pixels, axis=1))


def _fit_intrinsics(points: np.ndarray, pixels: np.ndarray, guess: PinholeCamera, K: np.ndarray, D: np.ndarray,
                    rvec: np.ndarray, tvec: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    flags = (cv2.CALIB_USE_INTRINSIC_GUESS | cv2.CALIB_USE_EXTRINSIC_GUESS | cv2.CALIB_ZERO_TANGENT_DIST
             | cv2.CALIB_FIX_K2 | cv2.CALIB_FIX_K3)
    _rms, K, D, rvecs, tvecs = cv2.calibrateCamera(
        [points.astype(np.float32)], [pixels.astype(np.float32)], (guess.width, guess.height), K.copy(),
        D.copy(), [rvec.copy()], [tvec.copy()], flags=flags)
    return K, np.asarray(D, float).ravel()[:5], rvecs[0], tvecs[0]


def _uncertainty(points: np.ndarray, K: np.ndarray, D: np.ndarray, rvec: np.ndarray, tvec: np.ndarray,
                 residual: np.ndarray) -> tuple[np.ndarray, float]:
    """1-sigma camera-centre [m] and rotation [deg] uncertainty (see the module docstring)."""
    _proj, jacobian = cv2.projectPoints(points, rvec, tvec, K, D)
    J = jacobian[:, :6]  # d(pixels)/d(rvec, tvec)
    dof = max(1, 2 * len(points) - 6)
    variance = float(np.sum(residual**2)) / dof
    cov = variance * np.linalg.pinv(J.T @ J)

    def centre(x: np.ndarray) -> np.ndarray:
        R = cv2.Rodrigues(x[:3].reshape(3, 1))[0]
        return np.asarray(-R.T @ x[3:])

    x0 = np.concatenate([rvec.ravel(), tvec.ravel()])
    step = 1e-6
    Jc = np.column_stack([(centre(x0 + step * e) - centre(x0 - step * e)) / (2 * step) for e in np.eye(6)])
    sigma_c = np.sqrt(np.clip(np.diag(Jc @ cov @ Jc.T), 0.0, None))
    sigma_r = math.degrees(math.sqrt(max(0.0, float(np.trace(cov[:3, :3])))))
    return sigma_c, sigma_r
