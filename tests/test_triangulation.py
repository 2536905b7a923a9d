"""One triangulation: the world-camera variant recovers points from their pixels, the robot
variant agrees with it for world cameras and follows cameras the robot carries."""

from __future__ import annotations

import numpy as np
import pytest

from qpservo.camera import PinholeCamera, look_at
from qpservo.control.features import camera_pose_world
from qpservo.control.triangulation import triangulate, triangulate_world
from qpservo.errors import InvalidCameraError, InvalidInputError
from qpservo.robot import RobotModel, RobotSpec

K = np.array([[600.0, 0.0, 319.5], [0.0, 600.0, 239.5], [0.0, 0.0, 1.0]])


def stereo(parent: str = "world", x_m: float = 2.0) -> tuple[PinholeCamera, PinholeCamera]:
    left, right = (PinholeCamera(640, 480, K, parent_frame=parent,
                                 T_parent_cam=look_at(np.array([x_m, dy, 0.6]), np.array([0.4, 0.0, 0.3])))
                   for dy in (-0.15, 0.15))
    return left, right


def pixels(cameras: tuple[PinholeCamera, PinholeCamera], poses: list[tuple[np.ndarray, np.ndarray]],
           point_w: np.ndarray) -> list[np.ndarray]:
    return [cam.project(R_wc.T @ (point_w - p_wc)) for cam, (p_wc, R_wc) in zip(cameras, poses, strict=True)]


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    model = RobotModel(RobotSpec.load("panda"))
    model.set_controlled_positions(np.array([0.3, -0.4, 0.1, -2.0, 0.2, 1.8, 0.5]))
    return model


def test_world_cameras_give_the_same_point_with_or_without_the_robot(robot: RobotModel) -> None:
    cameras = stereo()
    poses = [(c.T_parent_cam[:3, 3], c.T_parent_cam[:3, :3]) for c in cameras]
    for point in (np.array([0.45, -0.05, 0.2]), np.array([0.7, 0.3, 0.5])):
        left_px, right_px = pixels(cameras, poses, point)
        np.testing.assert_allclose(triangulate_world(cameras, left_px, right_px), point, atol=1e-6)
        np.testing.assert_allclose(triangulate(robot, cameras, left_px, right_px), point, atol=1e-6)


def test_cameras_on_the_robot_are_posed_by_its_configuration(robot: RobotModel) -> None:
    cameras = stereo(parent="link1", x_m=0.8)
    point = robot.site_position("tcp")
    left_px, right_px = pixels(cameras, [camera_pose_world(robot, c) for c in cameras], point)
    np.testing.assert_allclose(triangulate(robot, cameras, left_px, right_px), point, atol=1e-6)
    with pytest.raises(InvalidCameraError, match="posed in 'link1'"):
        triangulate_world(cameras, left_px, right_px)


def test_parallel_rays_cannot_be_triangulated() -> None:
    """Two cameras looking the same way, each click at its principal point: rays meet at infinity."""
    left, right = (PinholeCamera(640, 480, K, T_parent_cam=look_at(np.array([2.0, dy, 0.6]),
                                                                   np.array([0.0, dy, 0.6])))
                   for dy in (-0.15, 0.15))
    centre_px = np.array([319.5, 239.5])
    with pytest.raises(InvalidInputError, match="parallel"):
        triangulate_world((left, right), centre_px, centre_px)
