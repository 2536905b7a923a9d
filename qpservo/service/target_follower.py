"""`TargetFollower`: keep the clicked target under the cameras that move (Atlas's head).

Per camera, a template tracker follows the clicked patch while the gripper is away.
When the detected gripper comes within `freeze_radius_px` of the target, the patch is
about to be covered by the hand and template matching would slide onto it, so the
target is anchored instead: its pixel is back-projected at the depth the model gives
the fingertip centre (the hand is at the target's depth by then),

    P = p_c + R_c Z K^-1 [u, v, 1]^T      (in the model's base frame, (u, v) undistorted),

and re-projected every frame through the camera pose the measured joints give, so the
head's motion (neck, back) is still followed. Motion the joints do not see (the
pelvis swaying in the world) is not; it is small at the end of a reach.

The follower speaks measured (distorted) pixels, as the tracker and the click do: the
anchor undistorts the pixel it starts from and distorts the pixel it projects, and the
controller undistorts the target once (`Controller.retarget`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from qpservo.camera import PinholeCamera
from qpservo.control.features import camera_pose_world
from qpservo.errors import InvalidCameraError, InvalidInputError
from qpservo.perception.gripper import GripperDetection
from qpservo.perception.target import TargetObservation, TargetTracker
from qpservo.robot import RobotModel

FREEZE_RADIUS_PX = 40.0
"""Gripper centre this close to the target: anchor the target instead of matching it [px]."""
RELEASE_RADIUS_PX = 60.0
"""... and match again once it is this far (hysteresis) [px]."""


class _CameraFollower:
    def __init__(self, tracker: TargetTracker) -> None:
        self.tracker = tracker
        self.px = np.asarray(tracker.last.px, dtype=float)
        self.anchor_base: np.ndarray | None = None


class TargetFollower:
    """Follows one clicked target in a stereo pair; see the module docstring."""

    def __init__(self, robot: RobotModel, cameras: Sequence[PinholeCamera], images: Sequence[np.ndarray],
                 clicks_px: Sequence[tuple[float, float]], clean_score: float) -> None:
        """Raises `InvalidInputError` when a click is too close to its image border to track."""
        self.robot = robot
        self.cameras = tuple(cameras)
        self.followers = [
            _CameraFollower(TargetTracker(image, click, clean_score=clean_score))
            for image, click in zip(images, clicks_px, strict=True)
        ]

    def update(self, images: Sequence[np.ndarray], gripper: Sequence[GripperDetection]) -> list[np.ndarray] | None:
        """The target pixel in each image this frame, or None when a tracker lost it.

        The robot model must already be at this frame's measured joint positions.
        """
        out = []
        for follower, camera, image, detection in zip(self.followers, self.cameras, images, gripper, strict=True):
            px = self._follow(follower, camera, image, detection)
            if px is None:
                return None
            out.append(px)
        return out

    def _follow(self, f: _CameraFollower, camera: PinholeCamera, image: np.ndarray,
                detection: GripperDetection) -> np.ndarray | None:
        near = None
        if detection.found and detection.centre_px is not None:
            near = float(np.linalg.norm(detection.centre_px - f.px))
        if f.anchor_base is None and near is not None and near < FREEZE_RADIUS_PX:
            f.anchor_base = self._anchor(camera, f.px)
        elif f.anchor_base is not None and (near is None or near > RELEASE_RADIUS_PX):
            f.anchor_base = None
            f.tracker.last = TargetObservation(True, f.px.copy(), 1.0)  # search from where it was
        if f.anchor_base is not None:
            p_wc, R_wc = camera_pose_world(self.robot, camera)
            try:
                f.px = camera.distort_pixels(camera.project(R_wc.T @ (f.anchor_base - p_wc)))[0]
            except InvalidCameraError:
                return None
            return f.px
        seen = f.tracker.update(image)
        if not seen.found:
            return None
        f.px = np.asarray(seen.px, dtype=float)
        return f.px

    def _anchor(self, camera: PinholeCamera, px: np.ndarray) -> np.ndarray:
        """The target's point in the model base frame, at the fingertip centre's depth."""
        p_wc, R_wc = camera_pose_world(self.robot, camera)
        tips = np.array([self.robot.site_position(s) for s in self.robot.spec.fingertip_sites])
        depth = float(np.mean((R_wc.T @ (tips - p_wc).T)[2]))
        if depth <= 0:
            raise InvalidInputError("the gripper is behind the camera in the model: cannot anchor the target")
        u, v = camera.undistort_pixels(px)[0]
        ray = np.linalg.solve(camera.K, np.array([u, v, 1.0]))
        return np.asarray(p_wc + R_wc @ (ray * depth))
