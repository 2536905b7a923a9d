"""Image validation and the marker response image.

Images are `uint8`, `HxW` (mono8) or `HxWx3` (rgb8, channel order R, G, B). The marker
response is a `uint8` image that is high on the fingertip markers (bright yellow,
emissive) and low elsewhere:

    rgb8:  resp = clip(min(R, G) - B, 0, 255)    (yellowness: grey, white, red, magenta ~ 0)
    mono8: resp = I                              (brightness; shape and surround do the rest)
"""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np

from qpservo.errors import InvalidInputError


def validate_image(image: Any, name: str = "image") -> np.ndarray:
    """Return `image` as a C-contiguous uint8 array after checking dtype and shape.

    Raises:
        InvalidInputError: not a numpy uint8 array of shape HxW or HxWx3 with H, W > 0.
    """
    if not isinstance(image, np.ndarray):
        raise InvalidInputError(
            f"{name} must be a numpy uint8 array (HxW mono8 or HxWx3 rgb8), "
            f"got {type(image).__name__}"
        )
    if image.dtype != np.uint8:
        raise InvalidInputError(f"{name} must have dtype uint8, got {image.dtype}")
    if not (image.ndim == 2 or (image.ndim == 3 and image.shape[2] == 3)):
        raise InvalidInputError(
            f"{name} must have shape HxW (mono8) or HxWx3 (rgb8), got {image.shape}"
        )
    if image.shape[0] == 0 or image.shape[1] == 0:
        raise InvalidInputError(f"{name} must be non-empty, got shape {image.shape}")
    return np.ascontiguousarray(image)


def is_color(image: np.ndarray) -> bool:
    """True for rgb8 (HxWx3), False for mono8 (HxW)."""
    return image.ndim == 3


def marker_response(image: np.ndarray) -> np.ndarray:
    """The uint8 marker response (see module docstring) of a validated image or crop."""
    if image.ndim == 2:
        return image
    r, g, b = cv2.split(image)
    return cv2.subtract(cv2.min(r, g), b)


def luminance(image: np.ndarray) -> np.ndarray:
    """uint8 luminance (ITU-R BT.601) of a validated image or crop."""
    if image.ndim == 2:
        return image
    return cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
