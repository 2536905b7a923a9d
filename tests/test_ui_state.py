"""UI server state: the latest-only `Hub` and the page's queue listing (status ids + `{ns}/queue`)."""

from __future__ import annotations

import threading
import time

import pytest

from qpservo.errors import InvalidInputError
from qpservo.messages import QueueReply, ServiceStatus, TargetRequest
from qpservo_clients.ui.hub import Hub
from qpservo_clients.ui.targets import describe, page_listing


def test_a_slow_reader_gets_only_the_newest_frame_but_every_event() -> None:
    hub = Hub()
    seen, _ = hub.changes_since(0, timeout_s=0.0)
    for k in range(100):
        hub.put("frame:left", {"seq": k})
    hub.log("rejected", {"reason": "a"})
    hub.put("status", {"state": "servoing"})
    hub.log("rejected", {"reason": "b"})
    version, changes = hub.changes_since(seen, timeout_s=0.0)
    assert changes == [("frame:left", {"seq": 99}), ("status", {"state": "servoing"}),
                       ("rejected", {"reason": "a"}), ("rejected", {"reason": "b"})]
    assert hub.changes_since(version, timeout_s=0.0) == (version, [])
    # items come in the order of their last change (a listing put before its status comes first)
    hub.put("targets", {"queue": []})
    hub.put("status", {"state": "idle"})
    assert [name for name, _ in hub.changes_since(version, timeout_s=0.0)[1]] == ["targets", "status"]


def test_a_waiting_reader_wakes_on_a_change() -> None:
    hub = Hub()
    threading.Timer(0.05, lambda: hub.put("status", {"state": "idle"})).start()
    started = time.monotonic()
    _, changes = hub.changes_since(0, timeout_s=5.0)
    assert changes == [("status", {"state": "idle"})]
    assert time.monotonic() - started < 1.0


def target(target_id: str, angle_deg: float | None = None) -> TargetRequest:
    return TargetRequest(target_id, (10.0, 20.0), (12.0, 21.0), angle_deg, "queue", "close", 2.0)


def reply(active: TargetRequest | None, *queue: TargetRequest) -> bytes:
    """A `{ns}/queue` reply as the service writes it (each target by `encode_target`)."""
    return QueueReply(active, queue).encode()


SIZES = [(320, 240), (320, 240)]


def test_the_listing_is_the_status_ids_in_order_with_the_services_details() -> None:
    known = QueueReply.decode(reply(target("a"), target("b", 45.0), target("c")), SIZES).by_id()
    assert known["b"] == target("b", 45.0)
    status = ServiceStatus(stamp=1.0, state="servoing", target_id="a", queue_ids=("c", "b"))
    listing = page_listing(status, known)
    assert listing["active"] == describe(target("a"))
    assert [t["id"] for t in listing["queue"]] == ["c", "b"]  # the status's order, not the reply's
    assert listing["queue"][1]["angle_deg"] == 45.0 and listing["queue"][1]["left"] == [10.0, 20.0]


def test_without_details_the_ids_are_listed_alone() -> None:
    status = ServiceStatus(stamp=1.0, state="halted", reason="stopped", target_id="x", queue_ids=("y",))
    assert page_listing(status, {}) == {"active": {"id": "x"}, "queue": [{"id": "y"}]}
    assert page_listing(ServiceStatus(stamp=1.0, state="idle"), {}) == {"active": None, "queue": []}
    assert page_listing(None, {}) == {"active": None, "queue": []}


@pytest.mark.parametrize("payload,reason", [
    (b"[]", "expected a JSON object"),
    (b'{"active": null}', "queue reply must be"),
    (b'{"active": 3, "queue": []}', "queue reply must be"),
    (b'{"active": null, "queue": [{"left": [1, 2], "right": [1, 2]}]}', "with an id"),
    (b'{"active": null, "queue": [{"id": "a", "left": [400, 2], "right": [1, 2]}]}', "outside the 320x240 image"),
])
def test_a_bad_queue_reply_is_refused_with_a_reason(payload: bytes, reason: str) -> None:
    with pytest.raises(InvalidInputError, match=reason):
        QueueReply.decode(payload, SIZES)
