"""`LimitedIK`: the QP the QP-based laws (QP, PBVS) solve each frame, compiled.

The QP is mink's (`mink_reference` states it with mink and the tests hold the two equal):

    min_dq  || W (J dq + gain e) ||^2 + posture + damping         (the law's task first)
    s.t.    velocity, acceleration and braking-position limits,   (the frame's joint box)
            field-of-view and fingertip-separation limits,        (the frame's image rows)

with `dq = v dt`. Compiled, its variables are the controlled joints' steps only (the
other DoFs are not variables rather than equality rows), its bounds the ONE box the
controller clips to, `lo dt <= dq <= hi dt`, and in `BoxQP` form

    H = (W J)^T (W J) + (mu + c_p^2 + c_d^2 + eps) I,   mu = lm_damping |W gain e|^2
    g = (W J)^T (W gain e) + gain_p c_p^2 (q - q_posture)

(`c_p`, `gain_p` the posture task's cost and gain, `c_d` the damping task's cost, `eps`
mink's global damping; the constant part of the diagonal is computed once). The image
rows are kept only where they can become active within the box: a row `G_i dq <= h_i`
whose largest value over the box, `sum_j max(G_ij lo_j, G_ij hi_j) dt`, stays below
`h_i - ACTIVE_TOL dt` can neither bind nor be reported, and dropping it changes nothing.

When the QP is infeasible it is solved once more without the image rows (FOV_RELAXED);
when that fails too, or the joint box is empty (a joint that can no longer stop in range:
the controller brakes it and reports `limit_conflict`), the frame is QP_FAILED and the
controller brakes. The posture task keeps the null space where the target started.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping
from dataclasses import dataclass

import mink
import numpy as np

from qpservo.config import ControllerConfig
from qpservo.control.box_qp import BoxQP
from qpservo.control.features import ModelView
from qpservo.control.laws.law import Frame, LawResult, QPRecord
from qpservo.control.limits import image_rows
from qpservo.control.qp_backends import QPSolver
from qpservo.control.shaping import Box
from qpservo.control.status import StatusCode
from qpservo.robot import RobotModel

ACTIVE_TOL = 1e-6
"""A bound within this of the solution counts as active [rad/s]."""
GLOBAL_DAMPING = 1e-9
"""mink's `damping` argument: on the whole diagonal."""

IMAGE_LIMITS = ("fov", "separation")


@dataclass(frozen=True)
class ImageRows:
    """The image limits' rows `G dq <= h` on the controlled joints' `dq`, each row's limit name."""

    names: np.ndarray
    G: np.ndarray
    h: np.ndarray


def active_limits(
    v: np.ndarray,
    dq: np.ndarray,
    boxes: Mapping[str, Box],
    rows: ImageRows,
    joint_names: tuple[str, ...],
    dt_s: float,
    tol: float = ACTIVE_TOL,
) -> tuple[str, ...]:
    """`box:joint` for each joint at a bound of a box, and each limit with a row `G dq >= h - tol dt`."""
    active: list[str] = []
    lo, hi = np.array([box[0] for box in boxes.values()]), np.array([box[1] for box in boxes.values()])
    hit = (v <= lo + tol) | (v >= hi - tol)  # (boxes, joints)
    if hit.any():
        labels = list(boxes)
        active += [f"{labels[b]}:{joint_names[j]}" for b, j in zip(*np.nonzero(hit), strict=True)]
    if len(rows.h):
        touching = set(rows.names[rows.G @ dq >= rows.h - tol * dt_s])
        active += [name for name in IMAGE_LIMITS if name in touching]
    return tuple(active)


def reachable_rows(G: np.ndarray, h: np.ndarray, lb: np.ndarray, ub: np.ndarray, slack: float) -> np.ndarray:
    """Which rows `G_i x <= h_i` some `x` in `[lb, ub]` brings within `slack` of their bound."""
    return np.asarray(np.maximum(G * lb, G * ub).sum(axis=1) >= h - slack)


class LimitedIK:
    """One limited QP per frame around a law's task, on the controlled joints."""

    def __init__(self, robot: RobotModel, config: ControllerConfig) -> None:
        self.robot = robot
        self.config = config
        self.qp = QPSolver(config.solver, config.solver_eps)
        self.dofs = robot.controlled_dofs
        self.qpos = robot.controlled_qpos
        self._diagonal = config.posture_cost**2 + config.damping_cost**2 + GLOBAL_DAMPING
        self._posture_weight = config.posture_gain * config.posture_cost**2
        self._posture_q: np.ndarray | None = None
        self._row_names: dict[int, np.ndarray] = {}

    def reset(self) -> None:
        """A new target: the posture task keeps the configuration of its first frame."""
        self._posture_q = None

    def solve(self, task: mink.Task, frame: Frame, code: StatusCode = StatusCode.SERVOING) -> LawResult:
        """The joint velocity of this frame's QP around `task`, its code, time and active limits."""
        t0 = time.perf_counter()
        q = self.robot.configuration.q  # a copy
        if self._posture_q is None:
            self._posture_q = q.copy()
        view = frame.view.model
        assert view is not None, "the controller updates the view before the law runs"
        record = QPRecord(task, q, self._posture_q, frame.v_prev, frame.dt_s, view, frame.fingertips_px,
                          image_rows=True)
        lo, hi = frame.box
        if (hi < lo).any():  # a joint box is empty: no step keeps every limit
            return LawResult(StatusCode.QP_FAILED, build_us=(time.perf_counter() - t0) * 1e6, qp=record)
        qp, rows = self._compile(task, frame, view, q, self._posture_q)
        t1 = time.perf_counter()
        dq = self.qp.solve(qp)
        if dq is None and len(qp.h):
            code = StatusCode.FOV_RELAXED
            record = dataclasses.replace(record, image_rows=False)
            dq = self.qp.solve(qp.without_rows())
        t2 = time.perf_counter()
        build_us, solve_us = (t1 - t0) * 1e6, (t2 - t1) * 1e6
        if dq is None:
            return LawResult(StatusCode.QP_FAILED, solve_us=solve_us, build_us=build_us, qp=record)
        v = dq / frame.dt_s
        active = active_limits(v, dq, frame.boxes, rows, self.robot.spec.controlled_joints, frame.dt_s)
        return LawResult(code, v, solve_us, build_us, active, record)

    def _compile(
        self, task: mink.Task, frame: Frame, view: ModelView, q: np.ndarray, posture_q: np.ndarray
    ) -> tuple[BoxQP, ImageRows]:
        """This frame's `BoxQP` (module docstring) and its image rows by limit."""
        c, conf, dt = self.config, self.robot.configuration, frame.dt_s
        WJ = task.cost[:, None] * task.compute_jacobian(conf)[:, self.dofs]
        r = task.cost * (task.gain * task.compute_error(conf))
        H = WJ.T @ WJ
        H.flat[:: len(self.dofs) + 1] += self._diagonal + task.lm_damping * float(r @ r)
        g = r @ WJ + self._posture_weight * (q[self.qpos] - posture_q[self.qpos])
        lb, ub = frame.box[0] * dt, frame.box[1] * dt
        G, h = image_rows(view, frame.fingertips_px, c.fov_margin_px, c.min_fingertip_separation_ratio, c.fov_gain,
                          self.dofs)
        names = self._row_names.get(len(h))
        if names is None:
            cameras = len(h) // 9
            names = self._row_names[len(h)] = np.array(["fov"] * (8 * cameras) + ["separation"] * cameras)
        keep = reachable_rows(G, h, lb, ub, ACTIVE_TOL * dt)
        G, h = G[keep], h[keep]
        return BoxQP(H, g, lb, ub, G, h), ImageRows(names[keep], G, h)
