"""The image task's gain (`qpservo.control.gain`): ViSP's adaptive gain, and the fixed one."""

from __future__ import annotations

import math

import pytest

from qpservo.config import ControllerConfig, GainSchedule
from qpservo.control.gain import adaptive_gain, image_gain
from qpservo.errors import InvalidConfigError


def test_the_adaptive_gain_is_visps_exponential() -> None:
    l0, linf, slope = 0.3, 0.12, 0.018
    assert adaptive_gain(0.0, l0, linf, slope) == pytest.approx(l0)
    assert adaptive_gain(1e4, l0, linf, slope) == pytest.approx(linf)
    h = 1e-6
    assert (adaptive_gain(h, l0, linf, slope) - adaptive_gain(0.0, l0, linf, slope)) / h == pytest.approx(-slope,
                                                                                                           rel=1e-4)
    x = 10.0  # (l0 - linf) / slope px: the gain has fallen by 1 / e of its excess
    assert adaptive_gain(x, l0, linf, slope) == pytest.approx(linf + (l0 - linf) / math.e)
    assert adaptive_gain(5.0, 0.12, 0.12, slope) == 0.12  # l0 = linf: constant


def test_the_fixed_schedule_is_alpha_at_every_error() -> None:
    fixed, adaptive = ControllerConfig(), ControllerConfig(gain_schedule="adaptive")
    assert fixed.gain_schedule is GainSchedule.FIXED and adaptive.gain_schedule is GainSchedule.ADAPTIVE
    assert image_gain(fixed, 0.0) == image_gain(fixed, 500.0) == fixed.alpha
    assert image_gain(adaptive, 0.0) == pytest.approx(adaptive.alpha_at_zero)
    assert image_gain(adaptive, 500.0) == pytest.approx(adaptive.alpha)


def test_bad_adaptive_gains_are_refused() -> None:
    with pytest.raises(InvalidConfigError, match=r"gain_schedule must be one of \['fixed', 'adaptive'\]"):
        ControllerConfig(gain_schedule="visp")
    with pytest.raises(InvalidConfigError, match=r"alpha_at_zero must be >= alpha \(0.12\)"):
        ControllerConfig(gain_schedule="adaptive", alpha_at_zero=0.1)
    with pytest.raises(InvalidConfigError, match=r"alpha_slope_per_px must be in \[0.0, inf\]"):
        ControllerConfig(alpha_slope_per_px=-1.0)

