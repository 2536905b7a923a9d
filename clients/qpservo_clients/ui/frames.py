"""`FrameEncoder`: raw camera images to JPEG for the page, at most `fps` per camera, latest only.

One thread for every browser: it takes the newest raw image of each side from the `Feed`
(older ones were already overwritten there), decodes it with the contract's
`decode_image` (rgb8 or mono8), encodes it once with OpenCV and `put`s it in the `Hub` as
`frame:{side}`, base64 in JSON so it travels in a server-sent event.
"""

from __future__ import annotations

import base64
import threading
import time
from typing import Any

import cv2
import numpy as np

from qpservo.errors import InvalidInputError
from qpservo.messages import decode_image
from qpservo_clients.ui.feed import Feed
from qpservo_clients.ui.hub import Hub


def encode_jpeg(pixels: np.ndarray, quality: int) -> bytes:
    """JPEG bytes of an rgb8 (H, W, 3) or mono8 (H, W) image."""
    bgr = cv2.cvtColor(pixels, cv2.COLOR_RGB2BGR) if pixels.ndim == 3 else pixels
    ok, buffer = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise InvalidInputError(f"OpenCV could not encode a {pixels.shape} image as JPEG")
    return bytes(buffer)


class FrameEncoder:
    """Encodes the newest image of each camera at most `fps` times a second."""

    def __init__(self, feed: Feed, hub: Hub, fps: float = 15.0, quality: int = 80) -> None:
        self.feed, self.hub, self.period_s, self.quality = feed, hub, 1.0 / fps, quality
        self._due_s: dict[str, float] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="ui-frames", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        pending: dict[str, tuple[bytes, bytes, float]] = {}
        while not self._stop.is_set():
            pending.update(self.feed.take_raw(timeout_s=0.0 if pending else 0.2))
            now = time.monotonic()
            for side in list(pending):
                due = self._due_s.get(side, now)
                if now >= due:  # a fixed schedule, so the mean rate is `fps` whatever the camera's jitter
                    self._due_s[side] = max(due + self.period_s, now - self.period_s)
                    self._encode(side, *pending.pop(side))
            if pending:  # wait for the earliest due side, without spinning
                self._stop.wait(max(min(self._due_s[s] for s in pending) - time.monotonic(), 0.0))

    def _encode(self, side: str, payload: bytes, attachment: bytes, arrival_s: float) -> None:
        try:
            image = decode_image(payload, attachment)
            jpeg = encode_jpeg(image.pixels, self.quality)
        except InvalidInputError as exc:
            self.hub.log("rejected", {"stamp": time.time(), "key": f"{self.feed.ns}/camera/{side}/image",
                                   "reason": str(exc), "source": "ui"})
            return
        frame: dict[str, Any] = {
            "side": side, "seq": image.seq, "stamp": image.stamp,
            "width": int(image.pixels.shape[1]), "height": int(image.pixels.shape[0]),
            "encode_ms": round((time.monotonic() - arrival_s) * 1e3, 2),
            "jpeg": base64.b64encode(jpeg).decode("ascii"),
        }
        self.hub.put(f"frame:{side}", frame)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
