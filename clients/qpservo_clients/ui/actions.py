"""`Actions`: what the page's buttons ask for, checked, then sent with `ServoClient`.

Every request is a JSON object POSTed by the page; it is checked here with the same
decoders the service uses (`decode_target` against the published image sizes), so bad
input is refused before it reaches the network, and the service checks it again. Each
method returns the JSON answer for the page or raises `InvalidInputError` with a reason
a person can read.
"""

from __future__ import annotations

import json
import time
import uuid
from typing import Any

from qpservo.camera import SIDES
from qpservo.errors import InvalidInputError
from qpservo.messages import GRIPPER_ACTIONS, decode_json, decode_target
from qpservo_clients.client import ServoClient
from qpservo_clients.ui.feed import Feed

CLEARABLE_STATES = ("servoing", "halted")


class Actions:
    """Target, gripper, stop, resume and clear-queue requests from the page."""

    def __init__(self, feed: Feed, client: ServoClient) -> None:
        self.feed, self.client = feed, client

    def dispatch(self, action: str, body: bytes) -> dict[str, Any]:
        """Run `action` (`target`, `gripper`, `stop`, `resume`, `clear_queue`) on a JSON `body`."""
        message = decode_json(body)
        handlers = {
            "target": self.target, "gripper": self.gripper, "stop": self.stop,
            "resume": self.resume, "clear_queue": self.clear_queue,
        }
        if action not in handlers:
            raise InvalidInputError(f"unknown action {action!r}; expected one of {sorted(handlers)}")
        started = time.monotonic()
        answer = handlers[action](message)
        return {"ok": True, "action": action, "server_ms": round((time.monotonic() - started) * 1e3, 3), **answer}

    def target(self, message: dict[str, Any]) -> dict[str, Any]:
        sizes = self.feed.image_sizes()
        if sizes is None:
            missing = [s for s in SIDES if s not in self.feed.cameras()]
            raise InvalidInputError(
                f"no camera info from the {' and '.join(missing)} camera yet: cannot check the clicks")
        for side in SIDES:
            if message.get(side) is None:
                raise InvalidInputError(f"click the target in the {side} view too")
        message.setdefault("id", uuid.uuid4().hex[:12])
        request = decode_target(json.dumps(message, allow_nan=True).encode(), sizes, default_id=message["id"])
        target_id = self.client.send_target(
            request.left_px, request.right_px, request.angle_deg, request.mode, request.on_arrival,
            request.tolerance_px, request.id,
        )
        return {"id": target_id, "mode": request.mode}

    def gripper(self, message: dict[str, Any]) -> dict[str, Any]:
        action = message.get("action")
        if action not in GRIPPER_ACTIONS:
            raise InvalidInputError(f"gripper action must be one of {list(GRIPPER_ACTIONS)}, got {action!r:.40}")
        self.client.gripper(action)
        return {"gripper": action}

    def stop(self, message: dict[str, Any]) -> dict[str, Any]:
        self.client.stop()
        return {}

    def resume(self, message: dict[str, Any]) -> dict[str, Any]:
        self.client.resume()
        return {}

    def clear_queue(self, message: dict[str, Any]) -> dict[str, Any]:
        """Drop the queue, keep the active target: re-send it as `replace` (the contract has no
        clear verb; `replace` drops the queue)."""
        status = self.feed.status()
        if status is None or not status.queue:
            return {"cleared": 0}
        if status.state not in CLEARABLE_STATES:
            raise InvalidInputError(
                f"the queue can be cleared while servoing or halted, not while {status.state}: try again"
            )
        active = self.feed.queue.find(status.target_id)
        if active is None:
            raise InvalidInputError(f"the service did not list the details of its active target {status.target_id} "
                                    f"on {self.feed.ns}/queue (an older service?): send a new target instead")
        self.client.send_target(active.left_px, active.right_px, active.angle_deg, "replace", active.on_arrival,
                                active.tolerance_px, active.id)
        return {"cleared": status.queue, "id": active.id}

