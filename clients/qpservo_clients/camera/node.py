"""`CameraNode`: a `StereoCapture` published as the service expects a stereo camera.

Frame `seq` (0, 1, ...) goes out on `{ns}/camera/{left,right}/image` with the wall-clock
time of its grab as `stamp` (a real camera's clock), converted from OpenCV's BGR to the
wire's `rgb8` (or to `mono8`); the camera info goes out at 1 Hz and on request. Files
are paced at `rate_hz`; devices deliver at their own rate.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Mapping

import cv2
import numpy as np
import zenoh

from qpservo.camera import SIDES, PinholeCamera
from qpservo.camera_publishing import CameraInfoPublisher, StereoImagePublisher
from qpservo_clients.camera.capture import StereoCapture

CONVERSIONS = {"rgb8": (cv2.COLOR_BGR2RGB, 3), "mono8": (cv2.COLOR_BGR2GRAY, 1)}


class CameraNode:
    """Publishes `capture`'s pairs under namespace `ns` as `encoding` (`rgb8` or `mono8`)."""

    def __init__(self, session: zenoh.Session, ns: str, capture: StereoCapture,
                 cameras: Mapping[str, PinholeCamera], encoding: str = "rgb8") -> None:
        self.capture = capture
        self._code, channels = CONVERSIONS[encoding]
        self._images_out = StereoImagePublisher(session, ns)
        self._info = CameraInfoPublisher(session, ns, cameras)
        shapes = [(cameras[s].height, cameras[s].width) + ((channels,) if channels > 1 else ()) for s in SIDES]
        self._payloads = [bytearray(math.prod(shape)) for shape in shapes]
        self._images = [np.frombuffer(p, np.uint8).reshape(shape) for p, shape in zip(self._payloads, shapes,
                                                                                        strict=True)]

    def run(self, stop: threading.Event, rate_hz: float | None = None, max_frames: int | None = None) -> int:
        """Publish pairs until `stop`, the end of the files or `max_frames`; how many went out.

        `rate_hz` paces the pairs (None: as fast as the sources deliver)."""
        seq, start_mono_s = 0, time.monotonic()
        while not stop.is_set() and (max_frames is None or seq < max_frames):
            self._info.tick(time.monotonic())
            pair = self.capture.read()
            if pair is None:
                break
            stamp_s = time.time()
            for bgr, image in zip(pair, self._images, strict=True):
                cv2.cvtColor(bgr, self._code, dst=image)
            self._images_out.put(seq, stamp_s, self._images, self._payloads)
            seq += 1
            if rate_hz is not None:
                stop.wait(max(0.0, start_mono_s + seq / rate_hz - time.monotonic()))
        return seq

    def close(self) -> None:
        self._images_out.close()
        self._info.close()
