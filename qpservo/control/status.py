"""Controller status codes, each with the message a user reads."""

from __future__ import annotations

from enum import Enum


class StatusCode(Enum):
    """What the controller did this frame and why. `value` is the wire name."""

    IDLE = "idle"
    SERVOING = "servoing"
    CONVERGED = "converged"
    UNREACHABLE = "unreachable"
    FEATURE_LOST = "feature_lost"
    FOV_RELAXED = "fov_relaxed"
    ANGLE_DROPPED = "angle_dropped"
    QP_FAILED = "qp_failed"

    @property
    def message(self) -> str:
        return _MESSAGES[self]

    @property
    def is_moving_to_target(self) -> bool:
        """True when the command drives toward the target (not braking to a stop)."""
        return self in (StatusCode.SERVOING, StatusCode.FOV_RELAXED, StatusCode.ANGLE_DROPPED)


_MESSAGES = {
    StatusCode.IDLE: "no target: holding still",
    StatusCode.SERVOING: "servoing toward the target",
    StatusCode.CONVERGED: "every image error within tolerance for the settle frames: holding",
    StatusCode.UNREACHABLE: "the image error stopped falling (target out of reach within the limits): holding",
    StatusCode.FEATURE_LOST: "a fingertip marker is not visible in an image: braking to a stop",
    StatusCode.FOV_RELAXED: "the field-of-view limit could not be met with the joint limits: it was relaxed this frame",
    StatusCode.ANGLE_DROPPED: "the fingertips are too close together in an image for the angle feature "
                              "(the finger line points nearly at a camera): servoing the points alone this frame",
    StatusCode.QP_FAILED: "the QP solver found no solution: braking to a stop",
}
