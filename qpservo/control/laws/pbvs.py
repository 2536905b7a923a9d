"""`PBVSLaw`: the position-based baseline.

At a target's first frame the target pixels are triangulated with the (possibly wrong)
calibration into a world point `p*`; from then on the model's TCP is servoed there,
ignoring the images: `e = p_tcp(q) - p*` [m] in the limited QP (`LimitedIK`), reached
within `pbvs_tolerance_m`, progress counted in millimetres. Points only.
"""

from __future__ import annotations

import numpy as np

from qpservo.camera import PinholeCamera
from qpservo.config import ControllerConfig
from qpservo.control.laws.law import Frame, LawResult
from qpservo.control.laws.limited_ik import LimitedIK
from qpservo.control.progress import ProgressTracker
from qpservo.control.status import StatusCode
from qpservo.control.tasks import TcpPositionTask, step_limited_gain
from qpservo.control.triangulation import triangulate
from qpservo.errors import InvalidInputError
from qpservo.robot import RobotModel


class PBVSLaw:
    """Triangulate once per target, then servo the model's TCP to the point."""

    def __init__(
        self, robot: RobotModel, cameras: tuple[PinholeCamera, PinholeCamera], config: ControllerConfig
    ) -> None:
        self.robot = robot
        self.cameras = cameras
        self.config = config
        self.ik = LimitedIK(robot, config)
        self.progress = ProgressTracker.from_config(config)
        self.solver = config.solver
        self.point_w: np.ndarray | None = None
        """The triangulated target [m, world] (None until the target's first frame)."""

    def reset(self) -> None:
        self.ik.reset()
        self.progress.reset()
        self.point_w = None

    def command(self, frame: Frame) -> LawResult:
        c = self.config
        if frame.with_angle or frame.angle_dropped:
            raise InvalidInputError("pbvs mode servos points only: send targets without angle_deg")
        if self.point_w is None:
            self.point_w = triangulate(self.robot, self.cameras, frame.target_s[:2], frame.target_s[2:4])
        error_m = float(np.linalg.norm(self.robot.site_position(self.robot.spec.tcp_site) - self.point_w))
        code = self.progress.update(error_m <= c.pbvs_tolerance_m, error_m * 1e3, frame.dt_s)  # progress in mm
        if code is not StatusCode.SERVOING:
            return LawResult(code)
        gain = step_limited_gain(c.alpha, (error_m, c.max_tcp_speed_m_s * frame.dt_s))
        return self.ik.solve(TcpPositionTask(self.robot, self.point_w, gain, c.lm_damping), frame)
