"""The image task's gain: fixed, or adaptive in the error (ViSP's `vpAdaptiveGain`).

    alpha(x) = (alpha_0 - alpha_inf) exp(-alpha'_0 x / (alpha_0 - alpha_inf)) + alpha_inf

with `x` the weighted image error `|| W e ||` [px], `alpha_0` the gain at zero error,
`alpha_inf` the gain at large errors and `alpha'_0` the slope of the fall at zero [per px]:
large errors are corrected at the fixed gain (and the feature step limit), the last
pixels faster instead of exponentially slower. `alpha_0 = alpha_inf` is the fixed gain.
"""

from __future__ import annotations

import math

from qpservo.config import ControllerConfig, GainSchedule


def adaptive_gain(x: float, gain_at_zero: float, gain_at_infinity: float, slope_at_zero: float) -> float:
    """`(l0 - linf) exp(-l0' x / (l0 - linf)) + linf`; `linf` when `l0 <= linf`."""
    a = gain_at_zero - gain_at_infinity
    if a <= 0.0:
        return gain_at_infinity
    return a * math.exp(-slope_at_zero * x / a) + gain_at_infinity


def image_gain(config: ControllerConfig, weighted_error_px: float) -> float:
    """The fraction of the image error to correct this period (before the step limits)."""
    if config.gain_schedule is GainSchedule.FIXED:
        return config.alpha
    return adaptive_gain(weighted_error_px, config.alpha_at_zero, config.alpha, config.alpha_slope_per_px)
