"""`TargetBook`: which targets the service is on and has queued, from the public keys only.

The service reports only `target_id` and the queue length on `{ns}/status`; the targets
themselves are the `{ns}/target` messages, which any client may send and this page
overhears. The book mirrors the service's rule (INTERFACE.md section 3): `replace` drops
the queue, `queue` appends; the queue listed is the last `status.queue` targets heard after
the active one. A target sent before the page started is counted but cannot be listed.
"""

from __future__ import annotations

import threading
from collections import deque
from typing import Any

from qpservo.messages import TargetRequest

MAX_TARGETS_KEPT = 500


def describe(request: TargetRequest) -> dict[str, Any]:
    """The page's JSON view of a target."""
    return {
        "id": request.id,
        "left": list(request.left_px),
        "right": list(request.right_px),
        "angle_deg": request.angle_deg,
        "mode": request.mode,
        "on_arrival": request.on_arrival,
        "tolerance_px": request.tolerance_px,
    }


class TargetBook:
    """Targets heard since the last `replace`, matched against the service's status."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._since_replace: deque[TargetRequest] = deque(maxlen=MAX_TARGETS_KEPT)
        self._by_id: dict[str, TargetRequest] = {}

    def heard(self, request: TargetRequest) -> None:
        """A valid `{ns}/target` message went by."""
        with self._lock:
            if request.mode == "replace":
                self._since_replace.clear()
            self._since_replace.append(request)
            self._by_id[request.id] = request
            while len(self._by_id) > MAX_TARGETS_KEPT:
                del self._by_id[next(iter(self._by_id))]

    def find(self, target_id: str | None) -> TargetRequest | None:
        with self._lock:
            return self._by_id.get(target_id) if target_id is not None else None

    def listing(self, status: dict[str, Any] | None) -> dict[str, Any]:
        """`{"active": target|None, "queue": [target...], "unlisted": n}` for a status."""
        active_id = status.get("target_id") if status else None
        queued = int(status.get("queue") or 0) if status else 0
        with self._lock:
            heard = list(self._since_replace)
            active = self._by_id.get(active_id) if isinstance(active_id, str) else None
        ids = [r.id for r in heard]
        after = heard[ids.index(active_id) + 1:] if active_id in ids else heard
        queue = after[-queued:] if queued > 0 else []
        return {
            "active": describe(active) if active is not None else None,
            "queue": [describe(r) for r in queue],
            "unlisted": max(queued - len(queue), 0),
        }
