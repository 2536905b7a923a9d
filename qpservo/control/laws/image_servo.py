"""`ImageServo`: what the image-based laws (QP, pinv) share.

Progress is measured in the images: within tolerance when every camera's point error is
at most `tolerance_px` (and every angle error at most `tolerance_angle_deg`), and the
error reduced is `|| W e ||` with the image task's weights `W`, which also sets the
adaptive gain (`qpservo.control.gain`). While servoing (or
tracking after convergence, `after_convergence = "track"`) the frame's image task is
built from the measured error and the model's Jacobian, computed once. A frame whose
angle the controller dropped (`Frame.angle_dropped`: the finger line points nearly at a
camera, measured or in the model) servoes the points alone and is never within tolerance.
"""

from __future__ import annotations

import math

import numpy as np

from qpservo.config import AfterConvergence, ControllerConfig
from qpservo.control.features import pixel_error_norms
from qpservo.control.gain import image_gain
from qpservo.control.laws.law import Frame
from qpservo.control.progress import ProgressTracker
from qpservo.control.status import StatusCode
from qpservo.control.tasks import StereoImageTask, image_task_cost


class ImageServo:
    """Image-space progress of one target and each frame's `StereoImageTask`."""

    def __init__(self, config: ControllerConfig) -> None:
        self.config = config
        self.progress = ProgressTracker.from_config(config)
        self._cost = {w: image_task_cost(w, config.angle_weight_px_per_rad) for w in (False, True)}

    def reset(self) -> None:
        self.progress.reset()

    def task(self, frame: Frame) -> tuple[StatusCode, StereoImageTask | None]:
        """This frame's code, and the image task to servo (None: brake)."""
        c = self.config
        error, with_angle = frame.error, frame.with_angle
        within = bool((pixel_error_norms(error, with_angle) <= frame.tolerance_px).all()) and not frame.angle_dropped
        if with_angle:
            within &= bool((np.abs(error[2::3]) <= math.radians(c.tolerance_angle_deg)).all())
        weighted_error = self._cost[with_angle] * error
        weighted = math.sqrt(weighted_error @ weighted_error)
        code = self.progress.update(within, weighted, frame.dt_s)
        tracking = code is StatusCode.CONVERGED and c.after_convergence is AfterConvergence.TRACK
        if code is not StatusCode.SERVOING and not tracking:
            return code, None
        J = frame.view.jacobian(with_angle)
        dt = frame.dt_s
        return code, StereoImageTask(
            error,
            J,
            with_angle,
            alpha=image_gain(c, weighted),
            max_step_px=c.max_feature_speed_px_s * dt,
            max_step_rad=c.max_angle_speed_rad_s * dt,
            angle_weight_px_per_rad=c.angle_weight_px_per_rad,
            lm_damping=c.lm_damping,
        )
