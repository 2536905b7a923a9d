"""Pinhole camera: intrinsics, pose in a robot frame, projection and its Jacobian.

Optical frame convention (OpenCV, ROS `*_optical_frame`): x right, y down, z forward.
A point `P_cam = (X, Y, Z)` with `Z > 0` projects to the ideal (undistorted) pixel

    u = fx X / Z + cx,    v = fy Y / Z + cy,

whose Jacobian is `d(u, v)/dP_cam = [[fx/Z, 0, -fx X/Z^2], [0, fy/Z, -fy Y/Z^2]]`.

Measured pixels carry lens distortion `D = [k1, k2, p1, p2, k3]` (OpenCV's model);
`undistort_pixels` maps them to ideal pixels, so servoing happens in ideal pixels
and the Jacobian above stays exact; `distort_pixels` is its inverse (ideal to measured).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

from qpservo.errors import InvalidCameraError

SIDES = ("left", "right")
"""The two cameras of a stereo pair, in the order every list of them follows."""

MIN_DEPTH_M = 0.05
"""Points closer than this to the image plane (or behind it) are not projected: a camera's
near plane. Nothing nearer is seen (the sim's cameras clip at MuJoCo's `znear` x extent,
5.5 cm in the Panda scenes, 6.7 cm in Atlas's; a real lens does not focus that close),
and the projection Jacobian grows as `f / Z^2` towards the lens."""


def _as_matrix(value: Any, shape: tuple[int, ...], name: str) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:  # OverflowError: an integer beyond the float range
        raise InvalidCameraError(f"{name} must be a numeric array of shape {shape}") from exc
    if array.shape != shape:
        raise InvalidCameraError(f"{name} must have shape {shape}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InvalidCameraError(f"{name} must be finite, got {array.tolist()}")
    return array


def look_at(position: np.ndarray, target: np.ndarray, up: np.ndarray | None = None) -> np.ndarray:
    """Pose (4x4) of an optical frame at `position` whose z axis looks at `target`.

    x points right and y down in the image, with `up` (default world +z) up.
    """
    up = np.array([0.0, 0.0, 1.0]) if up is None else np.asarray(up, dtype=float)
    z = np.asarray(target, dtype=float) - np.asarray(position, dtype=float)
    x = np.cross(z, up)
    if np.linalg.norm(z) < 1e-12 or np.linalg.norm(x) < 1e-12:
        raise InvalidCameraError("look_at needs distinct position and target, not along `up`")
    z, x = z / np.linalg.norm(z), x / np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = position
    return T


def validate_pose(T: np.ndarray, name: str, tol: float = 1e-6) -> np.ndarray:
    """Check that `T` is a 4x4 rigid transform (orthonormal, det +1, last row 0 0 0 1)."""
    T = _as_matrix(T, (4, 4), name)
    R = T[:3, :3]
    if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], atol=tol):
        raise InvalidCameraError(f"{name} last row must be [0, 0, 0, 1], got {T[3].tolist()}")
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-4) or np.linalg.det(R) < 0.0:
        raise InvalidCameraError(
            f"{name} rotation must be orthonormal with determinant +1 (singular or reflected "
            f"pose), got det={np.linalg.det(R):.4g}"
        )
    return T


@dataclass(frozen=True, eq=False)
class PinholeCamera:
    """A calibrated camera rigidly attached to a frame of the robot model.

    Attributes:
        width, height: image size [px].
        K: 3x3 intrinsics [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] [px].
        D: distortion [k1, k2, p1, p2, k3] (OpenCV).
        parent_frame: `world`, or a body or site of the robot model.
        T_parent_cam: pose of the optical frame in `parent_frame` (maps camera
            coordinates to parent coordinates) [m].
    """

    width: int
    height: int
    K: np.ndarray
    D: np.ndarray = field(default_factory=lambda: np.zeros(5))
    parent_frame: str = "world"
    T_parent_cam: np.ndarray = field(default_factory=lambda: np.eye(4))

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value <= 0:
                raise InvalidCameraError(f"{name} must be a positive integer, got {value!r}")
        K = _as_matrix(self.K, (3, 3), "K")
        if K[0, 0] <= 0 or K[1, 1] <= 0:
            raise InvalidCameraError(f"K must have positive fx, fy, got {K[0, 0]}, {K[1, 1]}")
        if not np.allclose(K[2], [0.0, 0.0, 1.0]) or K[1, 0] != 0.0:
            raise InvalidCameraError(f"K last row must be [0, 0, 1], got {K[2].tolist()}")
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "D", _as_matrix(self.D, (5,), "D"))
        if not isinstance(self.parent_frame, str) or not self.parent_frame:
            raise InvalidCameraError(f"parent_frame must be a non-empty string, got {self.parent_frame!r}")
        object.__setattr__(self, "T_parent_cam", validate_pose(self.T_parent_cam, "T_parent_camera"))

    @property
    def fx(self) -> float:
        return float(self.K[0, 0])

    @property
    def fy(self) -> float:
        return float(self.K[1, 1])

    @property
    def cx(self) -> float:
        return float(self.K[0, 2])

    @property
    def cy(self) -> float:
        return float(self.K[1, 2])

    @property
    def has_distortion(self) -> bool:
        return bool((self.D != 0.0).any())

    def project(self, P_cam: np.ndarray) -> np.ndarray:
        """Ideal pixels (N, 2) of points (N, 3) or (3,) in the optical frame.

        Raises:
            InvalidCameraError: a point has `Z <= MIN_DEPTH_M` (behind the camera).
        """
        P = np.atleast_2d(np.asarray(P_cam, dtype=float))
        Z = P[:, 2]
        if np.any(~(Z > MIN_DEPTH_M)):
            raise InvalidCameraError(
                f"points must be in front of the camera (Z > {MIN_DEPTH_M} m), got Z = {Z.tolist()}"
            )
        uv = np.empty((P.shape[0], 2))
        uv[:, 0] = self.fx * P[:, 0] / Z + self.cx
        uv[:, 1] = self.fy * P[:, 1] / Z + self.cy
        return uv if np.ndim(P_cam) == 2 else uv[0]

    def projection_jacobian(self, P_cam: np.ndarray) -> np.ndarray:
        """d(u, v)/dP_cam, shape (2, 3), at one point in the optical frame."""
        X, Y, Z = (float(c) for c in P_cam)
        if not Z > MIN_DEPTH_M:
            raise InvalidCameraError(
                f"point must be in front of the camera (Z > {MIN_DEPTH_M} m), got Z = {Z}"
            )
        return np.array(
            [
                [self.fx / Z, 0.0, -self.fx * X / Z**2],
                [0.0, self.fy / Z, -self.fy * Y / Z**2],
            ]
        )

    def undistort_pixels(self, px: np.ndarray) -> np.ndarray:
        """Map measured (distorted) pixels (N, 2) to ideal pinhole pixels (N, 2)."""
        px = np.array(px, dtype=float, ndmin=2)
        if not self.has_distortion:
            return px
        ideal = cv2.undistortPoints(px.reshape(-1, 1, 2), self.K, self.D, P=self.K)
        return np.asarray(ideal.reshape(-1, 2))

    def distort_pixels(self, px: np.ndarray) -> np.ndarray:
        """Map ideal pinhole pixels (N, 2) to the pixels the lens shows them at (N, 2), the
        inverse of `undistort_pixels`: normalise with K, apply D (OpenCV's model), K again."""
        px = np.atleast_2d(np.asarray(px, dtype=float))
        if not self.has_distortion:
            return px.copy()
        normalised = np.column_stack([(px[:, 0] - self.cx) / self.fx, (px[:, 1] - self.cy) / self.fy,
                                      np.ones(len(px))])
        shown, _ = cv2.projectPoints(normalised, np.zeros(3), np.zeros(3), self.K, self.D)
        return np.asarray(shown.reshape(-1, 2))

    def contains(self, px: np.ndarray, margin_px: float = 0.0) -> np.ndarray:
        """Which pixels (N, 2) lie at least `margin_px` inside the image (pixel centres)."""
        px = np.atleast_2d(np.asarray(px, dtype=float))
        lo = -0.5 + margin_px
        return np.asarray(
            (px[:, 0] >= lo)
            & (px[:, 1] >= lo)
            & (px[:, 0] <= self.width - 0.5 - margin_px)
            & (px[:, 1] <= self.height - 0.5 - margin_px)
        )

    @classmethod
    def from_info(cls, info: Mapping[str, Any]) -> PinholeCamera:
        """Build from a `{ns}/camera/*/info` message (INTERFACE.md section 2)."""
        missing = [k for k in ("width", "height", "K", "parent_frame", "T_parent_camera") if k not in info]
        if missing:
            raise InvalidCameraError(f"camera info lacks {missing}")
        return cls(
            width=info["width"],
            height=info["height"],
            K=info["K"],
            D=info.get("D", [0.0] * 5),
            parent_frame=info["parent_frame"],
            T_parent_cam=info["T_parent_camera"],
        )

    def to_info(self) -> dict[str, Any]:
        """The `{ns}/camera/*/info` message of this camera."""
        return {
            "width": int(self.width),
            "height": int(self.height),
            "K": self.K.tolist(),
            "D": self.D.tolist(),
            "parent_frame": self.parent_frame,
            "T_parent_camera": self.T_parent_cam.tolist(),
        }
