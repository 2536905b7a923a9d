"""`Controller.step(observation) -> (command, status)`: stereo IBVS, pure, no I/O.

Each frame:

1. set the model to the measured joint positions;
2. build the stereo error `e = s - s*` from the MEASURED fingertip pixels (undistorted);
3. solve (mode `qp`)

       min_dq  || W (J dq + alpha e) ||^2 + posture + damping
       s.t.    velocity, acceleration, position (braking) and field-of-view limits,
               dq = 0 on joints the controller does not command,

   with `mink.build_ik` and OSQP (a persistent warm-started workspace by default, or
   any qpsolvers backend by name, see `qp_backends`), and
   clip `v = dq / dt` to the joint boxes so solver tolerance never leaks past a
   hard limit; or (mode `pinv`, the paper's Eq. 8) `v = -(alpha / dt) J^+ e`.

Status: converged after `settle_frames` frames within tolerance; unreachable when the
weighted error has not improved for `stall_window_s`; both then brake to a stop at
the acceleration limit and hold until a new target. A missing fingertip brakes too.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import mink
import numpy as np

from qpservo.camera import PinholeCamera
from qpservo.config import ControllerConfig
from qpservo.errors import DegenerateFeatureError, InvalidCameraError, InvalidInputError
from qpservo.features import (
    StereoView,
    check_fingertips,
    measured_stereo_features,
    pixel_error_norms,
    stereo_error,
)
from qpservo.limits import AccelerationLimit, FieldOfViewLimit, FingertipSeparationLimit, PositionLimit
from qpservo.qp_backends import QPSolver
from qpservo.robot import RobotModel
from qpservo.status import StatusCode
from qpservo.tasks import StereoImageTask, TcpPositionTask
from qpservo.triangulation import triangulate


@dataclass(frozen=True)
class StereoTarget:
    """Where the gripper centre should be in each image, and optionally its angle.

    Attributes:
        left_px, right_px: measured (distorted) target pixels (u, v).
        angle_rad: desired in-image gripper angle in both images, or None.
        tolerance_px: each camera's point error counted as reached.
    """

    left_px: tuple[float, float]
    right_px: tuple[float, float]
    angle_rad: float | None = None
    tolerance_px: float = 2.0

    def __post_init__(self) -> None:
        for name in ("left_px", "right_px"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (2,) or not np.all(np.isfinite(value)):
                raise InvalidInputError(f"target {name} must be two finite pixels (u, v), got {getattr(self, name)!r}")
        if self.angle_rad is not None and not math.isfinite(self.angle_rad):
            raise InvalidInputError(f"target angle must be finite, got {self.angle_rad!r}")
        if not (math.isfinite(self.tolerance_px) and self.tolerance_px > 0):
            raise InvalidInputError(f"tolerance_px must be a positive number, got {self.tolerance_px!r}")

    @property
    def with_angle(self) -> bool:
        return self.angle_rad is not None


@dataclass(frozen=True)
class Observation:
    """One synchronised frame: joint state and the fingertips measured in each image.

    Attributes:
        joint_names, q, qdot: the joint state (any superset of the controlled joints).
        fingertips_px: per camera (left, right), the two fingertip pixels (2, 2) as
            measured (distorted), or None when not found.
    """

    joint_names: tuple[str, ...]
    q: np.ndarray
    qdot: np.ndarray
    fingertips_px: tuple[np.ndarray | None, np.ndarray | None]


@dataclass(frozen=True)
class Command:
    """Joint command for the controlled joints, in the robot spec's order."""

    joint_names: tuple[str, ...]
    velocity_rad_s: np.ndarray
    acceleration_rad_s2: np.ndarray


@dataclass(frozen=True)
class ControllerStatus:
    """What happened this frame. `error` is `s - s*` (px, and rad for angles)."""

    code: StatusCode
    error: np.ndarray
    error_norm_px: float
    initial_error_norm_px: float
    solve_us: float
    solver: str
    active_limits: tuple[str, ...]


class Controller:
    """Stereo IBVS controller for one robot and one calibrated camera pair."""

    def __init__(
        self,
        robot: RobotModel,
        cameras: tuple[PinholeCamera, PinholeCamera],
        config: ControllerConfig | None = None,
    ) -> None:
        self.robot = robot
        self.cameras = cameras
        self.config = config or ControllerConfig()
        c = self.config
        self.qp = QPSolver(c.solver, c.solver_eps)
        self.dt_s = c.control_period_s
        self.acceleration_limit = AccelerationLimit(robot)
        self.position_limit = PositionLimit(robot, c.position_margin_rad)
        self.velocity_limit = mink.VelocityLimit(
            robot.model, dict(zip(robot.spec.controlled_joints, robot.spec.velocity_limits_rad_s, strict=True))
        )
        self.hard_limits: tuple[mink.Limit, ...] = (self.velocity_limit, self.acceleration_limit, self.position_limit)
        self.view = StereoView(robot, cameras)
        self.fov_limit = FieldOfViewLimit(self.view, c.fov_margin_px, c.fov_gain)
        self.separation_limit = FingertipSeparationLimit(self.view, c.min_fingertip_separation_ratio, c.fov_gain)
        frozen = sorted(set(range(robot.nv)) - set(robot.controlled_dofs.tolist()))
        self.frozen_dofs = mink.DofFreezingTask(robot.model, frozen) if frozen else None
        self.position_task = TcpPositionTask(robot, c.alpha, c.max_tcp_speed_m_s * self.dt_s, c.lm_damping)
        self.posture_task = mink.PostureTask(robot.model, cost=c.posture_cost, gain=c.posture_gain)
        self.damping_task = mink.DampingTask(robot.model, cost=c.damping_cost)
        self._image_tasks = {
            with_angle: StereoImageTask(
                self.view,
                with_angle,
                alpha=c.alpha,
                max_step_px=c.max_feature_speed_px_s * self.dt_s,
                max_step_rad=c.max_angle_speed_rad_s * self.dt_s,
                angle_weight_px_per_rad=c.angle_weight_px_per_rad,
                lm_damping=c.lm_damping,
            )
            for with_angle in (False, True)
        }
        self.image_task_in_use = self._image_tasks[False]
        self.target: StereoTarget | None = None
        self._target_s: np.ndarray | None = None
        self._v_prev: np.ndarray | None = None
        self._qdot_measured: np.ndarray | None = None
        self._reset_progress()

    # ----------------------------------------------------------------- targets
    def set_target(self, target: StereoTarget | None) -> None:
        """Servo to `target` from the next frame (None: hold still)."""
        self.target = target
        self._target_s = None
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
            if target.with_angle:
                assert target.angle_rad is not None
                self._target_s = np.array([*px[0], target.angle_rad, *px[1], target.angle_rad])
            else:
                self._target_s = np.concatenate(px)
        self._reset_progress()

    def retarget(self, left_px: tuple[float, float], right_px: tuple[float, float]) -> None:
        """Move the current target's pixels (a tracked target) without restarting progress."""
        if self.target is None or self._target_s is None:
            raise InvalidInputError("retarget needs a current target")
        per = 3 if self.target.with_angle else 2
        for i, (camera, p) in enumerate(zip(self.cameras, (left_px, right_px), strict=True)):
            self._target_s[i * per : i * per + 2] = camera.undistort_pixels(np.asarray(p, dtype=float))[0]

    def _reset_progress(self) -> None:
        self._settled_frames = 0
        self._best_weighted_error = math.inf
        self._frames_since_progress = 0
        self._initial_error_norm_px = math.nan
        self._sticky: StatusCode | None = None
        self._posture_q: np.ndarray | None = None
        self._pbvs_point_w: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the target and the previous command (e.g. after the robot was reset)."""
        self.set_target(None)
        self._v_prev = None

    # -------------------------------------------------------------------- step
    def step(self, observation: Observation) -> tuple[Command, ControllerStatus]:
        """One control period: measured features + joint state -> joint command."""
        q, qdot = self._read_joint_state(observation)
        self._qdot_measured = self._controlled(observation, qdot)
        self.robot.set_joint_positions(observation.joint_names, q)
        v_prev = self._v_prev if self._v_prev is not None else self._controlled(observation, qdot)
        self.acceleration_limit.previous_velocity = v_prev

        target, target_s = self.target, self._target_s
        if target is None or target_s is None:
            return self._brake(v_prev, StatusCode.IDLE, np.zeros(0))
        with_angle = target.with_angle
        if any(px is None for px in observation.fingertips_px):
            return self._brake(v_prev, StatusCode.FEATURE_LOST, np.zeros(0))
        measured = [
            camera.undistort_pixels(check_fingertips(px))
            for camera, px in zip(self.cameras, observation.fingertips_px, strict=True)
            if px is not None
        ]
        try:
            s = measured_stereo_features(measured, with_angle)
        except DegenerateFeatureError:  # fingertips measured on top of each other
            return self._brake(v_prev, StatusCode.FEATURE_LOST, np.zeros(0))
        error = stereo_error(s, target_s, with_angle)
        try:
            self.view.update()
        except InvalidCameraError:  # the model puts a fingertip behind a camera: no Jacobian
            return self._brake(v_prev, StatusCode.QP_FAILED, error)
        if self.config.mode == "pbvs":
            return self._step_pbvs(v_prev, error)
        code = self._update_progress(error, target, with_angle)
        keep_tracking = code is StatusCode.CONVERGED and self.config.after_convergence == "track"
        if code is not StatusCode.SERVOING and not keep_tracking:
            return self._brake(v_prev, code, error)
        if with_angle and not self._angle_defined_in_model():
            # the model's finger line points at a camera: servo the points this frame
            error, with_angle = np.delete(error, [2, 5]), False
        task = self.image_task_in_use = self._image_tasks[with_angle]
        task.set_error(error)
        if self.config.mode == "pinv":
            return self._finish(self._pinv_velocity(task), v_prev, code, error, 0.0, ())
        return self._solve_qp(task, v_prev, error, code)

    def _angle_defined_in_model(self) -> bool:
        try:
            self.view.features(with_angle=True)
        except DegenerateFeatureError:
            return False
        return True

    def _read_joint_state(self, observation: Observation) -> tuple[np.ndarray, np.ndarray]:
        names = observation.joint_names
        q = np.asarray(observation.q, dtype=float)
        qdot = np.asarray(observation.qdot, dtype=float)
        if q.shape != (len(names),) or qdot.shape != (len(names),):
            raise InvalidInputError(
                f"joint state needs one position and one velocity per name ({len(names)}), "
                f"got {q.shape} and {qdot.shape}"
            )
        missing = [j for j in self.robot.spec.controlled_joints if j not in names]
        if missing:
            raise InvalidInputError(f"joint state lacks controlled joints {missing}")
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qdot))):
            raise InvalidInputError("joint positions and velocities must be finite")
        return q, qdot

    def _controlled(self, observation: Observation, values: np.ndarray) -> np.ndarray:
        index = {n: i for i, n in enumerate(observation.joint_names)}
        return np.array([values[index[j]] for j in self.robot.spec.controlled_joints])

    def _update_progress(self, error: np.ndarray, target: StereoTarget, with_angle: bool) -> StatusCode:
        """Image-space progress: converged within `tolerance_px` (and the angle tolerance)."""
        c = self.config
        norms = pixel_error_norms(error, with_angle)
        if math.isnan(self._initial_error_norm_px):
            self._initial_error_norm_px = float(np.linalg.norm(norms))
        within = bool(np.all(norms <= target.tolerance_px))
        if with_angle:
            within &= bool(np.all(np.abs(error[2::3]) <= math.radians(c.tolerance_angle_deg)))
        return self._progress(within, float(np.linalg.norm(self._image_tasks[with_angle].cost * error)))

    def _progress(self, within: bool, weighted_error: float) -> StatusCode:
        """Converged after `settle_frames` within tolerance; unreachable when `weighted_error`
        has not improved for `stall_window_s`; both sticky until the next target."""
        c = self.config
        if self._sticky is not None:
            return self._sticky
        self._settled_frames = self._settled_frames + 1 if within else 0
        if self._settled_frames >= c.settle_frames:
            self._sticky = StatusCode.CONVERGED
            return self._sticky
        needed = max(c.stall_min_improvement_px, c.stall_min_improvement_frac * self._best_weighted_error)
        if weighted_error < self._best_weighted_error - needed or not math.isfinite(self._best_weighted_error):
            self._best_weighted_error = weighted_error
            self._frames_since_progress = 0
        else:
            self._frames_since_progress += 1
        if self._frames_since_progress * self.dt_s >= c.stall_window_s:
            self._sticky = StatusCode.UNREACHABLE
            return self._sticky
        return StatusCode.SERVOING

    def _step_pbvs(self, v_prev: np.ndarray, error: np.ndarray) -> tuple[Command, ControllerStatus]:
        """Position-based baseline: triangulate the target with the (possibly wrong)
        calibration once, then servo the model's TCP there, ignoring the images."""
        assert self._target_s is not None and self.target is not None
        if self.target.with_angle:
            raise InvalidInputError("pbvs mode servos points only: send targets without angle_deg")
        if math.isnan(self._initial_error_norm_px):
            self._initial_error_norm_px = float(np.linalg.norm(pixel_error_norms(error, False)))
        if self._pbvs_point_w is None:
            self._pbvs_point_w = triangulate(self.robot, self.cameras, self._target_s[:2], self._target_s[2:4])
        self.position_task.set_target(self._pbvs_point_w)
        e_m = float(np.linalg.norm(self.position_task.compute_error(self.robot.configuration)))
        code = self._progress(e_m <= self.config.pbvs_tolerance_m, e_m * 1e3)  # weighted in mm
        if code is not StatusCode.SERVOING:
            return self._brake(v_prev, code, error)
        return self._solve_qp(self.position_task, v_prev, error)

    # ------------------------------------------------------------- the solvers
    def _pinv_velocity(self, task: StereoImageTask) -> np.ndarray:
        """The paper's law (Eq. 8): `v = -(alpha / dt) J^+ e`, no limits."""
        J = task.compute_jacobian(self.robot.configuration)[:, self.robot.controlled_dofs]
        e = task.compute_error(self.robot.configuration)
        return np.asarray(-(task.gain / self.dt_s) * (np.linalg.pinv(J) @ e))

    def _solve_qp(
        self, task: mink.Task, v_prev: np.ndarray, error: np.ndarray, code: StatusCode = StatusCode.SERVOING
    ) -> tuple[Command, ControllerStatus]:
        if self._posture_q is None:  # the posture the null space keeps: where this target started
            self._posture_q = self.robot.configuration.q.copy()
        self.posture_task.set_target(self._posture_q)
        tasks = [task, self.posture_task, self.damping_task]
        hard = list(self.hard_limits)
        constraints = [self.frozen_dofs] if self.frozen_dofs is not None else []
        t0 = time.perf_counter()
        dq = self._solve(tasks, [*hard, self.fov_limit, self.separation_limit], constraints)
        if dq is None:
            code = StatusCode.FOV_RELAXED
            dq = self._solve(tasks, hard, constraints)
        solve_us = (time.perf_counter() - t0) * 1e6
        if dq is None:
            command, status = self._brake(v_prev, StatusCode.QP_FAILED, error)
            return command, dataclasses.replace(status, solve_us=solve_us, solver=self.config.solver)
        v = dq[self.robot.controlled_dofs] / self.dt_s
        active = self._active_limits(v, dq)
        return self._finish(v, v_prev, code, error, solve_us, active)

    def _solve(
        self, tasks: Sequence[mink.Task], limits: Sequence[mink.Limit], constraints: Sequence[mink.Task]
    ) -> np.ndarray | None:
        problem = mink.build_ik(
            self.robot.configuration, tasks, self.dt_s, damping=1e-9, limits=limits, constraints=list(constraints)
        )
        return self.qp.solve(problem)

    def joint_velocity_box(self) -> tuple[np.ndarray, np.ndarray]:
        """Intersection of the velocity, acceleration and position boxes [rad/s]."""
        v_max = self.robot.spec.velocity_limits_rad_s
        lo_a, hi_a = self.acceleration_limit.velocity_bounds(self.dt_s)
        lo_p, hi_p = self.position_limit.velocity_bounds(self.dt_s)
        return np.maximum.reduce([-v_max, lo_a, lo_p]), np.minimum.reduce([v_max, hi_a, hi_p])

    def _active_limits(self, v: np.ndarray, dq: np.ndarray, tol: float = 1e-6) -> tuple[str, ...]:
        names = self.robot.spec.controlled_joints
        active: list[str] = []
        v_max = self.robot.spec.velocity_limits_rad_s
        boxes = [
            ("velocity", (-v_max, v_max)),
            ("acceleration", self.acceleration_limit.velocity_bounds(self.dt_s)),
            ("position", self.position_limit.velocity_bounds(self.dt_s)),
        ]
        for label, (lo, hi) in boxes:
            hit = (v <= lo + tol) | (v >= hi - tol)
            active += [f"{label}:{names[i]}" for i in np.flatnonzero(hit)]
        for limit in (self.fov_limit, self.separation_limit):  # rows as built for this frame's QP
            G, h = limit.last if limit.last is not None else (None, None)
            if G is not None and h is not None and np.any(G @ dq >= h - tol * self.dt_s):
                active.append(limit.name)
        return tuple(active)

    # ---------------------------------------------------------------- commands
    def brake(self) -> Command:
        """A command slowing the last one toward zero at the acceleration limit, without a
        new observation (stale input); the next `step` continues from it."""
        v_prev = self._v_prev if self._v_prev is not None else np.zeros(len(self.robot.controlled_dofs))
        step = self.robot.spec.acceleration_limits_rad_s2 * self.dt_s
        v = np.clip(0.0, v_prev - step, v_prev + step)
        self._v_prev = v
        return Command(self.robot.spec.controlled_joints, v, (v - v_prev) / self.dt_s)

    def _acceleration(self, v: np.ndarray, v_prev: np.ndarray) -> np.ndarray:
        """`(v - v_prev) / dt + k (v_prev - qdot_measured)`, within the acceleration limits
        (k = `velocity_feedback_1_s`; the feedback term only with a measurement)."""
        a = (v - v_prev) / self.dt_s
        k = self.config.velocity_feedback_1_s
        if k > 0.0 and self._qdot_measured is not None:
            a_max = self.robot.spec.acceleration_limits_rad_s2
            a = np.clip(a + k * (v_prev - self._qdot_measured), -a_max, a_max)
        return np.asarray(a)

    def _brake(self, v_prev: np.ndarray, code: StatusCode, error: np.ndarray) -> tuple[Command, ControllerStatus]:
        """Slow down toward zero as fast as the acceleration limit allows."""
        step = self.robot.spec.acceleration_limits_rad_s2 * self.dt_s
        return self._finish(np.clip(0.0, v_prev - step, v_prev + step), v_prev, code, error, 0.0, ())

    def _finish(
        self,
        v: np.ndarray,
        v_prev: np.ndarray,
        code: StatusCode,
        error: np.ndarray,
        solve_us: float,
        active: tuple[str, ...],
    ) -> tuple[Command, ControllerStatus]:
        if self.config.mode == "qp" or code is not StatusCode.SERVOING:
            lo, hi = self.joint_velocity_box()
            v = np.clip(v, lo, np.maximum(lo, hi))
        self._v_prev = v
        command = Command(self.robot.spec.controlled_joints, v, self._acceleration(v, v_prev))
        with_angle = self.target is not None and self.target.with_angle
        norms = pixel_error_norms(error, with_angle) if error.size else np.zeros(0)
        status = ControllerStatus(
            code=code,
            error=error,
            error_norm_px=float(np.linalg.norm(norms)),
            initial_error_norm_px=self._initial_error_norm_px,
            solve_us=solve_us,
            solver=self.config.solver if self.config.mode == "qp" else "pinv",
            active_limits=active,
        )
        return command, status
