"""Panda model (`qpservo/robots/panda.xml`) against the published Franka joint table.

The oracle is an independent Pinocchio model built here from the reference table
(frankaemika/franka_description @ b299b39d: robots/fer/kinematics.yaml, franka_hand.xacro),
copied into this file: the product and its tests never read shared/. URDF convention:
child = parent * Trans(xyz) * RPY(rpy) * Joint(axis, q), axis in the child frame.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from mujoco_frames import mujoco_pose

PANDA_XML = Path(__file__).resolve().parents[1] / "qpservo" / "robots" / "panda.xml"
HALF_PI = 1.570796326794897


class Row(NamedTuple):
    """One joint of the reference table; `kind` is revolute, prismatic or fixed."""

    name: str
    kind: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float] | None


JOINTS = (
    Row("joint1", "revolute", "link0", "link1", (0, 0, 0.333), (0, 0, 0), (0, 0, 1)),
    Row("joint2", "revolute", "link1", "link2", (0, 0, 0), (-HALF_PI, 0, 0), (0, 0, 1)),
    Row("joint3", "revolute", "link2", "link3", (0, -0.316, 0), (HALF_PI, 0, 0), (0, 0, 1)),
    Row("joint4", "revolute", "link3", "link4", (0.0825, 0, 0), (HALF_PI, 0, 0), (0, 0, 1)),
    Row("joint5", "revolute", "link4", "link5", (-0.0825, 0.384, 0), (-HALF_PI, 0, 0), (0, 0, 1)),
    Row("joint6", "revolute", "link5", "link6", (0, 0, 0), (HALF_PI, 0, 0), (0, 0, 1)),
    Row("joint7", "revolute", "link6", "link7", (0.088, 0, 0), (HALF_PI, 0, 0), (0, 0, 1)),
    Row("joint8", "fixed", "link7", "link8", (0, 0, 0.107), (0, 0, 0), None),
    Row("hand_joint", "fixed", "link8", "hand", (0, 0, 0), (0, 0, -0.7853981633974483), None),
    Row("hand_tcp_joint", "fixed", "hand", "hand_tcp", (0, 0, 0.1034), (0, 0, 0), None),
    Row("finger_joint1", "prismatic", "hand", "leftfinger", (0, 0, 0.0584), (0, 0, 0), (0, 1, 0)),
    Row("finger_joint2", "prismatic", "hand", "rightfinger", (0, 0, 0.0584),
        (0, 0, 3.141592653589793), (0, 1, 0)),
)
# frankaemika/docs control-parameters-joint-panda.csv; fingers 0..0.04 m (franka_hand.xacro).
Q_MIN = (-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973, 0.0, 0.0)
Q_MAX = (2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973, 0.04, 0.04)
# Table frame -> MuJoCo body or site (link8 is merged into `hand` in panda.xml).
MUJOCO_NAME = {
    "link1": "link1", "link2": "link2", "link3": "link3", "link4": "link4", "link5": "link5",
    "link6": "link6", "link7": "link7", "hand": "hand", "hand_tcp": "tcp",
    "leftfinger": "left_finger", "rightfinger": "right_finger",
}
# The table's derived_fk_checks (link0 frame; pos m, quat wxyz, rounded to 1e-6).
FK_CHECKS = {
    "q_zero": (
        (0, 0, 0, 0, 0, 0, 0, 0, 0),
        {
            "link8": ((0.088, 0.0, 0.926), (0.0, -1.0, 0.0, 0.0)),
            "hand": ((0.088, 0.0, 0.926), (0.0, -0.92388, -0.382683, 0.0)),
            "hand_tcp": ((0.088, 0.0, 0.8226), (0.0, -0.92388, -0.382683, 0.0)),
            "leftfinger": ((0.088, 0.0, 0.8676), (0.0, -0.92388, -0.382683, 0.0)),
            "rightfinger": ((0.088, 0.0, 0.8676), (0.0, -0.382683, 0.92388, 0.0)),
        },
    ),
    "menagerie_home": (
        (0, 0, 0, -1.57079, 0, 1.57079, -0.7853, 0.04, 0.04),
        {
            "link8": ((0.554499, 0.0, 0.624502), (0.0, -0.923898, -0.382638, 0.0)),
            "hand": ((0.554499, 0.0, 0.624502), (0.0, -0.707141, -0.707072, 0.0)),
            "hand_tcp": ((0.554499, 0.0, 0.521102), (0.0, -0.707141, -0.707072, 0.0)),
            "leftfinger": ((0.594499, -4e-06, 0.566102), (0.0, -0.707141, -0.707072, 0.0)),
            "rightfinger": ((0.514499, 4e-06, 0.566102), (0.0, -0.707072, 0.707141, 0.0)),
        },
    ),
    "franka_ros_ready": (
        (0, -0.7853981633974483, 0, -2.356194490192345, 0, 1.5707963267948966,
         0.7853981633974483, 0, 0),
        {
            "link8": ((0.306891, 0.0, 0.590282), (0.0, -0.92388, 0.382683, 0.0)),
            "hand": ((0.306891, 0.0, 0.590282), (0.0, -1.0, 0.0, 0.0)),
            "hand_tcp": ((0.306891, 0.0, 0.486882), (0.0, -1.0, 0.0, 0.0)),
            "leftfinger": ((0.306891, 0.0, 0.531882), (0.0, -1.0, 0.0, 0.0)),
            "rightfinger": ((0.306891, 0.0, 0.531882), (0.0, 0.0, -1.0, 0.0)),
        },
    ),
}
MOVING = tuple(row.name for row in JOINTS if row.kind != "fixed")
TOL = 1e-6


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(PANDA_XML))


def build_oracle() -> pin.Model:
    """Pinocchio model of the table, fixed at link0; one frame per link."""
    oracle = pin.Model()
    joint_of_link = {"link0": 0}
    placement_in_joint = {"link0": pin.SE3.Identity()}
    for row in JOINTS:
        placement = pin.SE3(pin.rpy.rpyToMatrix(*row.rpy), np.array(row.xyz, dtype=float))
        parent = joint_of_link[row.parent]
        placement = placement_in_joint[row.parent] * placement
        if row.kind == "fixed":
            joint_of_link[row.child] = parent
            placement_in_joint[row.child] = placement
            oracle.addFrame(pin.Frame(row.child, parent, placement, pin.FrameType.FIXED_JOINT))
            continue
        axis = np.array(row.axis, dtype=float)
        joint_model = (pin.JointModelRevoluteUnaligned(axis) if row.kind == "revolute"
                       else pin.JointModelPrismaticUnaligned(axis))
        jid = oracle.addJoint(parent, joint_model, placement, row.name)
        joint_of_link[row.child] = jid
        placement_in_joint[row.child] = pin.SE3.Identity()
        oracle.addFrame(pin.Frame(row.child, jid, pin.SE3.Identity(), pin.FrameType.BODY))
    return oracle


def set_mujoco(model: mujoco.MjModel, data: mujoco.MjData, q: np.ndarray) -> None:
    data.qpos[:] = model.qpos0
    for name, value in zip(MOVING, q, strict=True):
        data.qpos[model.jnt_qposadr[model.joint(name).id]] = value
    mujoco.mj_kinematics(model, data)


def test_link0_is_the_world_frame(model: mujoco.MjModel) -> None:
    data = mujoco.MjData(model)
    set_mujoco(model, data, np.zeros(len(MOVING)))
    pos, rot = mujoco_pose(model, data, "link0")
    np.testing.assert_allclose(pos, 0.0, atol=1e-12)
    np.testing.assert_allclose(rot, np.eye(3), atol=1e-12)


def test_forward_kinematics_matches_pinocchio_oracle(model: mujoco.MjModel) -> None:
    oracle = build_oracle()
    odata = oracle.createData()
    data = mujoco.MjData(model)
    q_idx = [oracle.joints[oracle.getJointId(name)].idx_q for name in MOVING]
    rng = np.random.default_rng(3)
    worst_pos = worst_rot = 0.0
    for _ in range(100):
        q = rng.uniform(Q_MIN, Q_MAX)
        q_pin = np.zeros(oracle.nq)
        q_pin[q_idx] = q
        pin.framesForwardKinematics(oracle, odata, q_pin)
        set_mujoco(model, data, q)
        for frame, name in MUJOCO_NAME.items():
            pos, rot = mujoco_pose(model, data, name)
            ref = odata.oMf[oracle.getFrameId(frame)]
            worst_pos = max(worst_pos, float(np.linalg.norm(pos - ref.translation)))
            worst_rot = max(worst_rot, float(np.linalg.norm(rot.T @ ref.rotation - np.eye(3))))
    assert worst_pos < TOL, f"position error {worst_pos:.3g} m"
    assert worst_rot < TOL, f"rotation error {worst_rot:.3g}"


def test_joint_ranges_equal_the_table_limits(model: mujoco.MjModel) -> None:
    for name, lo, hi in zip(MOVING, Q_MIN, Q_MAX, strict=True):
        joint = model.joint(name)
        assert model.jnt_limited[joint.id], name
        np.testing.assert_allclose(joint.range, (lo, hi), atol=1e-12, err_msg=name)
    assert model.njnt == len(MOVING)


@pytest.mark.parametrize("pose", sorted(FK_CHECKS))
def test_table_fk_checks(model: mujoco.MjModel, pose: str) -> None:
    q, frames = FK_CHECKS[pose]
    oracle = build_oracle()
    odata = oracle.createData()
    q_pin = np.zeros(oracle.nq)
    q_pin[[oracle.joints[oracle.getJointId(n)].idx_q for n in MOVING]] = q
    pin.framesForwardKinematics(oracle, odata, q_pin)
    data = mujoco.MjData(model)
    set_mujoco(model, data, np.array(q, dtype=float))
    for frame, (pos_ref, quat_ref) in frames.items():
        ref = odata.oMf[oracle.getFrameId(frame)]
        poses = [(ref.translation, ref.rotation)]
        if frame in MUJOCO_NAME:
            poses.append(mujoco_pose(model, data, MUJOCO_NAME[frame]))
        for pos, rot in poses:
            quat = np.zeros(4)
            mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rot).ravel())
            np.testing.assert_allclose(pos, pos_ref, atol=2e-6, err_msg=f"{pose} {frame}")
            assert abs(abs(quat @ np.array(quat_ref)) - 1.0) < 1e-5, f"{pose} {frame}"
