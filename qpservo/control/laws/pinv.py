"""`PinvLaw`: the paper's law (Eq. 8), the baseline without image limits, as damped least squares.

    v = -(gain / dt) J^# e,    J^# = (W J)^T ((W J)(W J)^T + lambda^2 I)^-1 W

on the controlled joints: `J` the model's feature Jacobian, `e` the measured stereo error,
`gain` the image task's step-limited gain, `W` the image task's weights (1 per px,
`angle_weight_px_per_rad` per angle, so every row is in px) and `lambda` =
`pinv_damping_px_per_rad`. Along a singular direction of `W J` with value `sigma` [px per
rad] the response is `sigma / (sigma^2 + lambda^2)` instead of the pseudo-inverse's
`1 / sigma`: the same within `(lambda / sigma)^2` where the features are controllable
(`sigma` 12-300 on the Panda), bounded by `1 / (2 lambda)` where they are not. The
stacked stereo Jacobian always has such a direction: vertical disparity, which no
motion changes with near-rectified cameras (`sigma` ~0.01-0.1 at the Panda start),
where the undamped `J^+` asks ~100 rad/s per px. Damped least squares (Wampler 1986;
Nakamura and Hanafusa 1986) rather than a truncated SVD: the response stays continuous
as a singular value crosses the threshold.

No joint limits enter the law. The controller clips its command to the joint velocity
box (velocity, acceleration and braking-position) like every other law's: a command the
robot can execute, and the comparison with the QP is one of methods, not of limits.
"""

from __future__ import annotations

import numpy as np

from qpservo.config import ControllerConfig
from qpservo.control.laws.image_servo import ImageServo
from qpservo.control.laws.law import Frame, LawResult
from qpservo.robot import RobotModel


def damped_least_squares(J: np.ndarray, e: np.ndarray, damping: float) -> np.ndarray:
    """`J^T (J J^T + damping^2 I)^-1 e`: the damped least-squares solution of `J x = e`."""
    return np.asarray(J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(len(e)), e))


class PinvLaw:
    """`v = -(gain / dt) J^# e` with damped least squares `J^#`."""

    solver = "pinv"

    def __init__(self, robot: RobotModel, config: ControllerConfig) -> None:
        self.dofs = robot.controlled_dofs
        self.damping = config.pinv_damping_px_per_rad
        self.image = ImageServo(config)

    def reset(self) -> None:
        self.image.reset()

    def command(self, frame: Frame) -> LawResult:
        code, task = self.image.task(frame)
        if task is None:
            return LawResult(code)
        W = np.asarray(task.cost)
        J = W[:, None] * task.jacobian[:, self.dofs]
        v = -(task.gain / frame.dt_s) * damped_least_squares(J, W * task.error, self.damping)
        return LawResult(code, v)
