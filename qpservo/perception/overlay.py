"""Drawing the measured features on the camera images (like the paper's Fig. 2 and 11).

Per view: the fingertip markers (magenta circles), the gripper centre p* (purple
dot) and its angle line to the +u fingertip, the target g* (green cross), and the
image error vector e = p* - g* (red arrow from the target to the gripper... drawn
from p* to g*, the direction the gripper must move) with its length in pixels.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from qpservo.perception.gripper import GripperDetection
from qpservo.perception.image import validate_image

MAGENTA = (255, 0, 255)
PURPLE = (150, 40, 200)
RED = (255, 30, 30)
GREEN = (40, 220, 40)
WHITE = (255, 255, 255)
_SHIFT = 4  # sub-pixel drawing: coordinates in 1/16 px


def _pt(px: np.ndarray) -> tuple[int, int]:
    return round(px[0] * (1 << _SHIFT)), round(px[1] * (1 << _SHIFT))


def draw_view(
    image: np.ndarray, detection: GripperDetection | None, target_px: np.ndarray | None = None,
    label: str = "",
) -> np.ndarray:
    """An rgb8 copy of `image` (rgb8 or mono8) with the features and error drawn."""
    image = validate_image(image)
    out = cv2.cvtColor(image, cv2.COLOR_GRAY2RGB) if image.ndim == 2 else image.copy()
    lines = [label] if label else []
    if detection is not None and detection.found:
        assert detection.fingertips_px is not None and detection.centre_px is not None
        r = max(detection.radius_px, 2.0) + 3.0
        for tip in detection.fingertips_px:
            cv2.circle(out, _pt(tip), int(r * (1 << _SHIFT)), MAGENTA, 1, cv2.LINE_AA, _SHIFT)
        cv2.line(out, _pt(detection.centre_px), _pt(detection.fingertips_px[1]), PURPLE, 1,
                 cv2.LINE_AA, _SHIFT)
        cv2.circle(out, _pt(detection.centre_px), 3 << _SHIFT, PURPLE, -1, cv2.LINE_AA, _SHIFT)
        lines.append(f"p* = ({detection.centre_px[0]:.1f}, {detection.centre_px[1]:.1f}) px, "
                     f"theta = {math.degrees(detection.angle_rad or 0.0):.1f} deg, "
                     f"conf {detection.confidence:.2f}")
    elif detection is not None:
        lines.append(f"gripper not found: {detection.reason}")
    if target_px is not None:
        g = np.asarray(target_px, float)
        cv2.drawMarker(out, (round(g[0]), round(g[1])), GREEN, cv2.MARKER_CROSS, 14, 2)
        if detection is not None and detection.found and detection.centre_px is not None:
            e = detection.centre_px - g
            cv2.arrowedLine(out, _pt(detection.centre_px), _pt(g), RED, 2, cv2.LINE_AA, _SHIFT,
                            tipLength=min(0.3, 12.0 / max(float(np.linalg.norm(e)), 1.0)))
            lines.append(f"e = p* - g* = ({e[0]:+.1f}, {e[1]:+.1f}) px, |e| = "
                         f"{np.linalg.norm(e):.1f} px")
    for k, text in enumerate(lines):  # white on a dark box (a thick outline drifts: Hershey advances grow with it)
        y = 20 + 18 * k
        (w, h), base = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, 0.45, 1)
        cv2.rectangle(out, (5, y - h - 3), (11 + w, y + base), (0, 0, 0), -1)
        cv2.putText(out, text, (8, y), cv2.FONT_HERSHEY_SIMPLEX, 0.45, WHITE, 1, cv2.LINE_AA)
    return out


def draw_stereo(
    images: tuple[np.ndarray, np.ndarray],
    detections: tuple[GripperDetection | None, GripperDetection | None],
    targets_px: tuple[np.ndarray | None, np.ndarray | None] = (None, None),
) -> np.ndarray:
    """Left and right views side by side (rgb8), each drawn by `draw_view`."""
    views = [draw_view(im, det, tgt, label)
             for im, det, tgt, label in zip(images, detections, targets_px, ("left", "right"),
                                            strict=True)]
    if views[0].shape[0] != views[1].shape[0]:
        h = min(v.shape[0] for v in views)
        views = [v[:h] for v in views]
    gap = np.full((views[0].shape[0], 4, 3), 255, np.uint8)
    return np.concatenate([views[0], gap, views[1]], axis=1)


def save_png(path: str, image_rgb: np.ndarray) -> None:
    """Write an rgb8 image as PNG.

    Raises:
        OSError: the file cannot be written.
    """
    if not cv2.imwrite(str(path), cv2.cvtColor(image_rgb, cv2.COLOR_RGB2BGR)):
        raise OSError(f"cannot write {path}")
