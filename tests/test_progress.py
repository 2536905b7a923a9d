"""`ProgressTracker`: settle, stall, sticky until reset."""

from __future__ import annotations

import pytest

from qpservo.config import ControllerConfig
from qpservo.control.progress import ProgressTracker
from qpservo.control.status import StatusCode

DT_S = 0.1


def tracker(settle_frames: int = 3, stall_window_s: float = 0.5) -> ProgressTracker:
    """Stall after 5 frames (0.5 s at 10 Hz) without an improvement of max(1, 10 % of best)."""
    return ProgressTracker(settle_frames, stall_window_s, min_improvement=1.0, min_improvement_frac=0.1, dt_s=DT_S)


def run(progress: ProgressTracker, frames: list[tuple[bool, float]]) -> list[StatusCode]:
    return [progress.update(within, error) for within, error in frames]


def test_converges_after_settle_frames_in_a_row_within_tolerance() -> None:
    codes = run(tracker(), [(True, 1.0), (True, 0.9), (False, 0.8), (True, 0.5), (True, 0.4), (True, 0.3)])
    assert codes == [StatusCode.SERVOING] * 5 + [StatusCode.CONVERGED], "one frame outside restarts the count"


def test_unreachable_after_the_stall_window_without_enough_improvement() -> None:
    progress = tracker()
    # 100 -> 95 is less than 10 % of 100: no progress; 85 is
    codes = run(progress, [(False, 100.0), (False, 95.0), (False, 85.0)])
    assert codes == [StatusCode.SERVOING] * 3
    codes = run(progress, [(False, 80.0)] * 4)  # 80 is 5.9 % better than 85: not enough
    assert codes == [StatusCode.SERVOING] * 4
    assert progress.update(False, 80.0) is StatusCode.UNREACHABLE  # 5 frames * 0.1 s = the window


def test_the_absolute_improvement_floor_counts_for_small_errors() -> None:
    progress = tracker()
    codes = run(progress, [(False, 3.0), (False, 2.5), (False, 2.2), (False, 2.1), (False, 2.05)])
    assert codes == [StatusCode.SERVOING] * 5  # 10 % of 3.0 but less than 1.0 better, for 4 frames
    assert progress.update(False, 2.01) is StatusCode.UNREACHABLE
    progress.reset()
    # 1.9 is 1.1 better than 3.0 and 0.8 is 1.1 better than 1.9: each restarts the window
    codes = run(progress, [(False, 3.0), (False, 1.9), (False, 0.8), (False, 0.8), (False, 0.8), (False, 0.8)])
    assert codes == [StatusCode.SERVOING] * 6


@pytest.mark.parametrize("code", [StatusCode.CONVERGED, StatusCode.UNREACHABLE])
def test_codes_are_sticky_until_reset(code: StatusCode) -> None:
    progress = tracker(settle_frames=1, stall_window_s=0.15)
    if code is StatusCode.CONVERGED:
        assert progress.update(True, 0.1) is code
    else:
        assert run(progress, [(False, 5.0)] * 3) == [StatusCode.SERVOING, StatusCode.SERVOING, code]
    # whatever comes next, until the next target
    assert run(progress, [(True, 0.0), (False, 1e6), (False, 0.0)]) == [code] * 3
    progress.reset()
    assert progress.update(False, 5.0) is StatusCode.SERVOING


def test_from_config_uses_the_controller_settings() -> None:
    config = ControllerConfig(settle_frames=2, stall_window_s=0.1, control_period_s=0.05)
    progress = ProgressTracker.from_config(config)
    assert run(progress, [(False, 10.0), (False, 10.0), (False, 10.0)])[-1] is StatusCode.UNREACHABLE
    progress.reset()
    assert run(progress, [(True, 1.0), (True, 1.0)]) == [StatusCode.SERVOING, StatusCode.CONVERGED]
