"""Epipolar helper of the UI: F from the two calibrated cameras, checked on projected 3-D points."""

from __future__ import annotations

import numpy as np
import pytest

from qpservo.camera import PinholeCamera, look_at
from qpservo.errors import InvalidCameraError
from qpservo.geometry import skew
from qpservo_clients.ui.epipolar import distance_to_line, epipolar_line, fundamental_matrix


def camera(position: list[float], target: tuple[float, float, float] = (0.4, 0.0, 0.3), parent: str = "world",
           f: float = 697.0) -> PinholeCamera:
    K = np.array([[f, 0.0, 319.5], [0.0, f, 239.5], [0.0, 0.0, 1.0]])
    return PinholeCamera(640, 480, K, parent_frame=parent,
                         T_parent_cam=look_at(np.array(position), np.array(target)))


def pixel(cam: PinholeCamera, P_world: np.ndarray) -> np.ndarray:
    T = np.linalg.inv(cam.T_parent_cam)
    return cam.project(T[:3, :3] @ P_world + T[:3, 3])


# The ball-1 rig: ~2 m in front of the base, 0.3 m apart, looking back; and a verged, rolled one.
RIGS = [
    (camera([2.0, 0.15, 0.6]), camera([2.0, -0.15, 0.6])),
    (camera([1.6, 0.6, 1.0], f=600.0), camera([1.9, -0.4, 0.4], target=(0.3, 0.1, 0.2))),
]


def test_skew_is_the_cross_product() -> None:
    a, b = np.array([0.3, -1.2, 2.0]), np.array([1.5, 0.4, -0.7])
    np.testing.assert_allclose(skew(a) @ b, np.cross(a, b))


@pytest.mark.parametrize("left,right", RIGS)
def test_matching_pixels_lie_on_each_others_epipolar_lines(left: PinholeCamera, right: PinholeCamera) -> None:
    F = fundamental_matrix(left, right)
    rng = np.random.default_rng(0)
    for P in rng.uniform([0.2, -0.4, 0.0], [0.8, 0.4, 0.8], size=(50, 3)):
        xl, xr = pixel(left, P), pixel(right, P)
        assert distance_to_line(epipolar_line(F, tuple(xl)), tuple(xr)) < 1e-6
        assert distance_to_line(epipolar_line(F.T, tuple(xr)), tuple(xl)) < 1e-6


@pytest.mark.parametrize("left,right", RIGS)
def test_a_different_3d_point_is_off_the_line(left: PinholeCamera, right: PinholeCamera) -> None:
    """A point off the left click's viewing ray lands off its epipolar line (by many pixels)."""
    F = fundamental_matrix(left, right)
    P, Q = np.array([0.45, 0.05, 0.25]), np.array([0.45, 0.05, 0.40])  # 15 cm above
    line = epipolar_line(F, tuple(pixel(left, P)))
    assert distance_to_line(line, tuple(pixel(right, Q))) > 10.0
    # every point on the left pixel's ray (any depth) is on the line: the helper does not need depth
    ray_point = left.T_parent_cam[:3, 3] + 1.7 * (P - left.T_parent_cam[:3, 3])
    assert distance_to_line(line, tuple(pixel(right, ray_point))) < 1e-6


def test_line_is_normalised_so_its_value_is_a_pixel_distance() -> None:
    left, right = RIGS[0]
    line = epipolar_line(fundamental_matrix(left, right), (415.2, 293.7))
    assert np.hypot(line[0], line[1]) == pytest.approx(1.0)


def test_cameras_in_different_frames_or_one_centre_have_no_line() -> None:
    with pytest.raises(InvalidCameraError, match="different frames"):
        fundamental_matrix(camera([2.0, 0.15, 0.6]), camera([2.0, -0.15, 0.6], parent="head"))
    with pytest.raises(InvalidCameraError, match="share a centre"):
        fundamental_matrix(camera([2.0, 0.15, 0.6]), camera([2.0, 0.15, 0.6], target=(0.4, 0.2, 0.3)))
