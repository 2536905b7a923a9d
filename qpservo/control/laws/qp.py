"""`QPLaw`: stereo IBVS as a limited QP (the default law).

    min_dq  || W (J dq + gain e) ||^2 + posture + damping  s.t. every limit   (`LimitedIK`)

with `e` the measured stereo error and `J` the model's feature Jacobian (`ImageServo`);
the command `v = dq / dt` is clipped to the joint velocity box by the controller.
"""

from __future__ import annotations

from qpservo.config import ControllerConfig
from qpservo.control.laws.image_servo import ImageServo
from qpservo.control.laws.law import Frame, LawResult
from qpservo.control.laws.limited_ik import LimitedIK
from qpservo.robot import RobotModel


class QPLaw:
    """The image task in the limited QP."""

    def __init__(self, robot: RobotModel, config: ControllerConfig) -> None:
        self.image = ImageServo(config)
        self.ik = LimitedIK(robot, config)
        self.solver = config.solver

    def reset(self) -> None:
        self.image.reset()
        self.ik.reset()

    def command(self, frame: Frame) -> LawResult:
        code, task = self.image.task(frame)
        if task is None:
            return LawResult(code)
        return self.ik.solve(task, frame, code)
