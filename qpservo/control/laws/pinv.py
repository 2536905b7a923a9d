"""`PinvLaw`: the paper's law (Eq. 8), the unconstrained baseline.

    v = -(gain / dt) J^+ e

on the controlled joints, `J^+` the pseudo-inverse of the model's feature Jacobian and
`e` the measured stereo error, `gain` the image task's step-limited gain. No limits: the
controller clips its command only when it is not servoing (braking, tracking).
"""

from __future__ import annotations

import numpy as np

from qpservo.config import ControllerConfig
from qpservo.control.laws.image_servo import ImageServo
from qpservo.control.laws.law import Frame, LawResult
from qpservo.robot import RobotModel


class PinvLaw:
    """`v = -(gain / dt) J^+ e`."""

    solver = "pinv"
    bounded = False

    def __init__(self, robot: RobotModel, config: ControllerConfig) -> None:
        self.dofs = robot.controlled_dofs
        self.dt_s = config.control_period_s
        self.image = ImageServo(config)

    def reset(self) -> None:
        self.image.reset()

    def command(self, frame: Frame) -> LawResult:
        code, task = self.image.task(frame)
        if task is None:
            return LawResult(code)
        J = task.jacobian[:, self.dofs]
        return LawResult(code, np.asarray(-(task.gain / self.dt_s) * (np.linalg.pinv(J) @ task.error)))
