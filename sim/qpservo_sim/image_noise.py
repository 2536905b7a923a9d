"""Image degradation (`[images]` of a `--perturb` file): blur, then sensor noise.

    I' = clip(G_sigma * I + n),  n ~ N(0, noise_std^2) per pixel and channel, 0-255 scale,

rounded to uint8. The noise comes from OpenCV's generator (`cv2.randn`, ~3 ms for a
640x480 rgb8 frame, a third of numpy's), seeded on first use in the thread that renders
(OpenCV's generator is per thread), so a lockstep run repeats.
"""

from __future__ import annotations

import cv2
import numpy as np

from qpservo_sim.perturbation import ImageErrors


class ImageDegradation:
    """Blurs and adds noise to delivered images in place (nothing when both are 0)."""

    def __init__(self, errors: ImageErrors, seed: int) -> None:
        self.errors = errors
        self._seed = seed
        self._seeded = False
        self._noise: np.ndarray | None = None

    @property
    def active(self) -> bool:
        return self.errors.noise_std > 0.0 or self.errors.blur_px > 0.0

    def apply(self, image: np.ndarray) -> np.ndarray:
        """Degrade `image` (uint8, (H, W) or (H, W, 3)) in place; returns it."""
        if self.errors.blur_px > 0.0:
            cv2.GaussianBlur(image, (0, 0), self.errors.blur_px, dst=image)
        if self.errors.noise_std > 0.0:
            if not self._seeded:
                cv2.setRNGSeed(self._seed)
                self._seeded = True
            if self._noise is None or self._noise.size != image.size:  # one channel: every value drawn
                self._noise = np.empty((image.shape[0], image.size // image.shape[0]), np.int16)
            cv2.randn(self._noise, np.zeros(1), np.full(1, self.errors.noise_std))
            cv2.add(image, self._noise.reshape(image.shape), dst=image, dtype=cv2.CV_8U)
        return image
