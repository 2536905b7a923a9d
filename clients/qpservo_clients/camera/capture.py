"""`StereoCapture`: two OpenCV `VideoCapture`s (devices or files) read as one stereo pair.

Both cameras are grabbed first and decoded after (`grab` then `retrieve`, OpenCV's way
of keeping several cameras in step: the two exposures are as close in time as the
drivers allow). Sizes are checked against the camera info, and two files must agree on
their frame rate, so a pair is always two views of one instant.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from qpservo.camera import PinholeCamera
from qpservo.errors import InvalidConfigError, InvalidInputError

FPS_TOLERANCE = 0.01
"""Two files whose frame rates differ by more than this fraction are not one stereo pair."""


@dataclass(frozen=True)
class Source:
    """One camera: an OpenCV device index (`"0"`) or a video file path."""

    spec: str

    @property
    def is_device(self) -> bool:
        return self.spec.isdigit()

    def open(self) -> cv2.VideoCapture:
        capture = cv2.VideoCapture(int(self.spec) if self.is_device else self.spec)
        if not capture.isOpened():
            kind = "camera device" if self.is_device else "video file"
            raise InvalidInputError(f"cannot open {kind} {self.spec!r}"
                                    + ("" if self.is_device else " (missing, unreadable or not a video)"))
        return capture


class StereoCapture:
    """Left and right frames, checked against `cameras` (left, right).

    Args:
        sources: left and right `Source`.
        cameras: the cameras' info: each frame must be `width` x `height`.
        loop: rewind files at their end instead of stopping.
    """

    def __init__(self, sources: Sequence[Source], cameras: Sequence[PinholeCamera], loop: bool = False) -> None:
        if len(sources) != 2 or len(cameras) != 2:
            raise InvalidConfigError("a stereo capture needs two sources and two cameras (left, right)")
        self.sources, self.cameras, self.loop = tuple(sources), tuple(cameras), loop
        self._captures = [source.open() for source in self.sources]
        for side, capture, camera, source in zip(("left", "right"), self._captures, cameras, sources, strict=True):
            size = (int(capture.get(cv2.CAP_PROP_FRAME_WIDTH)), int(capture.get(cv2.CAP_PROP_FRAME_HEIGHT)))
            if size != (0, 0) and size != (camera.width, camera.height):
                self.close()
                raise InvalidInputError(_size_mismatch(side, source, size, camera))
        rates = [capture.get(cv2.CAP_PROP_FPS) for capture in self._captures]
        self.fps = rates[0] if rates[0] > 0 else 0.0
        """The sources' frame rate [Hz] (0 when a device does not say)."""
        if not self.sources[0].is_device and not self.sources[1].is_device and \
                abs(rates[0] - rates[1]) > FPS_TOLERANCE * max(rates):
            self.close()
            raise InvalidInputError(f"left and right videos differ in frame rate ({rates[0]:g} vs {rates[1]:g} "
                                    "fps): not one stereo pair")

    def read(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The next pair as BGR images (OpenCV's order), or None at the end of a file."""
        if not all(capture.grab() for capture in self._captures):
            if not self.loop or any(source.is_device for source in self.sources):
                return None
            for capture in self._captures:
                capture.set(cv2.CAP_PROP_POS_FRAMES, 0)
            if not all(capture.grab() for capture in self._captures):
                return None
        frames = [capture.retrieve()[1] for capture in self._captures]
        for side, frame, camera, source in zip(("left", "right"), frames, self.cameras, self.sources, strict=True):
            if frame is None:
                raise InvalidInputError(f"{side} camera {source.spec!r} delivered no image")
            if frame.shape[:2] != (camera.height, camera.width):
                raise InvalidInputError(_size_mismatch(side, source, (frame.shape[1], frame.shape[0]), camera))
        return frames[0], frames[1]

    def close(self) -> None:
        for capture in self._captures:
            capture.release()


def _size_mismatch(side: str, source: Source, size: tuple[int, int], camera: PinholeCamera) -> str:
    return (f"{side} camera {source.spec!r} delivers {size[0]}x{size[1]} images but its camera info says "
            f"{camera.width}x{camera.height}")
