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
from perception_frames import Frame, FrameSource

from qpservo.perception.gripper import GripperDetection, detect_gripper, feature_from_fingertips

N_PER_SCENE = 150
SCENES = (("ball-1", 11), ("keyboard-box", 12))


@pytest.fixture(scope="module")
def frames() -> list[Frame]:
    out: list[Frame] = []
    for scene, seed in SCENES:
        out.extend(FrameSource(scene).random_frames(N_PER_SCENE, seed))
    return out


def _evaluate(frames: list[Frame], mono: bool) -> dict[str, np.ndarray | int]:
    centre_err, tip_err, angle_err_deg = [], [], []
    hidden = hidden_found = visible = visible_found = 0
    for f in frames:
        for cam in range(2):
            image = f.images[cam]
            if mono:
                image = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
            det: GripperDetection = detect_gripper(image)
            vis = f.visible_fraction[cam]
            if vis.min() < 0.05:
                hidden += 1
                hidden_found += det.found
                continue
            if vis.min() > 0.75:
                visible += 1
                visible_found += det.found
            if det.found:
                assert det.centre_px is not None and det.fingertips_px is not None
                tips, centre, angle = feature_from_fingertips(f.fingertips_px[cam])
                centre_err.append(np.linalg.norm(det.centre_px - centre))
                tip_err.extend(np.linalg.norm(det.fingertips_px - tips, axis=1))
                d = (det.angle_rad - angle + np.pi / 2) % np.pi - np.pi / 2  # theta is mod pi
                angle_err_deg.append(abs(np.degrees(d)))
    return {
        "centre": np.array(centre_err), "tip": np.array(tip_err),
        "angle": np.array(angle_err_deg), "hidden": hidden, "hidden_found": hidden_found,
        "visible": visible, "visible_found": visible_found,
    }


def _report(name: str, r: dict[str, np.ndarray | int]) -> None:
    c, t, a = (np.asarray(r[k]) for k in ("centre", "tip", "angle"))
    print(f"\n{name}: {len(c)} found views; p* error median {np.median(c):.3f} px, p99 "
          f"{np.percentile(c, 99):.3f} px, max {c.max():.3f}; fingertip error median "
          f"{np.median(t):.3f} p99 {np.percentile(t, 99):.3f} px; angle error median "
          f"{np.median(a):.3f} p99 {np.percentile(a, 99):.3f} deg; hidden views "
          f"{r['hidden']} (found {r['hidden_found']}); fully visible views found "
          f"{r['visible_found']}/{r['visible']}")


def test_rgb_accuracy_and_no_confident_answer_when_hidden(frames: list[Frame]) -> None:
    assert len(frames) >= 300
    r = _evaluate(frames, mono=False)
    _report("rgb8", r)
    c, t, a = (np.asarray(r[k]) for k in ("centre", "tip", "angle"))
    assert len(c) >= 300  # of 600 views: the detector answers most of the time
    assert np.median(c) <= 0.5 and np.percentile(c, 99) <= 1.5
    assert np.percentile(t, 99) <= 1.5
    assert np.median(a) <= 1.0
    assert int(r["hidden"]) >= 1 and r["hidden_found"] == 0
    assert int(r["visible_found"]) >= 0.9 * int(r["visible"])


def test_mono_accuracy_and_no_confident_answer_when_hidden(frames: list[Frame]) -> None:
    r = _evaluate(frames, mono=True)
    _report("mono8", r)
    c, a = np.asarray(r["centre"]), np.asarray(r["angle"])
    assert len(c) >= 20  # mono8 accepts only uncut (round) markers: fewer answers
    assert np.median(c) <= 0.5 and np.percentile(c, 99) <= 1.5
    assert np.median(a) <= 1.0
    assert r["hidden_found"] == 0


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
