"""Perception units: input validation, the feature convention, tracking, target NCC,
overlay, snapshot CLI and benchmark, on synthetic images with known answers."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import cv2
import numpy as np
import pytest

from qpservo.control.features import camera_features
from qpservo.errors import InvalidInputError
from qpservo.perception.gripper import detect_gripper, feature_from_fingertips
from qpservo.perception.overlay import RED, draw_stereo
from qpservo.perception.target import TargetTracker
from qpservo.perception.tracker import GripperTracker
from qpservo_clients import perception_snapshot as snapshot_cli
from qpservo_clients.bench.perception import bench_perception_stereo, synthetic_view

# synthetic_view(shift) draws the fingertip discs at u = 300 + shift -+ 26, v = 200
TRUE_CENTRE = np.array([300.0, 200.0])


@pytest.mark.parametrize(
    "bad",
    [
        np.zeros((48, 64), np.float32),
        np.zeros((48, 64, 4), np.uint8),
        np.zeros((0, 64, 3), np.uint8),
        np.zeros((48,), np.uint8),
        [[0, 1], [2, 3]],
    ],
)
def test_bad_images_are_rejected_with_a_message(bad: object) -> None:
    with pytest.raises(InvalidInputError, match="must"):
        detect_gripper(bad)  # type: ignore[arg-type]


def test_bad_hint_is_rejected() -> None:
    with pytest.raises(InvalidInputError, match="hint"):
        detect_gripper(synthetic_view(), hint=(1, 2))  # type: ignore[arg-type]


def test_angle_convention_is_to_the_plus_u_fingertip() -> None:
    tips, centre, angle = feature_from_fingertips(np.array([[20.0, 10.0], [10.0, 20.0]]))
    np.testing.assert_allclose(tips, [[10.0, 20.0], [20.0, 10.0]])
    np.testing.assert_allclose(centre, [15.0, 15.0])
    assert angle == pytest.approx(-math.pi / 4)  # +u tip is up-right (v down)
    _, _, vertical = feature_from_fingertips(np.array([[5.0, 0.0], [5.0, 10.0]]))
    assert vertical == -math.pi / 2  # in [-pi/2, pi/2)


@pytest.mark.parametrize("du", [0.0, -0.0, 1e-9, -1e-9, 1e-300])
@pytest.mark.parametrize("upper_first", [True, False])
def test_a_vertical_finger_line_has_one_angle_in_perception_and_features(du: float, upper_first: bool) -> None:
    """The boundary of [-pi/2, pi/2): a (nearly) vertical finger line, the fingertips in
    either order, gets the same angle from perception and from the controller's features
    (it was +pi/2 in perception, -pi/2 or +pi/2 by fingertip order in the features), and
    exactly -pi/2 when the line is vertical."""
    tips = np.array([[40.0, 10.0], [40.0 + du, 30.0]])
    if not upper_first:
        tips = tips[::-1].copy()
    _, _, theta_perception = feature_from_fingertips(tips)
    theta_features = float(camera_features(tips, with_angle=True)[2])
    assert theta_perception == pytest.approx(theta_features, abs=1e-12)  # not pi apart
    assert -math.pi / 2 <= theta_perception < math.pi / 2
    assert -math.pi / 2 <= theta_features < math.pi / 2
    if abs(du) < 1e-100:  # vertical to the last bit: both exactly the lower end
        assert theta_perception == theta_features == -math.pi / 2


@pytest.mark.parametrize("mono", [False, True])
def test_synthetic_gripper_found_in_rgb_and_mono(mono: bool) -> None:
    image = synthetic_view(3.3)
    if mono:
        image = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
    det = detect_gripper(image)
    assert det.found and det.confidence >= 0.5, det.reason
    assert det.centre_px is not None and det.angle_rad is not None
    np.testing.assert_allclose(det.centre_px, TRUE_CENTRE + np.array([3.3, 0.0]), atol=0.3)
    assert abs(det.angle_rad) < math.radians(1.0)


def test_one_marker_painted_over_is_not_found() -> None:
    image = synthetic_view()
    cv2.circle(image, (326, 200), 8, (10, 10, 10), -1)
    det = detect_gripper(image)
    assert not det.found and det.centre_px is None and "1 marker" in det.reason


def test_a_third_marker_far_away_does_not_break_or_fool_it() -> None:
    image = synthetic_view()
    cv2.rectangle(image, (40, 40), (60, 80), (10, 10, 10), -1)
    cv2.circle(image, (50, 60), 4, (255, 240, 0), -1)
    det = detect_gripper(image)
    assert det.found and det.centre_px is not None
    np.testing.assert_allclose(det.centre_px, TRUE_CENTRE, atol=0.3)


def test_tracker_searches_the_window_then_falls_back_to_full_frame() -> None:
    tracker = GripperTracker()
    first = tracker.update(synthetic_view(0.0))
    assert first.found and first.searched == "full"
    near = tracker.update(synthetic_view(10.0))
    assert near.found and near.searched == "roi"
    assert near.centre_px is not None
    np.testing.assert_allclose(near.centre_px, TRUE_CENTRE + np.array([10.0, 0.0]), atol=0.3)
    jump = tracker.update(synthetic_view(-200.0))  # far outside the window
    assert jump.found and jump.searched == "full"
    assert jump.centre_px is not None
    np.testing.assert_allclose(jump.centre_px, TRUE_CENTRE + np.array([-200.0, 0.0]), atol=0.3)
    blank = np.zeros((480, 640, 3), np.uint8)
    assert not tracker.update(blank).found and tracker.frames_lost == 1 and tracker.last is None


def _shifted(image: np.ndarray, du: float, dv: float) -> np.ndarray:
    M = np.array([[1.0, 0.0, du], [0.0, 1.0, dv]])
    return cv2.warpAffine(image, M, (image.shape[1], image.shape[0]), flags=cv2.INTER_LINEAR,
                          borderMode=cv2.BORDER_REPLICATE)


@pytest.mark.parametrize("mono", [False, True])
def test_target_tracker_follows_subpixel_motion(mono: bool) -> None:
    base = synthetic_view()
    if mono:
        base = cv2.cvtColor(base, cv2.COLOR_RGB2GRAY)
    click = np.array([441.3, 311.6])
    tracker = TargetTracker(base, click)
    for k in range(1, 15):
        du, dv = 2.35 * k, -1.15 * k  # up to 33 px: within the 40 px search radius per frame
        obs = tracker.update(_shifted(base, du, dv))
        assert obs.found and obs.score > 0.8  # half-pixel shifts blur the patch
        np.testing.assert_allclose(obs.px, click + np.array([du, dv]), atol=0.35)


def test_target_tracker_reports_lost_then_recovers_by_full_search() -> None:
    base = synthetic_view()
    tracker = TargetTracker(base, (442.0, 312.0))
    hidden = base.copy()
    cv2.rectangle(hidden, (420, 290), (465, 335), (96, 102, 110), -1)
    lost = tracker.update(hidden)
    assert not lost.found and lost.score < 0.7 and "occluded" in lost.reason
    moved = _shifted(base, -150.0, 60.0)  # far beyond the search radius
    back = tracker.update(moved)
    assert back.found
    np.testing.assert_allclose(back.px, [292.0, 372.0], atol=0.35)


def test_target_tracker_with_clean_score_holds_under_a_sliding_occluder() -> None:
    """With `clean_score` the target holds still while a dark bar slides over its patch and
    is found again, in place, once uncovered."""
    base = synthetic_view()
    click = np.array([442.0, 312.0])
    clean = TargetTracker(base, click, clean_score=0.88)
    held = []
    for k in range(12):
        covered = base.copy()
        x0 = 470 - 4 * k  # from the right edge of the patch to its middle
        cv2.rectangle(covered, (x0, 280), (x0 + 60, 345), (20, 20, 22), -1)
        obs = clean.update(covered)
        held.append(obs.px.copy())
        if obs.found:
            np.testing.assert_allclose(obs.px, click, atol=0.35)
    assert np.abs(np.array(held) - click).max() <= 0.35
    assert not clean.last.found  # half covered: not a clean match
    back = clean.update(base)
    assert back.found
    np.testing.assert_allclose(back.px, click, atol=0.35)


@pytest.mark.parametrize(
    ("click", "kwargs"),
    [((3.0, 100.0), {}), ((np.nan, 1.0), {}), ((100.0, 100.0), {"min_score": 1.5})],
)
def test_target_tracker_rejects_bad_input(click: tuple[float, float], kwargs: dict) -> None:
    with pytest.raises(InvalidInputError):
        TargetTracker(synthetic_view(), click, **kwargs)


def test_target_tracker_rejects_a_different_image_size() -> None:
    tracker = TargetTracker(synthetic_view(), (442.0, 312.0))
    with pytest.raises(InvalidInputError, match="shape"):
        tracker.update(np.zeros((240, 320, 3), np.uint8))


def test_overlay_draws_the_error_vector_in_both_views() -> None:
    views = (synthetic_view(0.0), synthetic_view(-15.0))
    dets = (detect_gripper(views[0]), detect_gripper(views[1]))
    out = draw_stereo(views, dets, (np.array([442.0, 312.0]), np.array([427.0, 312.0])))
    assert out.shape == (480, 2 * 640 + 4, 3) and out.dtype == np.uint8
    for half in (out[:, :640], out[:, 644:]):
        red = np.all(half == np.array(RED, np.uint8), axis=2)
        assert red.sum() > 100  # the arrow p* -> g*
        ys, xs = np.nonzero(red)
        assert 280 < xs.mean() < 450 and 190 < ys.mean() < 320


def test_snapshot_cli_writes_the_overlay(tmp_path: Path) -> None:
    left, right = tmp_path / "l.png", tmp_path / "r.png"
    cv2.imwrite(str(left), cv2.cvtColor(synthetic_view(0.0), cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(right), cv2.cvtColor(synthetic_view(-15.0), cv2.COLOR_RGB2BGR))
    parser = argparse.ArgumentParser()
    snapshot_cli.add_arguments(parser)
    out = tmp_path / "fig.png"
    args = parser.parse_args(["--left", str(left), "--right", str(right), "--target-left",
                              "442,312", "--target-right", "427,312", "--out", str(out)])
    assert snapshot_cli.run(args) == 0
    image = cv2.imread(str(out))
    assert image is not None and image.shape == (480, 1284, 3)
    missing = parser.parse_args(["--left", str(tmp_path / "nope.png"), "--right", str(right),
                                 "--out", str(out)])
    with pytest.raises(InvalidInputError, match="cannot read"):
        snapshot_cli.run(missing)


def test_bench_returns_positive_percentiles() -> None:
    result = bench_perception_stereo(n_frames=20)
    assert set(result) >= {"perception_stereo_ms_p50", "perception_stereo_ms_p99"}
    assert 0.0 < result["perception_stereo_ms_p50"] <= result["perception_stereo_ms_p99"]


def test_a_textureless_click_is_refused_rather_than_matched_anywhere() -> None:
    flat = np.full((340, 640), 120, np.uint8)
    with pytest.raises(InvalidInputError, match="no texture to track"):
        TargetTracker(flat, (300.0, 150.0))
