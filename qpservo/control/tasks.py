"""`StereoImageTask` and `TcpPositionTask`: one frame's servo objective as a mink task.

Both are built each frame from what that frame measured and computed, and change no
state afterwards: `compute_error` and `compute_jacobian` return what they were given.

The QP minimises `|| W (J dq + gain e) ||^2` (mink's task form). For the image task `e`
is the stereo image error MEASURED in the images and `J = ds/dq` comes from the MODEL
(calibrated cameras + kinematics); closing the loop on measured pixels is what makes
stereo IBVS robust to calibration error.

The gain is `alpha`, the fraction of the error corrected per control period, lowered
(`step_limited_gain`) so that no camera's feature moves more than `max_step_px` (and no
angle more than `max_step_rad`, no TCP more than `max_step_m`) per period: large errors
are corrected along a straight path at bounded speed instead of saturating joint
velocity limits.
"""

from __future__ import annotations

import functools

import mink
import numpy as np

from qpservo.control.features import features_per_camera, pixel_error_norms
from qpservo.errors import InvalidInputError
from qpservo.robot import RobotModel


def step_limited_gain(alpha: float, *norm_and_max_step: tuple[float, float]) -> float:
    """The largest gain `<= alpha` with `gain * norm <= max_step` for every (norm, max_step)."""
    gain = alpha
    for norm, max_step in norm_and_max_step:
        if norm * gain > max_step:
            gain = max_step / norm
    return gain


@functools.lru_cache(maxsize=16)
def image_task_cost(with_angle: bool, angle_weight_px_per_rad: float, cameras: int = 2) -> np.ndarray:
    """The image task's weights `W`: 1 per pixel, `angle_weight_px_per_rad` per angle (read-only,
    made once per layout)."""
    cost = np.ones(features_per_camera(with_angle) * cameras)
    if with_angle:
        cost[2::3] = angle_weight_px_per_rad
    cost.setflags(write=False)
    return cost


class StereoImageTask(mink.Task):
    """Drive this frame's measured stereo image error to zero (paper Eq. 8, as a QP objective).

    Attributes:
        error: measured `e = s - s*` (k,) [px, rad]: 4-D points or 6-D points + angles (Eq. 9).
        jacobian: the model's `ds/dq` (k, nv) at this frame's configuration.
        with_angle: whether `error` has the angle rows.
    """

    def __init__(
        self,
        error: np.ndarray,
        jacobian: np.ndarray,
        with_angle: bool,
        *,
        alpha: float,
        max_step_px: float,
        max_step_rad: float,
        angle_weight_px_per_rad: float,
        lm_damping: float = 0.0,
    ) -> None:
        error = np.asarray(error, dtype=float)
        cost = image_task_cost(with_angle, angle_weight_px_per_rad, len(error) // features_per_camera(with_angle))
        if error.shape != cost.shape or not np.isfinite(error).all() or jacobian.shape[0] != len(error):
            raise InvalidInputError(
                f"stereo error must be {cost.shape[0]} finite values with one Jacobian row each, "
                f"got {error.tolist()} and a Jacobian of shape {jacobian.shape}"
            )
        px_norm = float(pixel_error_norms(error, with_angle).max())
        limits = [(px_norm, max_step_px)]
        if with_angle:
            limits.append((float(np.abs(error[2::3]).max()), max_step_rad))
        super().__init__(cost=cost, gain=step_limited_gain(alpha, *limits), lm_damping=lm_damping)
        self.error = error
        self.jacobian = jacobian
        self.with_angle = with_angle

    def compute_error(self, configuration: mink.Configuration) -> np.ndarray:
        """The measured error this task was built with (independent of `configuration`)."""
        return self.error

    def compute_jacobian(self, configuration: mink.Configuration) -> np.ndarray:
        """The model's `ds/dq` (k, nv) this task was built with."""
        return self.jacobian


class TcpPositionTask(mink.Task):
    """The position-based baseline's task: bring the model's TCP to a 3-D point.

    `e = p_tcp(q) - p*` [m] with `J = J_tcp` (world frame, `mj_jac`), weighted 1000 per
    metre (errors on a millimetre scale); `gain` is fixed when built (the PBVS law uses
    `step_limited_gain(alpha, (|e|, max_step_m))` so the TCP moves at most `max_step_m`
    per period, as the image task limits pixels).
    """

    def __init__(self, robot: RobotModel, target_w: np.ndarray, gain: float, lm_damping: float = 0.0) -> None:
        super().__init__(cost=np.full(3, 1000.0), gain=gain, lm_damping=lm_damping)
        self.robot = robot
        self.target_w = np.asarray(target_w, dtype=float)
        if self.target_w.shape != (3,) or not np.all(np.isfinite(self.target_w)):
            raise InvalidInputError(f"TCP target must be a finite 3-D point [m], got {target_w!r}")

    def compute_error(self, configuration: mink.Configuration) -> np.ndarray:
        return np.asarray(self.robot.site_position(self.robot.spec.tcp_site) - self.target_w)

    def compute_jacobian(self, configuration: mink.Configuration) -> np.ndarray:
        tcp = self.robot.spec.tcp_site
        return self.robot.point_jacobian(tcp, self.robot.site_position(tcp))[0]
