"""`Followers`: with `track_target`, every target not yet done follows its click.

One `TargetFollower` per target that is active, queued, or the reached one still
tracked (`after_convergence = "track"`), by id, each started on the newest frame when
the target arrives (the frame the user clicked on), so a queued target is where the
click meant when its turn comes, however the cameras moved since. A click without
texture to follow (or too near the border) stays fixed (its follower is None).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from qpservo.camera import PinholeCamera
from qpservo.errors import InvalidInputError
from qpservo.messages import JointState, TargetRequest
from qpservo.perception.gripper import GripperDetection
from qpservo.robot import RobotModel
from qpservo.service.mission import Mission
from qpservo.service.target_follower import TargetFollower

TRACK_CLEAN_SCORE = 0.88
"""A tracked target moves only on a clean match (NCC >= this; unoccluded ~0.98 on Atlas): the
gripper reaching it covers the patch and would drag a looser match along (TargetTracker)."""

Pixels = tuple[np.ndarray, np.ndarray]


class Followers:
    """The followers of one service's targets (see the module docstring)."""

    def __init__(self, robot: RobotModel, enabled: bool, keep_reached: bool) -> None:
        """`enabled`: `track_target`; `keep_reached`: the reached target is still servoed."""
        self.robot, self.enabled, self.keep_reached = robot, enabled, keep_reached
        self.by_id: dict[str, TargetFollower | None] = {}
        self.last_images: Pixels | None = None
        """The newest frame perceived (left, right): where a new target's click is found."""

    def start(self, request: TargetRequest, cameras: Sequence[PinholeCamera] | None) -> None:
        """Follow `request` from the newest frame (without one yet: from the first)."""
        self.by_id.pop(request.id, None)
        if not self.enabled or self.last_images is None or cameras is None:
            return
        try:
            follower: TargetFollower | None = TargetFollower(
                self.robot, cameras, self.last_images, [request.left_px, request.right_px], TRACK_CLEAN_SCORE)
        except InvalidInputError:
            follower = None  # too close to the border or no texture to track: the click stays fixed
        self.by_id[request.id] = follower

    def update(self, images: Pixels, detections: Sequence[GripperDetection], joint_state: JointState,
               mission: Mission, cameras: Sequence[PinholeCamera]) -> list[np.ndarray] | None:
        """Move every pending target with its clicked patch this frame; returns where the
        current one (active, or the reached one still servoed) is in each image, or None
        when it is not followed this frame."""
        self.last_images = images
        if not self.enabled:
            return None
        current = mission.active
        if current is None and self.keep_reached:
            current = mission.reached
        pending = {r.id: r for r in (*mission.queue, current) if r is not None}
        for done in set(self.by_id) - set(pending):
            del self.by_id[done]
        for request in [r for r in pending.values() if r.id not in self.by_id]:
            self.start(request, cameras)  # submitted before any frame
        self.robot.set_joint_positions(joint_state.names, joint_state.position)
        followed = None
        for target_id, follower in self.by_id.items():
            tracked = follower.update(images, detections) if follower is not None else None
            if current is not None and target_id == current.id:
                followed = tracked
        return followed
