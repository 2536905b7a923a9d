"""`ControlLaw`: one frame's measurement and model in, a joint velocity (or brake) out.

The controller measures, checks and shapes; a law only decides. Each frame it is given a
`Frame` (the measured error, the model's view at the measured joint positions, the joint
limits built for this frame) and returns a `LawResult`: a status code and a velocity of
the controlled joints, or no velocity (brake). A law keeps per-target state (progress,
the PBVS point, the posture) until `reset`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Protocol

import mink
import numpy as np

from qpservo.control.features import StereoView
from qpservo.control.shaping import Box
from qpservo.control.status import StatusCode


@dataclass(frozen=True)
class Frame:
    """What a law is given each servo frame (the model is at the measured joint positions).

    Attributes:
        error: measured stereo error `e = s - s*` [px, rad]: 6 entries with angles, else 4.
        with_angle: whether `error` has the angle features.
        tolerance_px: each camera's point error counted as reached.
        target_s: the target features (undistorted px, rad), left over right.
        view: the model's fingertips in every camera, updated for this frame.
        v_prev: the previous command (or the measured velocity) [rad/s].
        joint_limits: velocity, acceleration (around `v_prev`) and braking-position limits.
        boxes: their velocity boxes by name [rad/s], what commands are clipped to.
        dt_s: the period this frame's command is for (the measured frame interval,
            bounded: `qpservo.control.controller.bounded_period`) [s].
        angle_dropped: the target has an angle, but it is not servoed this frame (the finger
            line points nearly at a camera: `StereoView.angle_defined`); `error` is the points'.
    """

    error: np.ndarray
    with_angle: bool
    tolerance_px: float
    target_s: np.ndarray
    view: StereoView
    v_prev: np.ndarray
    joint_limits: tuple[mink.Limit, ...]
    boxes: Mapping[str, Box]
    dt_s: float
    angle_dropped: bool = False


@dataclass(frozen=True)
class QPInputs:
    """The tasks, limits and equality constraints one frame's QP was built from."""

    tasks: tuple[mink.Task, ...]
    limits: tuple[mink.Limit, ...]
    constraints: tuple[mink.Task, ...]


@dataclass(frozen=True)
class LawResult:
    """A law's decision for one frame.

    Attributes:
        code: SERVOING, or why not (CONVERGED, UNREACHABLE, FOV_RELAXED, QP_FAILED, ...);
            the controller reports a SERVOING frame without its angle as ANGLE_DROPPED.
        velocity_rad_s: the controlled joints' velocity, or None to brake.
        solve_us: time spent building and solving a QP [us] (0 without one).
        active_limits: limits the solution touches (`velocity:joint1`, `fov`, ...).
        qp: what the QP was built from, when there was one.
    """

    code: StatusCode
    velocity_rad_s: np.ndarray | None = None
    solve_us: float = 0.0
    active_limits: tuple[str, ...] = ()
    qp: QPInputs | None = None


class ControlLaw(Protocol):
    """A control law (`qpservo.control.laws`); the controller picks one by `ControlMode`."""

    @property
    def solver(self) -> str:
        """What the status reports as the solver (the QP backend, or `pinv`)."""
        ...

    def reset(self) -> None:
        """Forget the per-target state (a new target)."""
        ...

    def command(self, frame: Frame) -> LawResult:
        """This frame's decision."""
        ...
