"""The service's `ServiceStatus`: what it says about the newest frame, and when it goes out.

The status `error` is the controller's `s - s*` with each angle in degrees: 4 entries
`(u, v)` per camera [px], or 6 `(u, v, theta)` per camera, theta_deg = 180 / pi theta_rad.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Sequence
from dataclasses import dataclass, field

import numpy as np

from qpservo.control.controller import ControllerStatus
from qpservo.messages import PixelPair, QPStatus, ServiceStatus
from qpservo.perception.gripper import GripperDetection
from qpservo.service.mission import Mission, ServiceState, State


@dataclass
class FrameReport:
    """What the status reports about the newest frame pair.

    Attributes:
        seq, stamp_s: the frame's `seq` and stamp (the robot's clock) [s].
        controller: the controller's status for the target being reported (None before
            its first frame).
        target_px: the target's pixel in each image (the click, or where it was followed).
        latency_ms: the last answered frame's arrival to its command being published.
        stages_ms: where that went: `wait`, `perception`, `control`, `publish`.
        fingertips_px: the fingertip markers found in each image of the frame (None where
            the gripper was not found; None for both before the first observed frame).
    """

    seq: int | None = None
    stamp_s: float | None = None
    controller: ControllerStatus | None = None
    target_px: PixelPair | None = None
    latency_ms: float | None = None
    stages_ms: dict[str, float] = field(default_factory=dict)
    fingertips_px: tuple[PixelPair | None, PixelPair | None] | None = None


def fingertips_report(detections: Sequence[GripperDetection]) -> tuple[PixelPair | None, PixelPair | None]:
    """The fingertip marker pixels of each image's detection, as the status reports them."""
    def pair(tips: np.ndarray | None) -> PixelPair | None:
        if tips is None:
            return None
        (u0, v0), (u1, v1) = tips.tolist()
        return (u0, v0), (u1, v1)

    return pair(detections[0].fingertips_px), pair(detections[1].fingertips_px)


def status_error(error: np.ndarray) -> tuple[float, ...]:
    """`s - s*` as the status carries it: angles (entries 2 and 5 of 6) in degrees."""
    values = error.tolist()
    if len(values) == 6:
        values[2], values[5] = math.degrees(values[2]), math.degrees(values[5])
    return tuple(values)


def service_status(wall_s: float, state: ServiceState, mission: Mission, frame: FrameReport,
                   solver: str) -> ServiceStatus:
    """The status now (`wall_s`: wall time [s]); `solver` is reported before any QP ran."""
    status = frame.controller if state.state is not State.IDLE else None
    qp = QPStatus(status.solver, status.solve_us, status.active_limits) if status else QPStatus(solver)
    return ServiceStatus(
        stamp=wall_s,
        state=state.state.value,
        reason=state.reason,
        target_id=mission.target_id,
        queue_ids=tuple(r.id for r in mission.queue),
        error=status_error(status.error) if status else (),
        error_norm_px=status.error_norm_px if status else 0.0,
        initial_error_norm_px=status.initial_error_norm_px if status else 0.0,
        frame_seq=frame.seq,
        frame_stamp=frame.stamp_s,
        latency_ms=frame.latency_ms,
        stages_ms=dict(frame.stages_ms),
        target_px=frame.target_px if status else None,
        fingertips_px=frame.fingertips_px,
        qp=qp,
    )


class StatusPacer:
    """When the status goes out: whenever what it says changes (`key`), when forced,
    and otherwise at `rate_hz`."""

    def __init__(self, rate_hz: float) -> None:
        self.period_s = 1.0 / rate_hz
        self._next_mono_s = -math.inf
        self._last_key: Hashable = None

    def force(self) -> None:
        """Publish at the next `due` (every change a client asked for)."""
        self._next_mono_s = -math.inf

    def due(self, mono_s: float, key: Hashable) -> bool:
        """Whether to publish now [s, monotonic]; if so, the next is due one period later."""
        if mono_s < self._next_mono_s and key == self._last_key:
            return False
        self._last_key, self._next_mono_s = key, mono_s + self.period_s
        return True
