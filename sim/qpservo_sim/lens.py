"""The true lens: a radial distortion the published camera info does not announce.

MuJoCo renders an ideal pinhole image (intrinsics K). A lens with distortion D (OpenCV's
model) shows the scene point of ideal pixel `p` at `distort(p)`; so the delivered image
is the render resampled at, for every delivered pixel `q`,

    I_lens(q) = I_pinhole(undistort(q)),   undistort(q) = K * normalised(q; K, D),

a fixed map computed once (`cv2.undistortPoints`, iterative) and applied per frame with
`cv2.remap` (bilinear; pixels whose source lies outside the render repeat its border).
"""

from __future__ import annotations

import cv2
import numpy as np

from qpservo.camera import PinholeCamera


class LensDistortion:
    """The resampling of `camera`'s pinhole renders through its distortion `camera.D`."""

    def __init__(self, camera: PinholeCamera) -> None:
        u, v = np.meshgrid(np.arange(camera.width, dtype=np.float64), np.arange(camera.height, dtype=np.float64))
        shown = np.stack([u.ravel(), v.ravel()], axis=1)
        source = camera.undistort_pixels(shown).reshape(camera.height, camera.width, 2).astype(np.float32)
        self._map_u, self._map_v = np.ascontiguousarray(source[..., 0]), np.ascontiguousarray(source[..., 1])

    def apply(self, rendered: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """The image the lens delivers for the pinhole render `rendered` (into `out` if given)."""
        return np.asarray(cv2.remap(rendered, self._map_u, self._map_v, cv2.INTER_LINEAR, dst=out,
                                    borderMode=cv2.BORDER_REPLICATE))
