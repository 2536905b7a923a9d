"""Gripper tracking across frames: search near the last fingertips, else the whole image.

The window is the last fingertips' bounding box grown by `track_margin_px + 3 r`
(`DetectorParams`), searched at full resolution; the full search runs at half
resolution and refines each candidate at full resolution.
"""

from __future__ import annotations

import numpy as np

from qpservo.perception.gripper import DetectorParams, GripperDetection, detect_gripper


class GripperTracker:
    """Stateful gripper detector for one camera.

    Attributes:
        last: the last found detection (None before the first or after `reset`).
        frames_lost: consecutive frames without a detection.
    """

    def __init__(self, params: DetectorParams | None = None) -> None:
        self.params = params or DetectorParams()
        self.last: GripperDetection | None = None
        self.frames_lost = 0

    def reset(self) -> None:
        self.last = None
        self.frames_lost = 0

    def update(self, image: np.ndarray) -> GripperDetection:
        """Detect in `image` (rgb8 or mono8), window first when tracking.

        Raises:
            InvalidInputError: bad image.
        """
        det = detect_gripper(image, hint=self.last, params=self.params)
        if det.found:
            self.last, self.frames_lost = det, 0
        else:
            self.frames_lost += 1
            self.last = None
        return det
