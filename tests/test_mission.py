"""`Mission`: the queue and the timing of gripper actions (robot time, passed in)."""

from __future__ import annotations

from qpservo.messages import TargetRequest
from qpservo.service.mission import Mission

SETTLE_S, TIMEOUT_S = 0.3, 3.0


def _target(target_id: str, mode: str = "queue", on_arrival: str | None = None) -> TargetRequest:
    return TargetRequest(target_id, (100.0, 100.0), (90.0, 100.0), None, mode, on_arrival, 2.0)


def test_queue_runs_in_order_and_an_arrival_action_holds_it() -> None:
    m = Mission()
    assert m.submit(_target("a", on_arrival="close")) and not m.submit(_target("b"))
    assert m.arrive(10.0) == "close" and m.active is None and m.target_id == "a"
    assert not m.update_grasp(10.2, True, SETTLE_S, TIMEOUT_S)  # still since 10.2 only
    assert not m.update_grasp(10.4, True, SETTLE_S, TIMEOUT_S)
    assert m.update_grasp(10.51, True, SETTLE_S, TIMEOUT_S)  # 0.31 s still: done, "b" starts
    assert m.active is not None and m.active.id == "b"


def test_moving_fingers_wait_until_the_timeout() -> None:
    m = Mission()
    m.submit(_target("a", on_arrival="close"))
    m.arrive(5.0)
    assert not m.update_grasp(7.9, False, SETTLE_S, TIMEOUT_S)
    assert m.update_grasp(8.0, False, SETTLE_S, TIMEOUT_S)


def test_a_clock_that_jumps_back_restarts_the_action_timing() -> None:
    m = Mission()
    m.submit(_target("a", on_arrival="open"))
    m.arrive(100.0)
    assert not m.update_grasp(100.1, True, SETTLE_S, TIMEOUT_S)  # still since 100.1
    assert not m.update_grasp(0.5, True, SETTLE_S, TIMEOUT_S)  # the sim was reset: t from 0 again
    assert m.update_grasp(0.81, True, SETTLE_S, TIMEOUT_S)  # settled 0.31 s after the reset
    m.submit(_target("b", on_arrival="close"))
    m.arrive(50.0)
    assert not m.update_grasp(0.2, False, SETTLE_S, TIMEOUT_S)  # reset again, fingers moving
    assert not m.update_grasp(3.1, False, SETTLE_S, TIMEOUT_S)
    assert m.update_grasp(3.21, False, SETTLE_S, TIMEOUT_S)  # timed out 3 s after the reset
