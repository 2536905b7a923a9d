"""`ProgressTracker`: has the servo reached its target, or stopped getting closer?

Each frame the control law reports whether its error is within tolerance and the scalar
error it is reducing (the weighted image error [px], or the TCP error [mm] for PBVS):

* CONVERGED after `settle_frames` consecutive frames within tolerance;
* UNREACHABLE when no frame for `stall_window_s` (the frames' periods summed) has improved on the best error so far
  by `max(min_improvement, min_improvement_frac * best)`;
* both sticky until `reset` (the next target); SERVOING otherwise.
"""

from __future__ import annotations

import math

from qpservo.config import ControllerConfig
from qpservo.control.status import StatusCode

STALL_TIME_TOL_S = 1e-9
"""Summed periods within this of the stall window count as the window [s] (rounding)."""


class ProgressTracker:
    """Settle and stall detection for one target at a time (`reset` for the next)."""

    def __init__(
        self,
        settle_frames: int,
        stall_window_s: float,
        min_improvement: float,
        min_improvement_frac: float,
        dt_s: float,
    ) -> None:
        self.settle_frames = settle_frames
        self.stall_window_s = stall_window_s
        self.min_improvement = min_improvement
        self.min_improvement_frac = min_improvement_frac
        self.dt_s = dt_s
        self.reset()

    @classmethod
    def from_config(cls, config: ControllerConfig) -> ProgressTracker:
        return cls(
            config.settle_frames,
            config.stall_window_s,
            config.stall_min_improvement_px,
            config.stall_min_improvement_frac,
            config.control_period_s,
        )

    def reset(self) -> None:
        """Start over (a new target)."""
        self._settled_frames = 0
        self._best_error = math.inf
        self._since_progress_s = 0.0
        self._sticky: StatusCode | None = None

    def update(self, within: bool, error: float, dt_s: float | None = None) -> StatusCode:
        """This frame's code: SERVOING, or CONVERGED / UNREACHABLE (then until `reset`);
        `dt_s` is the frame's period [s] (default the nominal `dt_s`)."""
        if self._sticky is not None:
            return self._sticky
        self._settled_frames = self._settled_frames + 1 if within else 0
        if self._settled_frames >= self.settle_frames:
            self._sticky = StatusCode.CONVERGED
            return self._sticky
        needed = max(self.min_improvement, self.min_improvement_frac * self._best_error)
        if error < self._best_error - needed or not math.isfinite(self._best_error):
            self._best_error = error
            self._since_progress_s = 0.0
        else:
            self._since_progress_s += self.dt_s if dt_s is None else dt_s
        if self._since_progress_s >= self.stall_window_s - STALL_TIME_TOL_S:
            self._sticky = StatusCode.UNREACHABLE
            return self._sticky
        return StatusCode.SERVOING
