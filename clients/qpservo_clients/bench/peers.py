"""The peers `qpservo bench --only qp` times the controller against, on the same states.

Each peer solves the QP a frame's `QPRecord` was built from, as a user of that library
would write it, with the same tasks and limits:

* `mink-daqp`, `mink-osqp`: `mink.solve_ik` over every DoF of the MuJoCo model, the
  DoFs the controller does not command held by `mink.DofFreezingTask`
  (`qpservo.control.laws.mink_reference`);
* `pink-daqp`: `pink.solve_ik` on a Pinocchio model built from the same MJCF
  (`pinocchio.buildModelFromMJCF`) and reduced to the controlled joints (every other
  joint locked, as a Pink user would: the image features are relative to the cameras, so
  where the others are does not enter), with the image task, Pink's `PostureTask` and
  `DampingTask`, and the rows of the same mink limits as Pink limits.

A peer's step is what it does per frame once its objects exist: update its configuration
to the frame's joint positions and solve. It does not measure features or compute the
image Jacobian (the controller's step does both), which favours the peers.
"""

from __future__ import annotations

import contextlib
import time
import warnings
from collections.abc import Callable

import mink
import numpy as np
import pink
import pinocchio as pin
from qpsolvers.warnings import SparseConversionWarning

from qpservo.config import ControllerConfig
from qpservo.control.laws.law import QPRecord
from qpservo.control.laws.limited_ik import GLOBAL_DAMPING
from qpservo.control.laws.mink_reference import mink_inputs
from qpservo.robot import RobotModel

PEERS = ("mink-daqp", "mink-osqp", "pink-daqp")

Peer = Callable[[QPRecord], tuple[float, np.ndarray | None]]
"""A peer: one frame's record -> (seconds per step, its velocity of the controlled joints or None)."""


def mink_peer(robot: RobotModel, config: ControllerConfig, solver: str) -> Peer:
    """`mink.solve_ik` with `solver` on the record's tasks and limits."""
    configuration = mink.Configuration(robot.model)

    def step(record: QPRecord) -> tuple[float, np.ndarray | None]:
        inputs = mink_inputs(record, robot, config)
        v = None
        t0 = time.perf_counter()
        configuration.update(record.q)
        with contextlib.suppress(mink.NoSolutionFound), warnings.catch_warnings():
            # the peer as a user runs it: qpsolvers converts the dense matrices for OSQP and says so
            warnings.simplefilter("ignore", SparseConversionWarning)
            v = mink.solve_ik(configuration, inputs.tasks, record.dt_s, solver, damping=inputs.damping,
                              limits=inputs.limits, constraints=list(inputs.constraints) or None)
        elapsed = time.perf_counter() - t0
        return elapsed, None if v is None else v[robot.controlled_dofs]

    return step


class _ImageTask(pink.tasks.Task):
    """The record's task (error and Jacobian on the controlled joints) as a Pink task."""

    def __init__(self) -> None:
        super().__init__(cost=None)
        self.error = np.zeros(0)
        self.jacobian = np.zeros((0, 0))

    def set(self, task: mink.Task, columns: np.ndarray) -> None:
        self.cost, self.gain, self.lm_damping = np.asarray(task.cost), task.gain, task.lm_damping
        self.error = np.asarray(task.compute_error(None))  # type: ignore[arg-type]  # built per frame
        self.jacobian = np.asarray(task.compute_jacobian(None))[:, columns]  # type: ignore[arg-type]

    def compute_error(self, configuration: pink.Configuration) -> np.ndarray:
        return self.error

    def compute_jacobian(self, configuration: pink.Configuration) -> np.ndarray:
        return self.jacobian

    def __repr__(self) -> str:
        return "ImageTask"


class _Rows(pink.limits.Limit):
    """Rows `G dq <= h` given for the frame, as a Pink limit."""

    def __init__(self) -> None:
        self.G, self.h = np.zeros((0, 0)), np.zeros(0)

    def compute_qp_inequalities(self, configuration: pink.Configuration, dt: float) -> tuple[np.ndarray, np.ndarray]:
        return self.G, self.h


def pink_peer(robot: RobotModel, config: ControllerConfig, solver: str = "daqp") -> Peer:
    """`pink.solve_ik` with `solver` on a Pinocchio model of the same MJCF, reduced to the
    controlled joints."""
    full = pin.buildModelFromMJCF(str(robot.spec.mjcf_path))
    controlled = robot.spec.controlled_joints
    locked = [j for j in range(1, full.njoints) if full.names[j] not in controlled]
    model = pin.buildReducedModel(full, locked, pin.neutral(full))
    data = model.createData()
    order = [controlled.index(model.names[j]) for j in range(1, model.njoints)]  # Pinocchio's order
    columns = robot.controlled_dofs[order]
    qpos = robot.controlled_qpos[order]
    image = _ImageTask()
    posture = pink.tasks.PostureTask(cost=config.posture_cost, gain=config.posture_gain)
    damping = pink.tasks.DampingTask(cost=config.damping_cost)
    at_record = mink.Configuration(robot.model)

    def step(record: QPRecord) -> tuple[float, np.ndarray | None]:
        image.set(record.task, columns)
        posture.set_target(record.posture_q[qpos])
        at_record.update(record.q)
        limits = []  # the mink limits' rows, on the controlled joints in Pinocchio's order
        for limit in mink_inputs(record, robot, config).limits:
            rows = _Rows()
            G, h = limit.compute_qp_inequalities(at_record, record.dt_s)
            rows.G, rows.h = np.asarray(G)[:, columns], np.asarray(h)
            limits.append(rows)
        q = record.q[qpos]
        v = None
        t0 = time.perf_counter()
        configuration = pink.Configuration(model, data, q, copy_data=False)
        with contextlib.suppress(pink.exceptions.NoSolutionFound):
            v = pink.solve_ik(configuration, [image, posture, damping], record.dt_s, solver,
                              damping=GLOBAL_DAMPING, limits=limits, safety_break=False)
        elapsed = time.perf_counter() - t0
        if v is None:
            return elapsed, None
        out = np.empty(len(order))
        out[order] = v
        return elapsed, out

    return step


def make_peer(name: str, robot: RobotModel, config: ControllerConfig) -> Peer:
    """The peer called `name` (one of `PEERS`)."""
    library, solver = name.split("-")
    return (mink_peer if library == "mink" else pink_peer)(robot, config, solver)
