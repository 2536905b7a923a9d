"""`StereoImageTask`: the stereo image error as a mink task.

The QP minimises `|| W (J dq + alpha e) ||^2` (mink's task form) where `e` is the
stereo image error MEASURED in the images (set each frame with `set_error`) and
`J = ds/dq` comes from the MODEL (calibrated cameras + kinematics). Closing the loop
on measured pixels is what makes stereo IBVS robust to calibration error.

`alpha` is the fraction of the error corrected per control period, lowered when
needed so that no camera's feature moves more than `max_step_px` (and no angle more
than `max_step_rad`) per period: large errors are corrected along a straight image
path at bounded speed instead of saturating joint velocity limits.
"""

from __future__ import annotations

import mink
import numpy as np

from qpservo.errors import InvalidInputError
from qpservo.features import StereoView, features_per_camera, pixel_error_norms
from qpservo.robot import RobotModel


class StereoImageTask(mink.Task):
    """Drive the stacked stereo image error to zero (paper Eq. 8, as a QP objective).

    Attributes:
        with_angle: 6-D point+angle error (paper Eq. 9) instead of the 4-D point error.
        alpha: nominal fraction of the error corrected per control period, in (0, 1].
    """

    def __init__(
        self,
        view: StereoView,
        with_angle: bool,
        alpha: float,
        max_step_px: float,
        max_step_rad: float,
        angle_weight_px_per_rad: float,
        lm_damping: float = 0.0,
    ) -> None:
        per = features_per_camera(with_angle)
        cost = np.ones(per * len(view.cameras))
        if with_angle:
            cost[2::3] = angle_weight_px_per_rad
        super().__init__(cost=cost, gain=alpha, lm_damping=lm_damping)
        self.view = view
        self.with_angle = with_angle
        self.alpha = alpha
        self.max_step_px = max_step_px
        self.max_step_rad = max_step_rad
        self._error: np.ndarray | None = None

    def set_error(self, error: np.ndarray) -> None:
        """Set this frame's measured error `e = s - s*` and the step-limited gain."""
        error = np.asarray(error, dtype=float)
        if error.shape != self.cost.shape or not np.all(np.isfinite(error)):
            raise InvalidInputError(
                f"stereo error must be {self.cost.shape[0]} finite values, got {error.tolist()}"
            )
        gain = self.alpha
        px_norm = float(np.max(pixel_error_norms(error, self.with_angle)))
        if px_norm * gain > self.max_step_px:
            gain = self.max_step_px / px_norm
        if self.with_angle:
            angle_norm = float(np.max(np.abs(error[2::3])))
            if angle_norm * gain > self.max_step_rad:
                gain = self.max_step_rad / angle_norm
        self.gain = gain
        self._error = error

    def compute_error(self, configuration: mink.Configuration) -> np.ndarray:
        """The measured error set for this frame (independent of `configuration`)."""
        if self._error is None:
            raise InvalidInputError("StereoImageTask has no measured error: call set_error first")
        return self._error

    def compute_jacobian(self, configuration: mink.Configuration) -> np.ndarray:
        """`ds/dq` (k, nv) of the model features (the view must be updated at `configuration`)."""
        return self.view.features(self.with_angle)[1]


class TcpPositionTask(mink.Task):
    """The position-based baseline's task: bring the model's TCP to a 3-D point.

    `e = p_tcp(q) - p*` [m] with `J = J_tcp` (world frame, `mj_jac`); the gain is lowered
    so the TCP moves at most `max_step_m` per period, as the image task limits pixels.
    """

    def __init__(self, robot: RobotModel, alpha: float, max_step_m: float, lm_damping: float = 0.0) -> None:
        super().__init__(cost=np.full(3, 1000.0), gain=alpha, lm_damping=lm_damping)  # [1/m] -> mm-scale
        self.robot = robot
        self.alpha = alpha
        self.max_step_m = max_step_m
        self.target_w: np.ndarray | None = None

    def set_target(self, point_w: np.ndarray) -> None:
        self.target_w = np.asarray(point_w, dtype=float)

    def compute_error(self, configuration: mink.Configuration) -> np.ndarray:
        if self.target_w is None:
            raise InvalidInputError("TcpPositionTask has no target point: call set_target first")
        error = self.robot.site_position(self.robot.spec.tcp_site) - self.target_w
        norm = float(np.linalg.norm(error))
        self.gain = min(self.alpha, self.max_step_m / norm) if norm > 0 else self.alpha
        return np.asarray(error)

    def compute_jacobian(self, configuration: mink.Configuration) -> np.ndarray:
        tcp = self.robot.spec.tcp_site
        return self.robot.point_jacobian(tcp, self.robot.site_position(tcp))[0]
