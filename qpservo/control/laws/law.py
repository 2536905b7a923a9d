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

from qpservo.control.features import ModelView, StereoView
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
        fingertips_px: the measured fingertips (undistorted px), (c, 2, 2) left over right.
        v_prev: the previous command (or the measured velocity) [rad/s].
        boxes: the velocity, acceleration (around `v_prev`) and braking-position boxes by
            name [rad/s], and `box` their intersection: what commands are clipped to.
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
    fingertips_px: np.ndarray
    v_prev: np.ndarray
    boxes: Mapping[str, Box]
    box: Box
    dt_s: float
    angle_dropped: bool = False


@dataclass(frozen=True)
class QPRecord:
    """What one frame's QP was built from, enough to state it again with mink
    (`qpservo.control.laws.mink_reference`).

    Attributes:
        task: the law's task (built at `q`).
        q: the model's configuration (nq,); `posture_q`: the posture task's target (nq,).
        v_prev, dt_s: the acceleration limit's previous command [rad/s] and the period [s].
        view, fingertips_px: the model view and the measured fingertips the image rows
            were linearised with; `image_rows`: False when the image limits were relaxed.
    """

    task: mink.Task
    q: np.ndarray
    posture_q: np.ndarray
    v_prev: np.ndarray
    dt_s: float
    view: ModelView
    fingertips_px: np.ndarray
    image_rows: bool


@dataclass(frozen=True)
class LawResult:
    """A law's decision for one frame.

    Attributes:
        code: SERVOING, or why not (CONVERGED, UNREACHABLE, FOV_RELAXED, QP_FAILED, ...);
            the controller reports a SERVOING frame without its angle as ANGLE_DROPPED.
        velocity_rad_s: the controlled joints' velocity, or None to brake.
        build_us, solve_us: time spent building the QP and in its solver [us] (0 without one).
        active_limits: limits the solution touches (`velocity:joint1`, `fov`, ...).
        qp: what the QP was built from, when there was one.
    """

    code: StatusCode
    velocity_rad_s: np.ndarray | None = None
    solve_us: float = 0.0
    build_us: float = 0.0
    active_limits: tuple[str, ...] = ()
    qp: QPRecord | None = None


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
