"""`ServiceQueue`: the targets the service is on and has queued, as the service says.

The status names them: `target_id`, then `queue_ids` in the order they will run. Their
details (pixels, angle, on_arrival) come from the service's `{ns}/queue` queryable, asked
whenever those ids change; its reply is `{"active": TARGET|null, "queue": [TARGET, ...]}`,
each TARGET as `qpservo.messages.encode_target` writes it. A service that does not answer
(an older one, without the queryable) leaves the details out: the page lists the ids.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import zenoh

from qpservo.errors import InvalidInputError
from qpservo.messages import MAX_IMAGE_SIDE_PX, QueueReply, ServiceStatus, TargetRequest, target_to_message
from qpservo_clients.ui.hub import Hub

QUEUE_QUERY_TIMEOUT_S = 1.0
ImageSizes = list[tuple[int, int]]
Ids = tuple[str | None, tuple[str, ...]]
"""What a status names: `target_id`, then `queue_ids` in order."""


def describe(request: TargetRequest) -> dict[str, Any]:
    """The page's JSON view of a target: its wire form, `angle_deg` always present (null: none)."""
    return {**target_to_message(request), "angle_deg": request.angle_deg}


def page_listing(status: ServiceStatus | None, known: dict[str, TargetRequest]) -> dict[str, Any]:
    """`{"active": target|None, "queue": [target, ...]}`: every target `status` names, in its
    order, described from `known` when it is there, else as `{"id": ...}` alone."""
    def view(target_id: str) -> dict[str, Any]:
        return describe(known[target_id]) if target_id in known else {"id": target_id}

    if status is None:
        return {"active": None, "queue": []}
    return {"active": view(status.target_id) if status.target_id is not None else None,
            "queue": [view(i) for i in status.queue_ids]}


def _ids(status: ServiceStatus) -> Ids:
    return status.target_id, status.queue_ids


class ServiceQueue:
    """Puts each status into `hub` (`status`) with the listing of the targets it names (`targets`).

    A status naming the targets already listed goes to the page at once. When its ids
    change, a thread of its own asks `{ns}/queue` (up to `QUEUE_QUERY_TIMEOUT_S`), puts the
    new listing, then the status: the page never shows a status whose targets it cannot list
    yet. A service that left the question unanswered is not waited for again: its statuses go
    straight through with their ids listed alone (and it is asked again at the next change).
    """

    def __init__(self, session: zenoh.Session, ns: str, hub: Hub,
                 image_sizes: Callable[[], ImageSizes | None]) -> None:
        self.session, self.ns, self.hub, self._image_sizes = session, ns, hub, image_sizes
        self._lock = threading.Lock()
        self._status: ServiceStatus | None = None
        self._listed: Ids | None = None
        self._known: dict[str, TargetRequest] = {}
        self._answers = True
        self._wake = threading.Event()
        self._closing = False
        self._thread = threading.Thread(target=self._run, name="ui-queue", daemon=True)
        self._thread.start()

    def on_status(self, status: ServiceStatus) -> None:
        """A new status (from Zenoh's thread: never waits)."""
        with self._lock:
            self._status = status
            if _ids(status) != self._listed:
                self._wake.set()
                if self._answers:
                    return  # held until the thread has listed its targets
                self._put_listing(status)
            self._put_status(status)

    def find(self, target_id: str | None) -> TargetRequest | None:
        """The details of a target the service listed in its last `{ns}/queue` reply."""
        with self._lock:
            return self._known.get(target_id) if target_id is not None else None

    def _run(self) -> None:
        while True:
            self._wake.wait()
            self._wake.clear()
            with self._lock:
                if self._closing:
                    return
                asked = self._status
                assert asked is not None
            known = self._ask()
            with self._lock:
                self._answers, self._known = known is not None, known or {}
                latest = self._status
                assert latest is not None
                if _ids(latest) == _ids(asked):  # else its ids changed again: ask again (woken)
                    self._put_listing(latest)
                    self._put_status(latest)

    def _put_listing(self, status: ServiceStatus) -> None:
        self._listed = _ids(status)
        listing = page_listing(status, self._known)
        if listing != self.hub.get("targets"):
            self.hub.put("targets", listing)

    def _put_status(self, status: ServiceStatus) -> None:
        self.hub.put("status", {**status.to_dict(), "received_s": time.time()})

    def _ask(self) -> dict[str, TargetRequest] | None:
        """The targets of the service's answer on `{ns}/queue`; None without a valid answer."""
        sizes = self._image_sizes() or [(MAX_IMAGE_SIDE_PX, MAX_IMAGE_SIDE_PX)] * 2
        key = f"{self.ns}/queue"
        try:
            for reply in self.session.get(key, timeout=QUEUE_QUERY_TIMEOUT_S):
                if reply.ok is not None:
                    return QueueReply.decode(reply.ok.payload.to_bytes(), sizes).by_id()
        except InvalidInputError as exc:
            self.hub.log("rejected", {"stamp": time.time(), "key": key, "reason": str(exc), "source": "ui"})
        except zenoh.ZError:  # the session is closing
            pass
        return None

    def close(self) -> None:
        with self._lock:
            self._closing = True
        self._wake.set()
