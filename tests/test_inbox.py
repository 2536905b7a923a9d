"""The service's inbox under a flood: bounded work per tick, nothing older dropped."""

from __future__ import annotations

from qpservo.service.events import Control
from qpservo.service.inbox import CONTROLS_KEPT, CONTROLS_PER_TAKE, INBOX_FULL, Inbox


def test_a_flood_is_taken_a_batch_at_a_time_and_the_excess_refused_not_the_oldest() -> None:
    inbox = Inbox()
    assert inbox.put_control(Control("stop", b"{}"))
    kept = [inbox.put_control(Control("target", f'{{"id": "{k}"}}'.encode())) for k in range(CONTROLS_KEPT + 10)]
    assert kept.count(False) == 11  # the stop and 4095 targets wait; the last 11 are refused
    inputs, rejections = inbox.take(0.0, 0.0, 0.2)
    assert len(inputs.controls) == CONTROLS_PER_TAKE
    assert inputs.controls[0].key == "stop"  # the oldest is first, not dropped
    assert rejections == [("target", INBOX_FULL)] * 11 and INBOX_FULL.startswith("queue_full")
    assert inbox.wake.is_set()  # the rest on the next tick
    taken = len(inputs.controls)
    while True:
        inputs, _ = inbox.take(0.0, 0.0, 0.2)
        if not inputs.controls:
            break
        taken += len(inputs.controls)
    assert taken == CONTROLS_KEPT
