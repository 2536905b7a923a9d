"""`Controller.step(observation) -> (command, status)`: stereo IBVS, pure, no I/O.

Each frame the controller

1. sets the model to the measured joint positions and builds this frame's joint boxes
   (velocity, acceleration around the previous command, braking position) and their
   intersection, the one box the QP is bounded by and the command clipped to;
2. measures the stereo error `e = s - s*` from the fingertip pixels (undistorted) and
   computes the model's view of the fingertips (once: the task and the image limits share
   it); a target's angle is servoed only while it is defined (`StereoView.angle_defined`),
   else the points alone (ANGLE_DROPPED);
3. hands both to its control law (`qpservo.control.laws`, chosen by `ControlMode`): the
   limited QP (`qp`), the paper's Eq. 8 (`pinv`) or the position-based baseline (`pbvs`);
4. shapes the law's velocity into the command (`qpservo.control.shaping`): braking when the law
   has none, clipping to the joint velocity box (every law's, every frame), and the
   acceleration output.

Nothing to servo (no target, a fingertip not found, no model view) brakes too; the law
reports converged and unreachable (`qpservo.control.progress`), both then held until a new target.

Every frame's command is for the period `dt` the caller measured (the interval between
the frames it pairs: frames drop, cameras differ in rate), bounded to
`PERIOD_BOUNDS` x `control_period_s` (`bounded_period`); without one, `control_period_s`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from qpservo.camera import PinholeCamera
from qpservo.config import ControllerConfig, ControlMode
from qpservo.control.controller_io import Command, ControllerStatus, Observation, StereoTarget
from qpservo.control.features import (
    StereoView,
    check_fingertips,
    measured_stereo_features,
    pixel_error_norms,
    point_rows,
    stereo_error,
)
from qpservo.control.laws.law import ControlLaw, Frame, LawResult, QPRecord
from qpservo.control.laws.pbvs import PBVSLaw
from qpservo.control.laws.pinv import PinvLaw
from qpservo.control.laws.qp import QPLaw
from qpservo.control.limits import PositionLimit, acceleration_bounds
from qpservo.control.shaping import Box, acceleration_command, brake_velocity, clip_to_box, intersect_boxes
from qpservo.control.status import StatusCode
from qpservo.errors import InvalidCameraError, InvalidInputError
from qpservo.robot import RobotModel

__all__ = ["Command", "Controller", "ControllerStatus", "Observation", "StereoTarget", "bounded_period", "make_law"]

PERIOD_BOUNDS = (0.5, 3.0)
"""A measured control period is held within these multiples of the nominal one: a
shorter one (frames bunched by the transport) would inflate the velocities `dq / dt`, a
longer one (more than two frame pairs dropped in a row) would let the acceleration and
braking boxes open wider than the robot has been seen to keep up with."""


def bounded_period(measured_s: float | None, nominal_s: float) -> float:
    """The period a command is for [s]: `measured_s` within `PERIOD_BOUNDS` x `nominal_s`
    (`nominal_s` when nothing was measured or it is not a positive finite number)."""
    if measured_s is None or not math.isfinite(measured_s) or measured_s <= 0.0:
        return nominal_s
    lo, hi = PERIOD_BOUNDS
    return min(max(measured_s, lo * nominal_s), hi * nominal_s)


def make_law(
    mode: ControlMode, robot: RobotModel, cameras: tuple[PinholeCamera, PinholeCamera], config: ControllerConfig
) -> ControlLaw:
    """The control law of `mode`."""
    match mode:
        case ControlMode.QP:
            return QPLaw(robot, config)
        case ControlMode.PINV:
            return PinvLaw(robot, config)
        case ControlMode.PBVS:
            return PBVSLaw(robot, cameras, config)


class Controller:
    """Stereo IBVS controller for one robot and one calibrated camera pair.

    Attributes:
        law: the control law of `config.mode`.
        last_qp: what the last frame's QP was built from (None when it built none);
            `laws.mink_reference.mink_inputs` states it with mink.
    """

    def __init__(
        self,
        robot: RobotModel,
        cameras: tuple[PinholeCamera, PinholeCamera],
        config: ControllerConfig | None = None,
    ) -> None:
        self.robot = robot
        self.cameras = cameras
        self.config = config or ControllerConfig()
        self.dt_s = self.config.control_period_s
        self.law: ControlLaw = make_law(self.config.mode, robot, cameras, self.config)
        self.position_limit = PositionLimit(robot, self.config.position_margin_rad)
        v_max = robot.spec.velocity_limits_rad_s
        self._velocity_box: Box = (-v_max, v_max)
        self.view = StereoView(robot, cameras)
        self._distorted = tuple(camera.has_distortion for camera in cameras)  # else measured pixels are ideal
        self.target: StereoTarget | None = None
        self.last_qp: QPRecord | None = None
        self._target_s: np.ndarray | None = None
        self._v_prev: np.ndarray | None = None
        self._initial_error_norm_px = math.nan

    # ----------------------------------------------------------------- targets
    def set_target(self, target: StereoTarget | None) -> None:
        """Servo to `target` from the next frame (None: hold still; a refused target holds still too)."""
        self.target, self._target_s = target, None
        if target is not None:
            px = [
                camera.undistort_pixels(np.asarray(p, dtype=float))[0]
                for camera, p in zip(self.cameras, (target.left_px, target.right_px), strict=True)
            ]
            for camera, p, side in zip(self.cameras, px, ("left", "right"), strict=True):
                if not camera.contains(p).all():
                    raise InvalidInputError(
                        f"target {side} pixel {p.tolist()} is outside the {camera.width}x{camera.height} image"
                    )
            angle = [] if target.angle_rad is None else [target.angle_rad]
            self._target_s = np.array([*px[0], *angle, *px[1], *angle])
        self._initial_error_norm_px = math.nan
        self.law.reset()

    def retarget(self, left_px: tuple[float, float], right_px: tuple[float, float]) -> None:
        """Move the current target's pixels (a tracked target) without restarting progress."""
        if self.target is None or self._target_s is None:
            raise InvalidInputError("retarget needs a current target")
        per = 3 if self.target.with_angle else 2
        for i, (camera, p) in enumerate(zip(self.cameras, (left_px, right_px), strict=True)):
            self._target_s[i * per : i * per + 2] = camera.undistort_pixels(np.asarray(p, dtype=float))[0]

    def reset(self) -> None:
        """Forget the target and the previous command (e.g. after the robot was reset)."""
        self.set_target(None)
        self._v_prev = None

    # -------------------------------------------------------------------- step
    def step(self, observation: Observation, dt_s: float | None = None) -> tuple[Command, ControllerStatus]:
        """One control period: measured features + joint state -> joint command.

        `dt_s`: the measured period since the previous frame [s] (`bounded_period`)."""
        dt = bounded_period(dt_s, self.dt_s)
        q, qdot_measured = observation.joint_state(self.robot.spec.controlled_joints)
        self.robot.set_joint_positions(observation.joint_names, q)
        v_prev = self._v_prev if self._v_prev is not None else qdot_measured
        boxes = self.joint_boxes(v_prev, dt)
        box = intersect_boxes(boxes.values())
        result, error, with_angle = self._decide(observation, v_prev, boxes, box, dt)
        a_max = self.robot.spec.acceleration_limits_rad_s2
        brake = brake_velocity(v_prev, a_max, dt)
        v = clip_to_box(result.velocity_rad_s if result.velocity_rad_s is not None else brake, box, brake)
        names = self.robot.spec.controlled_joints
        empty = box[1] < box[0]
        conflicts = tuple(f"limit_conflict:{names[i]}" for i in np.flatnonzero(empty)) if empty.any() else ()
        self._v_prev = v
        self.last_qp = result.qp
        a = acceleration_command(v, v_prev, dt, a_max, self.config.velocity_feedback_1_s, qdot_measured)
        norms = pixel_error_norms(error, with_angle) if error.size else np.zeros(0)
        status = ControllerStatus(
            code=result.code,
            error=error,
            error_norm_px=math.sqrt(norms @ norms),
            initial_error_norm_px=self._initial_error_norm_px,
            solve_us=result.solve_us,
            solver=self.law.solver,
            active_limits=result.active_limits + conflicts,
            build_us=result.build_us,
        )
        return Command(self.robot.spec.controlled_joints, v, a), status

    def _decide(
        self, observation: Observation, v_prev: np.ndarray, boxes: dict[str, Box], box: Box, dt_s: float
    ) -> tuple[LawResult, np.ndarray, bool]:
        """The law's result for this frame, the measured error (empty when not measured) and
        whether it has the angle rows."""
        unmeasured = np.zeros(0)
        target, target_s = self.target, self._target_s
        if target is None or target_s is None:
            return LawResult(StatusCode.IDLE), unmeasured, False
        if any(px is None for px in observation.fingertips_px):
            return LawResult(StatusCode.FEATURE_LOST), unmeasured, False
        measured = np.array([  # (c, 2, 2) ideal px
            camera.undistort_pixels(check_fingertips(px)) if distorted else check_fingertips(px)
            for camera, distorted, px in zip(self.cameras, self._distorted, observation.fingertips_px, strict=True)
            if px is not None
        ])
        try:
            self.view.update()
        except InvalidCameraError:  # the model puts a fingertip behind a camera: no Jacobian
            error = stereo_error(measured_stereo_features(measured, False), point_rows(target_s), False)
            return LawResult(StatusCode.QP_FAILED), error, False
        with_angle = target.with_angle and self.view.angle_defined(measured)
        error = stereo_error(
            measured_stereo_features(measured, with_angle), target_s if with_angle else point_rows(target_s),
            with_angle,
        )
        if math.isnan(self._initial_error_norm_px):
            norms = pixel_error_norms(error, with_angle)
            self._initial_error_norm_px = math.sqrt(norms @ norms)
        dropped = target.with_angle and not with_angle
        frame = Frame(error, with_angle, target.tolerance_px, target_s, self.view, measured, v_prev,
                      boxes, box, dt_s, dropped)
        result = self.law.command(frame)
        if dropped and result.code is StatusCode.SERVOING:
            result = dataclasses.replace(result, code=StatusCode.ANGLE_DROPPED)
        return result, error, with_angle

    def joint_boxes(self, v_prev: np.ndarray, dt_s: float | None = None) -> dict[str, Box]:
        """This frame's joint velocity boxes by name [rad/s]: velocity, acceleration around
        `v_prev`, braking position at the model's configuration, for a period of `dt_s`
        (default `control_period_s`)."""
        dt = self.dt_s if dt_s is None else dt_s
        configuration = self.robot.configuration
        return {
            "velocity": self._velocity_box,
            "acceleration": acceleration_bounds(v_prev, self.robot.spec.acceleration_limits_rad_s2, dt),
            "position": self.position_limit.velocity_bounds(configuration, dt),
        }

    # ---------------------------------------------------------------- commands
    def brake(self, dt_s: float | None = None) -> Command:
        """A command slowing the last one toward zero at the acceleration limit, without a
        new observation (stale input), for the measured period `dt_s` (`bounded_period`);
        the next `step` continues from it."""
        dt = bounded_period(dt_s, self.dt_s)
        v_prev = self._last_velocity()
        a_max = self.robot.spec.acceleration_limits_rad_s2
        v = brake_velocity(v_prev, a_max, dt)
        self._v_prev = v
        return Command(self.robot.spec.controlled_joints, v, acceleration_command(v, v_prev, dt, a_max))

    def _last_velocity(self) -> np.ndarray:
        return self._v_prev if self._v_prev is not None else np.zeros(len(self.robot.controlled_dofs))
