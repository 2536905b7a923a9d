"""UI server state: the latest-only `Hub` and the `TargetBook` queue listing."""

from __future__ import annotations

import threading
import time

from qpservo.messages import TargetRequest
from qpservo_clients.ui.hub import Hub
from qpservo_clients.ui.targets import TargetBook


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


def test_a_waiting_reader_wakes_on_a_change() -> None:
    hub = Hub()
    threading.Timer(0.05, lambda: hub.put("status", {"state": "idle"})).start()
    started = time.monotonic()
    _, changes = hub.changes_since(0, timeout_s=5.0)
    assert changes == [("status", {"state": "idle"})]
    assert time.monotonic() - started < 1.0


def target(target_id: str, mode: str = "queue") -> TargetRequest:
    return TargetRequest(target_id, (10.0, 20.0), (12.0, 21.0), None, mode, None, 2.0)


def test_the_queue_listed_is_what_follows_the_active_target() -> None:
    book = TargetBook()
    for request in (target("a", "replace"), target("b"), target("c")):
        book.heard(request)
    listing = book.listing({"target_id": "a", "queue": 2})
    assert listing["active"]["id"] == "a"
    assert [t["id"] for t in listing["queue"]] == ["b", "c"]
    # b became active: one left
    assert [t["id"] for t in book.listing({"target_id": "b", "queue": 1})["queue"]] == ["c"]
    # replace drops the queue
    book.heard(target("d", "replace"))
    assert book.listing({"target_id": "d", "queue": 0}) == {
        "active": book.listing({"target_id": "d", "queue": 0})["active"], "queue": [], "unlisted": 0}
    assert book.find("b") is not None and book.find("zz") is None


def test_targets_sent_before_the_page_started_are_counted_not_invented() -> None:
    book = TargetBook()
    book.heard(target("x"))  # queued behind an active target this page never heard
    listing = book.listing({"target_id": "old", "queue": 3})
    assert listing["active"] is None
    assert [t["id"] for t in listing["queue"]] == ["x"]
    assert listing["unlisted"] == 2
