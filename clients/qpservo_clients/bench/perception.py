"""Perception benchmark: milliseconds to measure one 640x480 stereo pair.

One stereo step = `GripperTracker.update` + `TargetTracker.update` in both views
(the steady, tracked state). The full search (no hint) is timed too. Without images
a synthetic pair is drawn (dark background, black fingers, two yellow discs, a
textured target patch); `qpservo bench` may pass a rendered pair instead.
"""

from __future__ import annotations

import time

import cv2
import numpy as np

from qpservo.perception.gripper import detect_gripper
from qpservo.perception.image import validate_image
from qpservo.perception.target import TargetTracker
from qpservo.perception.tracker import GripperTracker


def synthetic_view(shift_px: float = 0.0, width: int = 640, height: int = 480) -> np.ndarray:
    """An rgb8 view with a gripper (two yellow r=4 px discs on black fingers) and a target."""
    rng = np.random.default_rng(0)
    img = np.full((height, width, 3), (96, 102, 110), np.uint8)
    cv2.rectangle(img, (0, int(height * 0.55)), (width, height), (150, 110, 80), -1)
    cu, cv_ = 300 + shift_px, 200.0
    for du in (-20, 20):
        cv2.rectangle(img, (int(cu + du - 6), int(cv_ - 30)), (int(cu + du + 6), int(cv_ + 4)),
                      (10, 10, 10), -1)
        cv2.circle(img, (round((cu + du * 1.3) * 16), round(cv_ * 16)), 4 * 16,
                   (255, 240, 0), -1, cv2.LINE_AA, 4)
    patch = rng.integers(0, 255, (24, 24, 3), dtype=np.uint8)
    img[300:324, 430:454] = cv2.GaussianBlur(patch, (5, 5), 1.0)
    return img


def _percentiles_ms(times_s: list[float]) -> tuple[float, float]:
    t = np.array(times_s) * 1e3
    return float(np.percentile(t, 50)), float(np.percentile(t, 99))


def bench_perception_stereo(
    images: tuple[np.ndarray, np.ndarray] | None = None,
    targets_px: tuple[tuple[float, float], tuple[float, float]] = ((442.0, 312.0), (427.0, 312.0)),
    n_frames: int = 300,
) -> dict[str, float]:
    """Time the tracked stereo step over `n_frames` and the full search.

    Returns:
        `perception_stereo_ms_p50`, `perception_stereo_ms_p99` (tracked step),
        `perception_full_search_stereo_ms_p50`, `..._p99` (no hint, both views).
    """
    if images is None:
        images = (synthetic_view(0.0), synthetic_view(-15.0))
    views = tuple(validate_image(im) for im in images)
    gtrack = [GripperTracker(), GripperTracker()]
    ttrack = [TargetTracker(v, t) for v, t in zip(views, targets_px, strict=True)]
    for g, v in zip(gtrack, views, strict=True):
        g.update(v)
    tracked, full = [], []
    for _ in range(n_frames):
        t0 = time.perf_counter()
        for g, tt, v in zip(gtrack, ttrack, views, strict=True):
            g.update(v)
            tt.update(v)
        t1 = time.perf_counter()
        for v in views:
            detect_gripper(v)
        t2 = time.perf_counter()
        tracked.append(t1 - t0)
        full.append(t2 - t1)
    p50, p99 = _percentiles_ms(tracked)
    f50, f99 = _percentiles_ms(full)
    return {
        "perception_stereo_ms_p50": p50,
        "perception_stereo_ms_p99": p99,
        "perception_full_search_stereo_ms_p50": f50,
        "perception_full_search_stereo_ms_p99": f99,
    }


if __name__ == "__main__":
    for key, value in bench_perception_stereo().items():
        print(f"{key}: {value:.3f}")
