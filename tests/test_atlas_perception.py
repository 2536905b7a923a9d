"""Atlas gripper detection in the head cameras' mono8 images, against the sim's truth.

Frames: `atlas-walk` after the walk (the body swaying), for several walk end points
(World seeds), right arm joints uniform in start +/- `SPREAD_Q` (tests/perception_frames.py:
truth = projections of the fingertip sites through the true, moving cameras; visible
fraction of each marker from a segmentation render). The detector runs with Atlas's
`[perception]` overrides (atlas.toml), on BT.601 luma like the sim publishes.

"Fully visible": both markers > 75 % visible; "hidden": a marker < 5 % visible.
"""

from __future__ import annotations

from collections.abc import Iterator

import cv2
import numpy as np
import pytest
from perception_frames import Frame, FrameSource, score_detections

from qpservo.perception.gripper import DetectorParams, detect_gripper, detector_params
from qpservo.robot import RobotSpec

WALK_SEEDS = (0, 1, 2)
FRAMES_PER_WALK = 50
SETTLE_S = 0.5
"""The frames start this long after the walk ended [s]."""
START_Q = np.array([0.361, 1.25, 1.638, -2.23, -0.18, 0.61, 1.398])
"""The scene's start arm pose (atlas-walk.toml [start]) [rad]."""
SPREAD_Q = np.array([0.3, 0.25, 0.3, 0.3, 0.4, 0.4, 0.4])
"""Uniform half-widths around it [rad]: reaching poses in and near the head cameras' view."""


def walked_source(seed: int) -> FrameSource:
    """An `atlas-walk` world whose walk (seed `seed`) ended `SETTLE_S` ago."""
    src = FrameSource("atlas-walk", seed)
    pose = src.world.body_pose()
    assert pose is not None
    end_s = src.world.motion.spec.walk_end_s + SETTLE_S  # type: ignore[union-attr]
    while src.world.time_s < end_s:
        src.world.step_frame(1.0 / 30.0)
    return src


def swaying_frames(src: FrameSource, n: int, seed: int) -> Iterator[Frame]:
    """`n` random arm poses, one sway frame (1/30 s) apart."""
    for frame in src.random_frames(n, seed, START_Q, SPREAD_Q):
        yield frame
        src.world.step_frame(1.0 / 30.0)


@pytest.fixture(scope="module")
def params() -> DetectorParams:
    return detector_params(RobotSpec.load("atlas").extra.get("perception"))


@pytest.fixture(scope="module")
def frames() -> list[Frame]:
    out: list[Frame] = []
    for seed in WALK_SEEDS:
        out.extend(swaying_frames(walked_source(seed), FRAMES_PER_WALK, seed + 100))
    return out


def mono(image: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)


def test_mono8_accuracy_after_the_walk(frames: list[Frame], params: DetectorParams) -> None:
    r = score_detections(frames, lambda image: detect_gripper(image, params=params), mono)
    c, visible, visible_found, hidden, hidden_found = r.centre_px, r.visible, r.visible_found, r.hidden, r.hidden_found
    print(f"\natlas mono8: {len(c)} found views; p* error median {np.median(c):.3f} px, p99 "
          f"{np.percentile(c, 99):.3f} px, max {c.max():.3f} px; fully visible views found "
          f"{visible_found}/{visible}; hidden views {hidden} (found {hidden_found})")
    assert visible >= 150  # of 300 views, most reaching poses show both markers
    assert visible_found >= 0.95 * visible
    assert np.median(c) <= 0.3 and np.percentile(c, 99) <= 1.0, (np.median(c), np.percentile(c, 99))
    assert hidden_found == 0


@pytest.mark.parametrize("site", [0, 1])
def test_ball_in_front_of_a_marker_gives_not_found(site: int, params: DetectorParams) -> None:
    src = walked_source(3)
    checked = 0
    for frame in swaying_frames(src, 40, seed=21):
        if frame.visible_fraction.min() < 0.75 or not detect_gripper(mono(frame.images[0]), params=params).found:
            continue
        src.place_occluder(camera=0, site=site, distance_m=0.2)
        occluded = src.capture()
        src.clear_occluder()
        assert occluded.visible_fraction[0, site] < 0.05  # the ball really hides it
        det = detect_gripper(mono(occluded.images[0]), params=params)
        assert not det.found, det
        assert det.reason
        checked += 1
        if checked == 3:
            break
    assert checked == 3
