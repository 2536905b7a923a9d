"""PinholeCamera: projection, its Jacobian against finite differences, bad input."""

import numpy as np
import pytest

from qpservo.camera import PinholeCamera
from qpservo.errors import InvalidCameraError, QPServoError

K = np.array([[600.0, 0.0, 320.0], [0.0, 590.0, 240.0], [0.0, 0.0, 1.0]])


def test_projection_jacobian_matches_central_differences() -> None:
    cam = PinholeCamera(640, 480, K)
    rng = np.random.default_rng(0)
    h = 1e-6
    for _ in range(100):
        P = rng.uniform([-1.0, -1.0, 0.3], [1.0, 1.0, 3.0])
        J_fd = np.column_stack(
            [(cam.project(P + h * e) - cam.project(P - h * e)) / (2 * h) for e in np.eye(3)]
        )
        J = cam.projection_jacobian(P)
        assert np.linalg.norm(J - J_fd) <= 1e-6 * np.linalg.norm(J)


def test_projection_follows_opencv() -> None:
    import cv2

    D = np.array([0.05, -0.02, 0.001, 0.0005, 0.0])
    cam = PinholeCamera(640, 480, K, D=D)
    P = np.array([[0.1, -0.2, 1.5], [-0.3, 0.1, 2.0]])
    ideal = cam.project(P)
    distorted, _ = cv2.projectPoints(P, np.zeros(3), np.zeros(3), K, D)
    back = cam.undistort_pixels(distorted.reshape(-1, 2))
    assert np.allclose(back, ideal, atol=1e-3)
    pinhole, _ = cv2.projectPoints(P, np.zeros(3), np.zeros(3), K, np.zeros(5))
    assert np.allclose(pinhole.reshape(-1, 2), ideal, atol=1e-9)


def test_info_round_trip() -> None:
    T = np.eye(4)
    T[:3, 3] = [1.0, 2.0, 3.0]
    cam = PinholeCamera(640, 480, K, parent_frame="head", T_parent_cam=T)
    again = PinholeCamera.from_info(cam.to_info())
    assert again.parent_frame == "head"
    assert np.array_equal(again.T_parent_cam, T) and np.array_equal(again.K, K)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"width": 0}, "width must be a positive integer"),
        ({"K": np.zeros((3, 3))}, "positive fx"),
        ({"K": np.full((3, 3), np.nan)}, "finite"),
        ({"K": np.eye(2)}, r"shape \(3, 3\)"),
        ({"T_parent_cam": np.diag([1.0, 1.0, 0.0, 1.0])}, "singular"),
        ({"T_parent_cam": np.diag([1.0, 1.0, -1.0, 1.0])}, "determinant"),
        ({"D": [0.1, 0.2]}, r"shape \(5,\)"),
    ],
)
def test_bad_cameras_are_refused_with_a_clear_message(kwargs: dict, match: str) -> None:
    args = {"width": 640, "height": 480, "K": K, **kwargs}
    with pytest.raises(InvalidCameraError, match=match):
        PinholeCamera(**args)


def test_points_behind_the_camera_are_refused() -> None:
    cam = PinholeCamera(640, 480, K)
    for Z in (0.0, -1.0, np.nan):
        with pytest.raises(QPServoError, match="in front of the camera"):
            cam.project(np.array([0.0, 0.0, Z]))
        with pytest.raises(QPServoError, match="in front of the camera"):
            cam.projection_jacobian(np.array([0.0, 0.0, Z]))


def test_points_nearer_than_the_near_plane_are_refused() -> None:
    """Nothing nearer than 5 cm is seen (the sim's cameras clip at 5.5 cm): the projection
    Jacobian, ~f / Z^2, is not let grow towards the lens."""
    cam = PinholeCamera(640, 480, K)
    with pytest.raises(QPServoError, match=r"Z > 0.05 m"):
        cam.project(np.array([0.01, 0.0, 0.03]))
    with pytest.raises(QPServoError, match=r"Z > 0.05 m"):
        cam.projection_jacobian(np.array([0.01, 0.0, 0.03]))
    assert np.all(np.isfinite(cam.projection_jacobian(np.array([0.01, 0.0, 0.06]))))
