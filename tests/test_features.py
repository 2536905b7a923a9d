"""Stereo point and angle features: Jacobians against central finite differences,
for cameras fixed in the world and cameras carried by the robot."""

import numpy as np
import pytest

from qpservo.camera import PinholeCamera, look_at
from qpservo.control.features import (
    MIN_ANGLE_SEPARATION_RATIO,
    StereoView,
    camera_features,
    model_stereo_features,
    project_fingertips,
    stereo_error,
)
from qpservo.errors import InvalidInputError
from qpservo.geometry import wrap_line_angle
from qpservo.robot import RobotModel, RobotSpec
from qpservo_sim.kinematic import START_Q, stereo_cameras

H = 1e-6


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel(RobotSpec.load("panda"))


def carried_cameras() -> tuple[PinholeCamera, PinholeCamera]:
    """A stereo pair on link2 of the Panda looking down its arm (moves with joints 1-2)."""
    K = np.array([[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]])
    cams = []
    for dy in (-0.035, 0.035):
        T = look_at(np.array([0.25, dy, 0.25]), np.array([0.0, -0.4, 0.0]), up=np.array([1.0, 0.0, 0.0]))
        cams.append(PinholeCamera(640, 480, K, parent_frame="link2", T_parent_cam=T))
    return cams[0], cams[1]


def random_q(robot: RobotModel, rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(robot.q_min, robot.q_max)


def features_at(robot: RobotModel, q: np.ndarray, cameras, with_angle: bool) -> np.ndarray:
    robot.set_controlled_positions(q)
    return model_stereo_features(robot, cameras, with_angle)[0]


def fd_jacobian(robot: RobotModel, q: np.ndarray, cameras, with_angle: bool) -> np.ndarray:
    cols = []
    for i in range(len(q)):
        dq = np.zeros_like(q)
        dq[i] = H
        plus = features_at(robot, q + dq, cameras, with_angle)
        minus = features_at(robot, q - dq, cameras, with_angle)
        diff = plus - minus
        if with_angle:
            diff[2::3] = wrap_line_angle(diff[2::3])
        cols.append(diff / (2 * H))
    return np.column_stack(cols)


def usable(robot: RobotModel, q: np.ndarray, cameras) -> bool:
    """Fingertips in front of every camera and apart in every image."""
    robot.set_controlled_positions(q)
    try:
        for cam in cameras:
            px, _ = project_fingertips(robot, cam)
            if np.linalg.norm(px[0] - px[1]) < 5.0 or abs(px[0, 0] - px[1, 0]) < 1e-3:
                return False
    except Exception:
        return False
    return True


@pytest.mark.parametrize("with_angle", [False, True], ids=["point", "point+angle"])
@pytest.mark.parametrize("rig", ["fixed", "carried"])
def test_feature_jacobian_matches_finite_differences(robot: RobotModel, with_angle: bool, rig: str) -> None:
    cameras = stereo_cameras() if rig == "fixed" else carried_cameras()
    rng = np.random.default_rng(1 if rig == "fixed" else 2)
    checked = 0
    while checked < 100:
        q = random_q(robot, rng)
        if not usable(robot, q, cameras):
            continue
        robot.set_controlled_positions(q)
        _, J = model_stereo_features(robot, cameras, with_angle)
        J = J[:, robot.controlled_dofs]
        J_fd = fd_jacobian(robot, q, cameras, with_angle)
        assert np.linalg.norm(J - J_fd) <= 1e-6 * np.linalg.norm(J), (q, J - J_fd)
        checked += 1


def test_carried_cameras_move_with_the_robot(robot: RobotModel) -> None:
    """Joint 1 turns the carried rig with the arm: the gripper barely moves in its images."""
    fixed, carried = stereo_cameras(), carried_cameras()
    q = np.array([0.0, 0.3, 0.0, -1.5, 0.0, 1.8, 0.8])
    assert usable(robot, q, carried)
    robot.set_controlled_positions(q)
    _, J_fixed = model_stereo_features(robot, fixed, False)
    _, J_carried = model_stereo_features(robot, carried, False)
    joint1 = robot.controlled_dofs[0]
    assert np.linalg.norm(J_carried[:, joint1]) < 1e-9 < np.linalg.norm(J_fixed[:, joint1])


def test_angle_is_the_line_to_the_plus_u_fingertip() -> None:
    px = np.array([[100.0, 100.0], [120.0, 80.0]])  # second fingertip is on the +u side, up
    s = camera_features(px, with_angle=True)
    assert np.allclose(s, [110.0, 90.0, -np.pi / 4])
    assert np.allclose(camera_features(px[::-1], with_angle=True), s)


def test_angle_error_wraps_modulo_pi() -> None:
    s = np.array([0.0, 0.0, np.radians(-89.0), 0.0, 0.0, np.radians(89.5)])
    target = np.array([0.0, 0.0, np.radians(90.0), 0.0, 0.0, np.radians(90.0)])
    e = stereo_error(s, target, with_angle=True)
    assert np.allclose(np.degrees(e[[2, 5]]), [1.0, -0.5])


@pytest.mark.parametrize(
    "px",
    [np.array([[1.0, np.nan], [2.0, 3.0]]), np.zeros((3, 2)), np.array([[5.0, 5.0], [5.2, 5.1]])],
    ids=["nan", "shape", "coincident"],
)
def test_bad_fingertip_pixels_are_refused(px: np.ndarray) -> None:
    with pytest.raises(InvalidInputError):
        camera_features(px, with_angle=True)


def test_the_angle_is_servoed_only_with_the_fingertips_a_quarter_of_their_parallel_separation_apart(
    robot: RobotModel,
) -> None:
    robot.set_controlled_positions(START_Q)
    view = StereoView(robot, stereo_cameras())
    view.update()
    for v in view.views:
        # f L / Z: the fingers' length seen from the fingertips' depth
        length_m = np.linalg.norm(v.P_cam[0] - v.P_cam[1])
        assert v.parallel_separation_px == pytest.approx(v.camera.fx * length_m / v.P_cam[:, 2].mean(), rel=1e-9)
        assert np.linalg.norm(v.px[0] - v.px[1]) > 0.5 * v.parallel_separation_px  # the start pose is fine
    measured = [v.px.copy() for v in view.views]
    assert view.angle_defined(measured)
    centre, required = measured[1].mean(axis=0), MIN_ANGLE_SEPARATION_RATIO * view.views[1].parallel_separation_px
    for ratio, defined in ((0.99, False), (1.01, True)):
        half = np.array([0.6, 0.8]) * ratio * required / 2.0
        assert view.angle_defined([measured[0], np.array([centre - half, centre + half])]) is defined
