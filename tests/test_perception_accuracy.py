"""Gripper detection against the sim's ground truth over 300 random arm configurations.

Frames: 150 in `ball-1` and 150 in `keyboard-box`, arm joints uniform around the
nominal reaching pose (tests/perception_frames.py). Per view, truth is the projection
of the fingertip sites and each marker's visible fraction (segmentation render).
"Hidden" views have a marker less than 5 % visible (occluded or out of view).
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from perception_frames import DetectionScores, Frame, FrameSource, score_detections

from qpservo.perception.gripper import detect_gripper

N_PER_SCENE = 150
SCENES = (("ball-1", 11), ("keyboard-box", 12))


@pytest.fixture(scope="module")
def frames() -> list[Frame]:
    out: list[Frame] = []
    for scene, seed in SCENES:
        out.extend(FrameSource(scene).random_frames(N_PER_SCENE, seed))
    return out


def _evaluate(frames: list[Frame], mono: bool) -> DetectionScores:
    prepare = (lambda image: cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)) if mono else (lambda image: image)
    return score_detections(frames, detect_gripper, prepare)


def _report(name: str, r: DetectionScores) -> None:
    c, t, a = r.centre_px, r.tip_px, r.angle_deg
    print(f"\n{name}: {len(c)} found views; p* error median {np.median(c):.3f} px, p99 "
          f"{np.percentile(c, 99):.3f} px, max {c.max():.3f}; fingertip error median "
          f"{np.median(t):.3f} p99 {np.percentile(t, 99):.3f} px; angle error median "
          f"{np.median(a):.3f} p99 {np.percentile(a, 99):.3f} deg; hidden views "
          f"{r.hidden} (found {r.hidden_found}); fully visible views found "
          f"{r.visible_found}/{r.visible}")


def test_rgb_accuracy_and_no_confident_answer_when_hidden(frames: list[Frame]) -> None:
    assert len(frames) >= 300
    r = _evaluate(frames, mono=False)
    _report("rgb8", r)
    c, t, a = r.centre_px, r.tip_px, r.angle_deg
    assert len(c) >= 300  # of 600 views: the detector answers most of the time
    assert np.median(c) <= 0.5 and np.percentile(c, 99) <= 1.5
    assert np.percentile(t, 99) <= 1.5
    assert np.median(a) <= 1.0
    assert r.hidden >= 1 and r.hidden_found == 0
    assert r.visible_found >= 0.9 * r.visible


def test_mono_accuracy_and_no_confident_answer_when_hidden(frames: list[Frame]) -> None:
    r = _evaluate(frames, mono=True)
    _report("mono8", r)
    c, a = r.centre_px, r.angle_deg
    assert len(c) >= 20  # mono8 accepts only uncut (round) markers: fewer answers
    assert np.median(c) <= 0.5 and np.percentile(c, 99) <= 1.5
    assert np.median(a) <= 1.0
    assert r.hidden_found == 0


@pytest.mark.parametrize("site", [0, 1])
def test_occluder_in_front_of_a_marker_gives_not_found(site: int) -> None:
    src = FrameSource("ball-1")
    checked = 0
    for frame in src.random_frames(80, seed=21):
        if frame.visible_fraction.min() < 0.75 or not detect_gripper(frame.images[0]).found:
            continue
        src.place_occluder(camera=0, site=site)
        occluded = src.capture()
        src.clear_occluder()
        assert occluded.visible_fraction[0, site] < 0.05  # the ball really hides it
        for image in (occluded.images[0], cv2.cvtColor(occluded.images[0], cv2.COLOR_RGB2GRAY)):
            det = detect_gripper(image)
            assert not det.found, det
            assert det.reason
        checked += 1
        if checked == 5:
            break
    assert checked == 5
