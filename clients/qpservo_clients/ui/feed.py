"""`Feed`: the UI server's Zenoh side. Subscribes to one robot's public keys and fills a `Hub`.

Keys (INTERFACE.md): `{ns}/camera/{side}/image` (kept raw, latest only, for the
`FrameEncoder`), `{ns}/camera/{side}/info` (also queried until both arrive), `{ns}/status`
(a `ServiceStatus`, handed to `ServiceQueue`, which forwards it to the page as its wire
dictionary with the listing of the targets it names) and `{ns}/errors`. Callbacks only
decode small JSON and swap references: the heavy work is on the encoder's and the queue's
threads.
"""

from __future__ import annotations

import json
import threading
import time
from typing import Any

import numpy as np
import zenoh

from qpservo.camera import SIDES, PinholeCamera
from qpservo.errors import InvalidCameraError, InvalidInputError
from qpservo.messages import ServiceStatus, decode_camera_info
from qpservo_clients.ui.epipolar import fundamental_matrix
from qpservo_clients.ui.hub import Hub
from qpservo_clients.ui.targets import ImageSizes, ServiceQueue

INFO_QUERY_PERIOD_S = 1.0


class Feed:
    """Zenoh subscriptions of one namespace, published into `hub` for the page."""

    def __init__(self, session: zenoh.Session, ns: str, hub: Hub) -> None:
        self.session, self.ns, self.hub = session, ns, hub
        self.queue = ServiceQueue(session, ns, hub, self.image_sizes)
        self._lock = threading.Lock()
        self._raw: dict[str, tuple[zenoh.ZBytes, bytes, float]] = {}
        self._raw_event = threading.Event()
        self._cameras: dict[str, PinholeCamera] = {}
        self._status: ServiceStatus | None = None
        self._stop = threading.Event()
        subscriptions = {
            **{f"{ns}/camera/{s}/image": self._on_image(s) for s in SIDES},
            **{f"{ns}/camera/{s}/info": self._on_info(s) for s in SIDES},
            f"{ns}/status": self._on_status,
            f"{ns}/errors": self._on_error,
        }
        self._subscribers = [session.declare_subscriber(k, cb) for k, cb in subscriptions.items()]
        self._info_thread = threading.Thread(target=self._query_infos, name="ui-info", daemon=True)
        self._info_thread.start()

    # ------------------------------------------------------------------ images
    def _on_image(self, side: str) -> Any:
        def callback(sample: zenoh.Sample) -> None:
            attachment = sample.attachment.to_bytes() if sample.attachment is not None else b""
            with self._lock:
                self._raw[side] = (sample.payload, attachment, time.monotonic())
            self._raw_event.set()

        return callback

    def take_raw(self, timeout_s: float) -> dict[str, tuple[bytes, bytes, float]]:
        """The raw images that arrived since the last call (latest per side), waiting up to `timeout_s`."""
        self._raw_event.wait(timeout_s)
        with self._lock:
            raw, self._raw = self._raw, {}
            self._raw_event.clear()
        return {side: (payload.to_bytes(), att, t) for side, (payload, att, t) in raw.items()}

    # ------------------------------------------------------------------ camera info
    def _on_info(self, side: str) -> Any:
        def callback(sample: zenoh.Sample) -> None:
            self._take_info(side, sample.payload.to_bytes())

        return callback

    def _take_info(self, side: str, payload: bytes) -> None:
        try:
            camera = decode_camera_info(payload)
        except InvalidInputError as exc:
            self.hub.log("rejected", {"stamp": time.time(), "key": f"{self.ns}/camera/{side}/info",
                                   "reason": str(exc), "source": "ui"})
            return
        with self._lock:
            old = self._cameras.get(side)
            if old is not None and old.to_info() == camera.to_info():
                return
            self._cameras[side] = camera
            cameras = dict(self._cameras)
        self.hub.put("cameras", cameras_message(cameras))

    def _query_infos(self) -> None:
        while not self._stop.is_set():
            for side in SIDES:
                if side in self.cameras():
                    continue
                try:
                    replies = self.session.get(f"{self.ns}/camera/{side}/info", timeout=INFO_QUERY_PERIOD_S)
                    for reply in replies:
                        if reply.ok is not None:
                            self._take_info(side, reply.ok.payload.to_bytes())
                except Exception:  # session closing
                    return
            if len(self.cameras()) == len(SIDES):
                return
            self._stop.wait(INFO_QUERY_PERIOD_S)

    def cameras(self) -> dict[str, PinholeCamera]:
        with self._lock:
            return dict(self._cameras)

    def image_sizes(self) -> ImageSizes | None:
        """(width, height) of the left and right images, once both camera infos are known."""
        cameras = self.cameras()
        if not all(s in cameras for s in SIDES):
            return None
        return [(cameras[s].width, cameras[s].height) for s in SIDES]

    # ------------------------------------------------------------------ status, errors
    def _on_status(self, sample: zenoh.Sample) -> None:
        try:
            status = ServiceStatus.decode(sample.payload.to_bytes())
        except InvalidInputError as exc:
            self.hub.log("rejected", {"stamp": time.time(), "key": f"{self.ns}/status",
                                   "reason": f"status ignored: {exc}", "source": "ui"})
            return
        with self._lock:
            self._status = status
        self.queue.on_status(status)  # to the page, with the listing of its targets

    def status(self) -> ServiceStatus | None:
        with self._lock:
            return self._status

    def _on_error(self, sample: zenoh.Sample) -> None:
        try:
            error = json.loads(sample.payload.to_bytes())
        except ValueError:
            return
        if isinstance(error, dict):
            self.hub.log("rejected", {**error, "source": "service"})

    def close(self) -> None:
        self._stop.set()
        self.queue.close()
        for subscriber in self._subscribers:
            subscriber.undeclare()
        self._subscribers = []


def cameras_message(cameras: dict[str, PinholeCamera]) -> dict[str, Any]:
    """Camera sizes and intrinsics for the page, with the fundamental matrix when both are known.

    `F` maps a left pixel to its right epipolar line (`F^T` the other way); `F_reason` says
    why it is missing.
    """
    message: dict[str, Any] = {
        side: {"width": c.width, "height": c.height, "K": c.K.tolist(), "parent_frame": c.parent_frame}
        for side, c in cameras.items()
    }
    message["F"], message["F_reason"] = None, "waiting for both cameras' info"
    if all(s in cameras for s in SIDES):
        try:
            message["F"] = np.asarray(fundamental_matrix(cameras["left"], cameras["right"])).tolist()
            message["F_reason"] = None
        except InvalidCameraError as exc:
            message["F_reason"] = str(exc)
    return message
