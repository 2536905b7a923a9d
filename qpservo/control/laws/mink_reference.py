"""The limited QP as mink states it: the reference model of `LimitedIK`'s compiled QP.

From a frame's `QPRecord`, the tasks (the law's task, `mink.PostureTask`,
`mink.DampingTask`), the limits (`mink.VelocityLimit`, `AccelerationLimit`,
`PositionLimit`, and unless relaxed `FieldOfViewLimit`, `FingertipSeparationLimit`) and
the constraints (`mink.DofFreezingTask` on every DoF the controller does not command)
that `mink.solve_ik(configuration, *inputs, dt)` solves over every DoF. The tests and
`qpservo bench` hold the compiled QP's solution to this one's.
"""

from __future__ import annotations

from dataclasses import dataclass

import mink
import numpy as np

from qpservo.config import ControllerConfig
from qpservo.control.laws.law import QPRecord
from qpservo.control.laws.limited_ik import GLOBAL_DAMPING
from qpservo.control.limits import AccelerationLimit, FieldOfViewLimit, FingertipSeparationLimit, PositionLimit
from qpservo.robot import RobotModel


@dataclass(frozen=True)
class QPInputs:
    """The tasks, limits and equality constraints of one frame's QP, and mink's `damping`."""

    tasks: tuple[mink.Task, ...]
    limits: tuple[mink.Limit, ...]
    constraints: tuple[mink.Task, ...]
    damping: float = GLOBAL_DAMPING


def mink_inputs(record: QPRecord, robot: RobotModel, config: ControllerConfig) -> QPInputs:
    """The mink tasks, limits and constraints of the QP `record` was built from."""
    posture = mink.PostureTask(robot.model, cost=config.posture_cost, gain=config.posture_gain)
    posture.set_target(record.posture_q)
    damping = mink.DampingTask(robot.model, cost=config.damping_cost)
    spec = robot.spec
    limits: list[mink.Limit] = [
        mink.VelocityLimit(robot.model, dict(zip(spec.controlled_joints, spec.velocity_limits_rad_s, strict=True))),
        AccelerationLimit(robot, record.v_prev),
        PositionLimit(robot, config.position_margin_rad),
    ]
    if record.image_rows:
        limits += [
            FieldOfViewLimit(record.view, record.fingertips_px, config.fov_margin_px, config.fov_gain),
            FingertipSeparationLimit(record.view, record.fingertips_px, config.min_fingertip_separation_ratio,
                                     config.fov_gain),
        ]
    frozen = sorted(set(range(robot.nv)) - set(robot.controlled_dofs.tolist()))
    constraints = (mink.DofFreezingTask(robot.model, frozen),) if frozen else ()
    return QPInputs((record.task, posture, damping), tuple(limits), constraints)


def configuration_at(robot: RobotModel, record: QPRecord) -> mink.Configuration:
    """A mink configuration of `robot`'s model at the record's `q`."""
    configuration = mink.Configuration(robot.model)
    configuration.update(np.asarray(record.q))
    return configuration
