"""`FrameObserver`: one stereo pair and its joint state -> the controller's `Observation`.

The gripper is tracked in each image (`GripperTracker`: near the last fingertips, else
the whole image); with `track_target`, the targets move with their clicks (`Followers`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from qpservo.camera import PinholeCamera
from qpservo.control.controller import Observation
from qpservo.messages import JointState
from qpservo.perception.gripper import DetectorParams, GripperDetection
from qpservo.perception.tracker import GripperTracker
from qpservo.service.events import FramePair
from qpservo.service.following import Followers
from qpservo.service.mission import Mission


class FrameObserver:
    """The gripper trackers of both cameras and the followers of the targets."""

    def __init__(self, detector: DetectorParams, followers: Followers) -> None:
        self.trackers = (GripperTracker(detector), GripperTracker(detector))
        self.followers = followers

    def detect(self, frame: FramePair) -> list[GripperDetection]:
        """The gripper in each image of `frame` (left, right)."""
        images = (frame.left.pixels, frame.right.pixels)
        return [tracker.update(image) for tracker, image in zip(self.trackers, images, strict=True)]

    def observe(self, frame: FramePair, detections: Sequence[GripperDetection], joint_state: JointState,
                mission: Mission, cameras: Sequence[PinholeCamera]) -> tuple[Observation, list[np.ndarray] | None]:
        """The observation of this frame given its `detections`, and where the current target
        is in each image (None when it is not followed this frame)."""
        images = (frame.left.pixels, frame.right.pixels)
        followed = self.followers.update(images, detections, joint_state, mission, cameras)
        observation = Observation(joint_state.names, joint_state.position, joint_state.velocity,
                                  (detections[0].fingertips_px, detections[1].fingertips_px))
        return observation, followed
