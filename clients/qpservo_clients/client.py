"""`ServoClient`: the Python API of a `qpservo serve` on the network (INTERFACE.md).

    with ServoClient(name="panda", connect=["tcp/127.0.0.1:7447"]) as client:
        target_id = client.send_target((412, 288), (396, 291), on_arrival="close")
        status = client.wait_until(lambda s: s.state == "converged", timeout_s=30)

Statuses are `ServiceStatus` objects (decoded and validated as they arrive; one that does
not decode is logged and counted in `rejected_statuses`, never handed out). Subscriptions
keep only the latest status (and the last errors); callbacks never block.
"""

from __future__ import annotations

import json
import logging
import threading
import time
import uuid
from collections import deque
from collections.abc import Callable
from pathlib import Path
from typing import Any

import zenoh

from qpservo.errors import InvalidInputError, QPServoError
from qpservo.messages import (
    GRIPPER_ACTIONS,
    TARGET_MODES,
    QueueReply,
    ServiceStatus,
    TargetReply,
    TargetRequest,
    encode_gripper,
    encode_target,
    encode_trigger,
)
from qpservo.security.credentials import Identity
from qpservo.transport import JSON, namespace, open_client

ERRORS_KEPT = 10000
LOG = logging.getLogger(__name__)
TARGET_REPLY_TIMEOUT_S = 2.0
"""How long `send_target` waits for the service's answer (INTERFACE v2) [s]."""


class ServoTimeoutError(QPServoError, TimeoutError):
    """The service did not answer in time (the message says what was waited for)."""


class TargetRefusedError(QPServoError):
    """The service refused a target; the message carries its reason."""


class ServoClient:
    """Send targets and direct commands to one robot's service and follow its status."""

    def __init__(
        self,
        name: str = "panda",
        connect: list[str] | None = None,
        zenoh_config: Path | None = None,
        session: zenoh.Session | None = None,
        identity: Identity | None = None,
    ) -> None:
        """Use `session`, or open one to `connect` (as `identity`'s role under `--secure`)."""
        self.ns = namespace(name)
        self._own_session = session is None
        self.session = session or open_client(connect, zenoh_config, identity)
        self._role_hint = f"; or role {identity.role} may not do this under --secure" if identity is not None else ""
        self._lock = threading.Condition()
        self._status: ServiceStatus | None = None
        self._errors: deque[dict[str, Any]] = deque(maxlen=ERRORS_KEPT)
        self._rejected_statuses: deque[str] = deque(maxlen=ERRORS_KEPT)
        self._listeners: list[Callable[[ServiceStatus], None]] = []
        self._subscribers = [
            self.session.declare_subscriber(f"{self.ns}/status", self._on_status),
            self.session.declare_subscriber(f"{self.ns}/errors", self._on_error),
        ]

    # ------------------------------------------------------------------ commands
    def send_target(
        self,
        left_px: tuple[float, float],
        right_px: tuple[float, float],
        angle_deg: float | None = None,
        mode: str = "replace",
        on_arrival: str | None = None,
        tolerance_px: float = 2.0,
        target_id: str | None = None,
        acknowledged: bool = True,
        timeout_s: float = TARGET_REPLY_TIMEOUT_S,
    ) -> str:
        """Send a target (`mode` replace or queue); returns its id.

        Acknowledged (the default): sent as a query on `{ns}/target`, and back only once the
        service has accepted it (raises `TargetRefusedError` with the service's reason, or
        `ServoTimeoutError` when no service answers within `timeout_s`). Otherwise put and
        forgotten (the contract's put form)."""
        if mode not in TARGET_MODES:
            raise InvalidInputError(f"mode must be one of {TARGET_MODES}, got {mode!r}")
        request = TargetRequest(
            target_id or uuid.uuid4().hex[:12],
            (float(left_px[0]), float(left_px[1])),
            (float(right_px[0]), float(right_px[1])),
            angle_deg, mode, on_arrival, float(tolerance_px),
        )
        if not acknowledged:
            self.session.put(f"{self.ns}/target", encode_target(request), encoding=JSON)
            return request.id
        for reply in self.session.get(f"{self.ns}/target", payload=encode_target(request), timeout=timeout_s):
            if reply.ok is None:
                continue
            answer = TargetReply.decode(reply.ok.payload.to_bytes())
            if not answer.accepted:
                raise TargetRefusedError(f"target {request.id} refused by the service: {answer.reason}")
            return request.id
        raise ServoTimeoutError(f"no service answered {self.ns}/target within {timeout_s} s "
                                f"(is `qpservo serve` running with this --name, on this router?{self._role_hint})")

    def gripper(self, action: str) -> None:
        """Open or close the gripper now (`{ns}/gripper`)."""
        if action not in GRIPPER_ACTIONS:
            raise InvalidInputError(f"gripper action must be one of {GRIPPER_ACTIONS}, got {action!r}")
        self.session.put(f"{self.ns}/gripper", encode_gripper(time.time(), action), encoding=JSON)

    def stop(self) -> None:
        self.session.put(f"{self.ns}/stop", encode_trigger(time.time()), encoding=JSON)

    def resume(self) -> None:
        self.session.put(f"{self.ns}/resume", encode_trigger(time.time()), encoding=JSON)

    def queue(self, timeout_s: float = 2.0) -> QueueReply:
        """The service's active target and its queue (the `{ns}/queue` queryable)."""
        for reply in self.session.get(f"{self.ns}/queue", timeout=timeout_s):
            if reply.ok is not None:
                return QueueReply.decode(reply.ok.payload.to_bytes())
        raise ServoTimeoutError(f"no service answered {self.ns}/queue within {timeout_s} s")

    def config(self, timeout_s: float = 2.0) -> dict[str, Any]:
        """The service's active configuration (the `{ns}/config` queryable)."""
        for reply in self.session.get(f"{self.ns}/config", timeout=timeout_s):
            if reply.ok is not None:
                return dict(json.loads(reply.ok.payload.to_bytes()))
        raise ServoTimeoutError(f"no service answered {self.ns}/config within {timeout_s} s")

    # ------------------------------------------------------------------- status
    def _on_status(self, sample: zenoh.Sample) -> None:
        try:
            status = ServiceStatus.decode(sample.payload.to_bytes())
        except InvalidInputError as exc:
            LOG.warning("ignored a status on %s/status that does not decode: %s", self.ns, exc)
            with self._lock:
                self._rejected_statuses.append(str(exc))
            return
        with self._lock:
            self._status = status
            listeners = list(self._listeners)
            self._lock.notify_all()
        for listener in listeners:
            listener(status)

    def _on_error(self, sample: zenoh.Sample) -> None:
        try:
            error = json.loads(sample.payload.to_bytes())
        except ValueError:
            return
        with self._lock:
            self._errors.append(error)
            self._lock.notify_all()

    def subscribe(self, listener: Callable[[ServiceStatus], None]) -> None:
        """Call `listener(status)` on every status (from Zenoh's thread: keep it short)."""
        with self._lock:
            self._listeners.append(listener)

    @property
    def status(self) -> ServiceStatus | None:
        with self._lock:
            return self._status

    def in_state(self, *states: str) -> bool:
        """Whether the latest status's `state` is one of `states` (False before any status)."""
        with self._lock:
            return self._status is not None and self._status.state in states

    def rejected_statuses(self) -> list[str]:
        """Why each status that did not decode was ignored (oldest first)."""
        with self._lock:
            return list(self._rejected_statuses)

    def errors(self) -> list[dict[str, Any]]:
        with self._lock:
            return list(self._errors)

    def wait_until(self, predicate: Callable[[ServiceStatus], bool], timeout_s: float) -> ServiceStatus:
        """Block until a status satisfies `predicate`; raise `ServoTimeoutError` after `timeout_s`."""
        deadline = time.monotonic() + timeout_s
        with self._lock:
            while True:
                if self._status is not None and predicate(self._status):
                    return self._status
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise ServoTimeoutError(f"condition not met within {timeout_s} s; last status: {self._status}")
                self._lock.wait(remaining)

    def wait_for_errors(self, count: int, timeout_s: float) -> list[dict[str, Any]]:
        """Block until at least `count` error messages arrived in total."""
        deadline = time.monotonic() + timeout_s
        with self._lock:
            while len(self._errors) < count:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise ServoTimeoutError(f"{len(self._errors)} of {count} error messages within {timeout_s} s")
                self._lock.wait(remaining)
            return list(self._errors)

    # ------------------------------------------------------------------ closing
    def close(self) -> None:
        for subscriber in self._subscribers:
            subscriber.undeclare()
        self._subscribers = []
        if self._own_session:
            self.session.close()

    def __enter__(self) -> ServoClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
