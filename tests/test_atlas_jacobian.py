"""Moving-camera features on the Atlas chain: the head stereo pair rides on the back and
neck joints, the fingertips on the back and right-arm joints. The model Jacobian of the
stereo features (points and angles) must match central finite differences over every
joint that moves either (back, neck, right arm), to 1e-6 relative."""

import numpy as np
import pytest

from qpservo.camera import PinholeCamera
from qpservo.control.features import model_stereo_features
from qpservo.geometry import wrap_line_angle
from qpservo.robot import RobotModel, RobotSpec

H = 1e-6
CHAIN = ("back_bkz", "back_bky", "back_bkx", "neck_ry",
         "r_arm_shz", "r_arm_shx", "r_arm_ely", "r_arm_elx", "r_arm_wry", "r_arm_wrx", "r_arm_wry2")
REACH = {"neck_ry": 0.9, "r_arm_shz": 0.361, "r_arm_shx": 1.25, "r_arm_ely": 1.638,
         "r_arm_elx": -2.23, "r_arm_wry": -0.18, "r_arm_wrx": 0.61, "r_arm_wry2": 1.398}
SPREAD = {"back_bkz": 0.2, "back_bky": 0.1, "back_bkx": 0.15, "neck_ry": 0.2}


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel(RobotSpec.load("atlas"))


def head_cameras() -> tuple[PinholeCamera, PinholeCamera]:
    """The MultiSense pair as the sim publishes it: optical frames in the head link."""
    K = np.array([[381.3675, 0.0, 319.5], [0.0, 381.3675, 169.5], [0.0, 0.0, 1.0]])
    R = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    cams = []
    for y in (0.035, -0.035):
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, [0.0, y, -0.002]
        cams.append(PinholeCamera(640, 340, K, parent_frame="head", T_parent_cam=T))
    return cams[0], cams[1]


def features_at(robot: RobotModel, q: np.ndarray, with_angle: bool) -> np.ndarray:
    robot.set_joint_positions(CHAIN, q)
    return model_stereo_features(robot, head_cameras(), with_angle)[0]


def chain_dofs(robot: RobotModel) -> list[int]:
    return [int(robot.model.joint(name).dofadr[0]) for name in CHAIN]


@pytest.mark.parametrize("with_angle", [False, True])
def test_head_camera_jacobian_matches_finite_differences(robot: RobotModel, with_angle: bool) -> None:
    rng = np.random.default_rng(7)
    nominal = np.array([REACH.get(j, 0.0) for j in CHAIN])
    spread = np.array([SPREAD.get(j, 0.25) for j in CHAIN])
    checked = 0
    for _ in range(12):
        q = nominal + rng.uniform(-1.0, 1.0, len(CHAIN)) * spread
        robot.set_joint_positions(CHAIN, q)
        s, J = model_stereo_features(robot, head_cameras(), with_angle)
        assert np.all((s[0::3 if with_angle else 2] > 0) & (s[0::3 if with_angle else 2] < 640))
        J_chain = J[:, chain_dofs(robot)]
        cols = []
        for i in range(len(CHAIN)):
            dq = np.zeros(len(CHAIN))
            dq[i] = H
            diff = features_at(robot, q + dq, with_angle) - features_at(robot, q - dq, with_angle)
            if with_angle:
                diff[2::3] = wrap_line_angle(diff[2::3])
            cols.append(diff / (2 * H))
        J_fd = np.column_stack(cols)
        scale = np.abs(J_fd).max()
        assert np.abs(J_chain - J_fd).max() <= 1e-6 * scale + 1e-7, (q, np.abs(J_chain - J_fd).max())
        # the camera rides on the back and neck: those columns are not zero
        assert np.abs(J_chain[:, :4]).max() > 1.0
        checked += 1
    assert checked == 12


def test_back_motion_moves_camera_and_hand_together(robot: RobotModel) -> None:
    """The back carries both the head and the arm: a back joint changes the features only
    through the changed view geometry, far less than the neck, which moves the camera alone."""
    q = np.array([REACH.get(j, 0.0) for j in CHAIN])
    robot.set_joint_positions(CHAIN, q)
    _, J = model_stereo_features(robot, head_cameras(), False)
    J_chain = J[:, chain_dofs(robot)]
    neck = np.linalg.norm(J_chain[:, CHAIN.index("neck_ry")])
    for joint in ("back_bky", "back_bkx"):
        assert np.linalg.norm(J_chain[:, CHAIN.index(joint)]) < 0.05 * neck
