"""`LimitedIK`: the QP the QP-based laws (QP, PBVS) solve each frame.

    min_dq  || W (J dq + gain e) ||^2 + posture + damping         (the law's task first)
    s.t.    velocity, acceleration and braking-position limits,   (the frame's joint boxes)
            field-of-view and fingertip-separation limits,        (the frame's model view)
            dq = 0 on joints the controller does not command,

built with `mink.build_ik` and solved by the configured backend (`qp_backends`). When it
is infeasible it is solved once more without the image limits (FOV_RELAXED); when that
fails too the frame is QP_FAILED and the controller brakes. The posture task keeps the
null space where the target started. Every row is built once per frame from data kept
(the joint boxes the controller also clips to, the image limits' constraints): the
active limits are read from them.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import mink
import numpy as np

from qpservo.config import ControllerConfig
from qpservo.control.laws.law import Frame, LawResult, QPInputs
from qpservo.control.limits import FieldOfViewLimit, FingertipSeparationLimit, box_constraint, joint_box_rows
from qpservo.control.qp_backends import QPSolver
from qpservo.control.shaping import Box
from qpservo.control.status import StatusCode
from qpservo.robot import RobotModel

ACTIVE_TOL = 1e-6
"""A bound within this of the solution counts as active [rad/s]."""


@dataclass(frozen=True)
class BuiltLimit(mink.Limit):
    """A limit's rows as built this frame, handed to `mink.build_ik` as they are."""

    name: str
    constraint: mink.Constraint

    def compute_qp_inequalities(self, configuration: mink.Configuration, dt: float) -> mink.Constraint:
        return self.constraint


def active_limits(
    v: np.ndarray,
    dq: np.ndarray,
    boxes: Mapping[str, Box],
    rows: Sequence[BuiltLimit],
    joint_names: tuple[str, ...],
    dt_s: float,
    tol: float = ACTIVE_TOL,
) -> tuple[str, ...]:
    """`box:joint` for each joint at a bound of a box, and each limit with a row `G dq >= h - tol dt`."""
    active: list[str] = []
    for label, (lo, hi) in boxes.items():
        hit = (v <= lo + tol) | (v >= hi - tol)
        active += [f"{label}:{joint_names[i]}" for i in np.flatnonzero(hit)]
    for limit in rows:
        G, h = limit.constraint
        if G is not None and h is not None and np.any(G @ dq >= h - tol * dt_s):
            active.append(limit.name)
    return tuple(active)


class LimitedIK:
    """One limited QP per frame around a law's task."""

    def __init__(self, robot: RobotModel, config: ControllerConfig) -> None:
        self.robot = robot
        self.config = config
        self.qp = QPSolver(config.solver, config.solver_eps)
        self.posture_task = mink.PostureTask(robot.model, cost=config.posture_cost, gain=config.posture_gain)
        self.damping_task = mink.DampingTask(robot.model, cost=config.damping_cost)
        frozen = sorted(set(range(robot.nv)) - set(robot.controlled_dofs.tolist()))
        self.constraints: tuple[mink.Task, ...] = (mink.DofFreezingTask(robot.model, frozen),) if frozen else ()
        self._box_rows = joint_box_rows(robot)
        self._posture_set = False

    def reset(self) -> None:
        """A new target: the posture task keeps the configuration of its first frame."""
        self._posture_set = False

    def solve(self, task: mink.Task, frame: Frame, code: StatusCode = StatusCode.SERVOING) -> LawResult:
        """The joint velocity of this frame's QP around `task`, its code, time and active limits."""
        c, configuration = self.config, self.robot.configuration
        if not self._posture_set:
            self.posture_task.set_target(configuration.q.copy())
            self._posture_set = True
        t0 = time.perf_counter()
        image_limits = (
            FieldOfViewLimit(frame.view.views, c.fov_margin_px, c.fov_gain),
            FingertipSeparationLimit(frame.view.views, c.min_fingertip_separation_ratio, c.fov_gain),
        )
        dt_s = frame.dt_s
        joint_rows = tuple(BuiltLimit(name, box_constraint(self._box_rows, box, dt_s))
                           for name, box in frame.boxes.items())
        rows = tuple(BuiltLimit(lim.name, lim.compute_qp_inequalities(configuration, dt_s))
                     for lim in image_limits)
        tasks = (task, self.posture_task, self.damping_task)
        dq = self._solve(tasks, (*joint_rows, *rows), dt_s)
        if dq is None:
            code = StatusCode.FOV_RELAXED
            dq = self._solve(tasks, joint_rows, dt_s)
        solve_us = (time.perf_counter() - t0) * 1e6
        inputs = QPInputs(tasks, (*frame.joint_limits, *image_limits), self.constraints)
        if dq is None:
            return LawResult(StatusCode.QP_FAILED, solve_us=solve_us, qp=inputs)
        v = dq[self.robot.controlled_dofs] / dt_s
        names = self.robot.spec.controlled_joints
        active = active_limits(v, dq, frame.boxes, rows, names, dt_s)
        return LawResult(code, v, solve_us, active, inputs)

    def _solve(self, tasks: Sequence[mink.Task], limits: Sequence[mink.Limit], dt_s: float) -> np.ndarray | None:
        problem = mink.build_ik(
            self.robot.configuration, tasks, dt_s, damping=1e-9, limits=limits, constraints=list(self.constraints)
        )
        return self.qp.solve(problem)
