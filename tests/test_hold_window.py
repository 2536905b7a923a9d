"""Which frames a target's hold covers: the true error over the hold is measured on them."""

from __future__ import annotations

from qpservo.messages import ServiceStatus
from qpservo_clients.truth_frames import hold_window

ERROR = (1.0, 0.5, 0.8, -0.2)


def _status(t: float, state: str, target: str | None) -> ServiceStatus:
    return ServiceStatus(stamp=t, state=state, target_id=target, error=ERROR if target else (), frame_stamp=t)


def test_the_last_target_is_held_for_hold_s() -> None:
    statuses = [_status(0.9, "servoing", "a"), *(_status(1.0 + k / 30, "converged", "a") for k in range(60))]
    assert hold_window(statuses, "a", 1.0) == (1.0, 2.0)


def test_a_target_with_the_next_queued_is_held_only_on_its_arrival_frame() -> None:
    # the next target's first status comes two frames after the arm set off toward it
    statuses = [_status(0.9, "servoing", "a"), _status(1.0, "converged", "a"), _status(1.0 + 2 / 30, "servoing", "b")]
    assert hold_window(statuses, "a", 1.0) == (1.0, 1.0)


def test_a_grasp_holds_until_the_hand_has_closed() -> None:
    statuses = [_status(1.0, "converged", "a"), *(_status(1.0 + k / 30, "grasping", "a") for k in range(1, 22)),
                _status(1.8, "servoing", "b")]
    t0, t1 = hold_window(statuses, "a", 1.0) or (0.0, 0.0)
    assert (t0, round(t1, 6)) == (1.0, round(1.0 + 21 / 30, 6))


def test_an_unreached_target_has_no_hold() -> None:
    assert hold_window([_status(1.0, "servoing", "a"), _status(1.1, "halted", "a")], "a", 1.0) is None
