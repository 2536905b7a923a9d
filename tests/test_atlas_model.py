"""Atlas model (`qpservo/robots/atlas.xml`, `atlas.toml`) against the published Atlas v5 table.

The oracle is an independent Pinocchio model built here from the reference joint table
(osrf/drcsim @ 020259c1: atlas_v5_simple_shapes.urdf + multisense_sl_v4.urdf, as assembled by
atlas_v5.urdf.xacro), copied into this file: the product and its tests never read shared/.
URDF convention: child = parent * Trans(xyz) * RPY(rpy) * Rot(axis, q), axis in the child frame.
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path
from typing import NamedTuple

import cv2
import mujoco
import numpy as np
import pinocchio as pin
import pytest
from mujoco_frames import mujoco_pose

os.environ.setdefault("MUJOCO_GL", "egl")

ROBOTS_DIR = Path(__file__).resolve().parents[1] / "qpservo" / "robots"
ATLAS_XML = ROBOTS_DIR / "atlas.xml"
ATLAS_TOML = ROBOTS_DIR / "atlas.toml"
PNG_DIR = Path("/tmp")


class Row(NamedTuple):
    """One revolute joint of the reference table."""

    name: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    lower: float
    upper: float


# All 30 actuated joints, parents before children (back, neck, left arm, right arm, legs).
JOINTS = (
    Row("back_bkz", "pelvis", "ltorso", (-0.0125, 0.0, 0.0),
        (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), -0.663225, 0.663225),
    Row("back_bky", "ltorso", "mtorso", (0.0, 0.0, 0.162),
        (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), -0.219388, 0.538783),
    Row("back_bkx", "mtorso", "utorso", (0.0, 0.0, 0.05),
        (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), -0.523599, 0.523599),
    Row("neck_ry", "utorso", "head", (0.2546, 0.0, 0.6215),
        (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), -0.602139, 1.14319),
    Row("l_arm_shz", "utorso", "l_clav", (0.1406, 0.2256, 0.4776),
        (0.0, 0.0, 3.14159265359), (0.0, 0.0, 1.0), -1.5708, 0.785398),
    Row("l_arm_shx", "l_clav", "l_scap", (0.0, -0.11, -0.245),
        (0.0, 0.0, 0.0), (-1.0, 0.0, 0.0), -1.5708, 1.5708),
    Row("l_arm_ely", "l_scap", "l_uarm", (0.0, -0.187, -0.016),
        (0.0, 0.0, 0.0), (0.0, -1.0, 0.0), 0.0, 3.14159),
    Row("l_arm_elx", "l_uarm", "l_larm", (0.0, -0.119, 0.0092),
        (0.0, 0.0, 0.0), (-1.0, 0.0, 0.0), 0.0, 2.35619),
    Row("l_arm_wry", "l_larm", "l_ufarm", (0.0, -0.29955, -0.00921),
        (0.0, 3.14159265359, 0.0), (0.0, -1.0, 0.0), -3.011, 3.011),
    Row("l_arm_wrx", "l_ufarm", "l_lfarm", (0.0, 0.0, 0.0),
        (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), -1.7628, 1.7628),
    # Axis: atlas_v5_simple_shapes.urdf has (0, 1, 0); we follow drcsim atlas_v5.urdf, IHMC and
    # Drake (l_arm_lwy), whose axis is +y of the pelvis at the zero pose, i.e. (0, -1, 0) here.
    Row("l_arm_wry2", "l_lfarm", "l_hand", (0.0, 0.0, 0.0),
        (0.0, 3.14159265359, 0.0), (0.0, -1.0, 0.0), -2.9671, 2.9671),
    Row("r_arm_shz", "utorso", "r_clav", (0.1406, -0.2256, 0.4776),
        (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), -0.785398, 1.5708),
    Row("r_arm_shx", "r_clav", "r_scap", (0.0, -0.11, -0.245),
        (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), -1.5708, 1.5708),
    Row("r_arm_ely", "r_scap", "r_uarm", (0.0, -0.187, -0.016),
        (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 0.0, 3.14159),
    Row("r_arm_elx", "r_uarm", "r_larm", (0.0, -0.119, 0.0092),
        (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), -2.35619, 0.0),
    Row("r_arm_wry", "r_larm", "r_ufarm", (0.0, -0.29955, -0.00921),
        (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), -3.011, 3.011),
    Row("r_arm_wrx", "r_ufarm", "r_lfarm", (0.0, 0.0, 0.0),
        (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), -1.7628, 1.7628),
    Row("r_arm_wry2", "r_lfarm", "r_hand", (0.0, 0.0, 0.0),
        (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), -2.9671, 2.9671),
    Row("l_leg_hpz", "pelvis", "l_uglut", (0.0, 0.089, 0.0),
        (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), -0.174358, 0.786794),
    Row("l_leg_hpx", "l_uglut", "l_lglut", (0.0, 0.0, 0.0),
        (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), -0.523599, 0.523599),
    Row("l_leg_hpy", "l_lglut", "l_uleg", (0.05, 0.0225, -0.066),
        (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), -1.61234, 0.65764),
    Row("l_leg_kny", "l_uleg", "l_lleg", (-0.05, 0.0, -0.374),
        (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 0.0, 2.35637),
    Row("l_leg_aky", "l_lleg", "l_talus", (0.0, 0.0, -0.422),
        (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), -1.0, 0.7),
    Row("l_leg_akx", "l_talus", "l_foot", (0.0, 0.0, 0.0),
        (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), -0.8, 0.8),
    Row("r_leg_hpz", "pelvis", "r_uglut", (0.0, -0.089, 0.0),
        (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), -0.786794, 0.174358),
    Row("r_leg_hpx", "r_uglut", "r_lglut", (0.0, 0.0, 0.0),
        (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), -0.523599, 0.523599),
    Row("r_leg_hpy", "r_lglut", "r_uleg", (0.05, -0.0225, -0.066),
        (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), -1.61234, 0.65764),
    Row("r_leg_kny", "r_uleg", "r_lleg", (-0.05, 0.0, -0.374),
        (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 0.0, 2.35637),
    Row("r_leg_aky", "r_lleg", "r_talus", (0.0, 0.0, -0.422),
        (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), -1.0, 0.7),
    Row("r_leg_akx", "r_talus", "r_foot", (0.0, 0.0, 0.0),
        (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), -0.8, 0.8),
)

HALF_PI = np.pi / 2
# Head-mounted frames (multisense_sl_v4.urdf): camera frame at (0, +/-0.035, -0.002) in `head`,
# optical frame rpy (-1.5708, 0, -1.5708) in it; 1.5708 is a rounded pi/2, taken exactly here.
OPTICAL_FRAMES = {
    "left_camera_optical_frame": ("head", (0.0, 0.035, -0.002), (-HALF_PI, 0.0, -HALF_PI)),
    "right_camera_optical_frame": ("head", (0.0, -0.035, -0.002), (-HALF_PI, 0.0, -HALF_PI)),
}
# The table's own derived zero-pose frames in the pelvis frame (rounded to 1e-4).
ZERO_POSE_IN_PELVIS = {
    "l_clav": ((0.1281, 0.2256, 0.6896), (0.0, 0.0, 0.0, -1.0)),
    "left_camera_optical_frame": ((0.2421, 0.035, 0.8315), (0.499998, -0.5, 0.500002, -0.5)),
}
STEREO_BASELINE_M = 0.07
# Rendered size (the real imager is 1024x544; atlas.xml says why), width x height, same aspect.
IMAGE_SIZE = (640, 340)
HFOV_DEG = 80.0
RIGHT_ARM = ("r_arm_shz", "r_arm_shx", "r_arm_ely", "r_arm_elx", "r_arm_wry", "r_arm_wrx",
             "r_arm_wry2")
RIGHT_ARM_VELOCITY_RAD_S = (12.0, 12.0, 12.0, 12.0, 10.0, 10.0, 10.0)
TOL = 1e-6


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(ATLAS_XML))


@pytest.fixture(scope="module")
def spec_toml() -> dict:
    with ATLAS_TOML.open("rb") as f:
        return tomllib.load(f)


def build_oracle() -> pin.Model:
    """Pinocchio model of the table, rooted at a fixed pelvis; one frame per link."""
    oracle = pin.Model()
    joint_of_link = {"pelvis": 0}
    for row in JOINTS:
        placement = pin.SE3(pin.rpy.rpyToMatrix(*row.rpy), np.array(row.xyz))
        joint = pin.JointModelRevoluteUnaligned(np.array(row.axis))
        jid = oracle.addJoint(joint_of_link[row.parent], joint, placement, row.name)
        joint_of_link[row.child] = jid
        oracle.addFrame(pin.Frame(row.child, jid, pin.SE3.Identity(), pin.FrameType.BODY))
    for name, (parent, xyz, rpy) in OPTICAL_FRAMES.items():
        placement = pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.array(xyz))
        oracle.addFrame(pin.Frame(name, joint_of_link[parent], placement, pin.FrameType.OP_FRAME))
    return oracle


def pelvis_at_identity(model: mujoco.MjModel) -> np.ndarray:
    """qpos0 with the free joint at the identity (pelvis frame = world frame)."""
    qpos = model.qpos0.copy()
    adr = model.jnt_qposadr[model.joint("pelvis_free").id]
    qpos[adr : adr + 7] = (0, 0, 0, 1, 0, 0, 0)
    return qpos


def test_forward_kinematics_matches_pinocchio_oracle(model: mujoco.MjModel) -> None:
    oracle = build_oracle()
    odata = oracle.createData()
    data = mujoco.MjData(model)
    frames = [row.child for row in JOINTS] + list(OPTICAL_FRAMES)
    assert {"head", "l_hand", "r_hand", "l_foot", "r_foot"} <= set(frames)
    rng = np.random.default_rng(7)
    lower = np.array([row.lower for row in JOINTS])
    upper = np.array([row.upper for row in JOINTS])
    q_idx = [oracle.joints[oracle.getJointId(row.name)].idx_q for row in JOINTS]
    qpos_adr = [model.jnt_qposadr[model.joint(row.name).id] for row in JOINTS]
    worst_pos = worst_rot = 0.0
    for _ in range(100):
        q = rng.uniform(lower, upper)
        q_pin = np.zeros(oracle.nq)
        q_pin[q_idx] = q
        pin.framesForwardKinematics(oracle, odata, q_pin)
        data.qpos[:] = pelvis_at_identity(model)
        data.qpos[qpos_adr] = q
        mujoco.mj_kinematics(model, data)
        for frame in frames:
            pos, rot = mujoco_pose(model, data, frame)
            ref = odata.oMf[oracle.getFrameId(frame)]
            worst_pos = max(worst_pos, float(np.linalg.norm(pos - ref.translation)))
            worst_rot = max(worst_rot, float(np.linalg.norm(rot.T @ ref.rotation - np.eye(3))))
    assert worst_pos < TOL, f"position error {worst_pos:.3g} m"
    assert worst_rot < TOL, f"rotation error {worst_rot:.3g}"


def test_zero_pose_matches_the_table_derived_frames(model: mujoco.MjModel) -> None:
    data = mujoco.MjData(model)
    data.qpos[:] = pelvis_at_identity(model)
    mujoco.mj_kinematics(model, data)
    for frame, (pos_ref, quat_ref) in ZERO_POSE_IN_PELVIS.items():
        pos, rot = mujoco_pose(model, data, frame)
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, rot.ravel())
        np.testing.assert_allclose(pos, pos_ref, atol=1e-4, err_msg=frame)
        assert abs(abs(quat @ np.array(quat_ref)) - 1.0) < 1e-5, frame


def test_joint_ranges_equal_the_table_limits(model: mujoco.MjModel) -> None:
    for row in JOINTS:
        joint = model.joint(row.name)
        assert model.jnt_type[joint.id] == mujoco.mjtJoint.mjJNT_HINGE, row.name
        assert model.jnt_limited[joint.id], row.name
        np.testing.assert_allclose(joint.range, (row.lower, row.upper), atol=1e-12,
                                   err_msg=row.name)
    hinges = {model.joint(i).name for i in range(model.njnt)
              if model.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE}
    extra = hinges - {row.name for row in JOINTS}
    assert extra == {"r_finger_a_joint", "r_finger_b_joint", "r_finger_c_joint"}
    free = model.joint("pelvis_free")
    assert model.jnt_type[free.id] == mujoco.mjtJoint.mjJNT_FREE
    assert model.body(model.jnt_bodyid[free.id]).name == "pelvis"


def test_stereo_pair_on_the_head(model: mujoco.MjModel, spec_toml: dict) -> None:
    cameras = spec_toml["cameras"]
    data = mujoco.MjData(model)
    data.qpos[:] = pelvis_at_identity(model)
    data.qpos[model.jnt_qposadr[model.joint("neck_ry").id]] = 0.4
    mujoco.mj_fwdPosition(model, data)
    head = model.body(cameras["parent_frame"])
    assert head.name == "head"
    positions = []
    for side in ("left", "right"):
        cam = model.camera(cameras[side])
        assert model.cam_bodyid[cam.id] == head.id
        assert tuple(model.cam_resolution[cam.id]) == IMAGE_SIZE
        width, height = IMAGE_SIZE
        half_fovy = np.radians(model.cam_fovy[cam.id]) / 2
        hfov = 2 * np.degrees(np.arctan(np.tan(half_fovy) * width / height))
        assert abs(hfov - HFOV_DEG) < 1e-3
        # A MuJoCo camera looks along its -z with +y up: the optical frame rotated pi about x.
        opt_pos, opt_rot = mujoco_pose(model, data, cameras[f"{side}_optical_site"])
        np.testing.assert_allclose(data.cam_xpos[cam.id], opt_pos, atol=1e-12)
        cam_rot = data.cam_xmat[cam.id].reshape(3, 3)
        np.testing.assert_allclose(cam_rot, opt_rot @ np.diag([1, -1, -1]), atol=1e-9)
        positions.append(data.cam_xpos[cam.id].copy())
    baseline = positions[0] - positions[1]
    assert abs(np.linalg.norm(baseline) - STEREO_BASELINE_M) < 1e-9
    head_y = data.xmat[head.id].reshape(3, 3)[:, 1]
    np.testing.assert_allclose(baseline, STEREO_BASELINE_M * head_y, atol=1e-9)  # left is +y


def test_toml_names_the_right_arm_and_its_limits(model: mujoco.MjModel, spec_toml: dict) -> None:
    assert spec_toml["name"] == "atlas"
    assert (ROBOTS_DIR / spec_toml["mjcf"]).resolve() == ATLAS_XML.resolve()
    assert tuple(spec_toml["controlled_joints"]) == RIGHT_ARM
    limits = spec_toml["limits"]
    assert tuple(limits["velocity_rad_s"]) == RIGHT_ARM_VELOCITY_RAD_S
    acceleration = np.array(limits["acceleration_rad_s2"], dtype=float)
    assert acceleration.shape == (7,) and np.all(acceleration > 0)
    for site in (*spec_toml["fingertip_sites"], spec_toml["tcp_site"]):
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site) >= 0, site
    for joint in spec_toml["gripper_joints"]:
        assert model.jnt_type[model.joint(joint).id] == mujoco.mjtJoint.mjJNT_HINGE
    lo, hi = model.actuator(spec_toml["gripper_actuator"]).ctrlrange
    assert (lo, hi) == (spec_toml["gripper_open_rad"], spec_toml["gripper_closed_rad"])


def test_tcp_is_the_marker_midpoint_on_the_right_hand(
    model: mujoco.MjModel, spec_toml: dict
) -> None:
    data = mujoco.MjData(model)
    site_a, site_b = spec_toml["fingertip_sites"]
    for key in range(model.nkey):
        mujoco.mj_resetDataKeyframe(model, data, key)
        mujoco.mj_kinematics(model, data)
        a = mujoco_pose(model, data, site_a)[0]
        b = mujoco_pose(model, data, site_b)[0]
        tcp = mujoco_pose(model, data, spec_toml["tcp_site"])[0]
        np.testing.assert_allclose(tcp, (a + b) / 2, atol=1e-9)
        assert 0.09 < np.linalg.norm(a - b) < 0.19  # wide open for a 7 cm ball, markers outside
    hand = model.body("r_hand").id
    for site in (site_a, site_b, spec_toml["tcp_site"]):
        body = model.site_bodyid[model.site(site).id]
        while body not in (hand, 0):
            body = model.body_parentid[body]
        assert body == hand, f"{site} is not on the right hand"
    markers = [g for g in range(model.ngeom) if model.geom_matid[g] == model.material("marker").id]
    assert len(markers) == 2
    for g in markers:
        assert model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE
        assert abs(model.geom_size[g][0] - 0.012) < 1e-9
        assert model.mat_emission[model.geom_matid[g]] > 0.5
        centres = [mujoco_pose(model, data, s)[0] for s in (site_a, site_b)]
        assert min(np.linalg.norm(data.geom_xpos[g] - c) for c in centres) < 1e-9


def test_gripper_holds_a_7cm_ball(model: mujoco.MjModel, spec_toml: dict) -> None:
    spec = mujoco.MjSpec.from_file(str(ATLAS_XML))
    spec.delete(spec.joint("pelvis_free"))  # pelvis welded where it stands
    ball = spec.worldbody.add_body(name="ball")
    ball.add_freejoint()
    ball.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.035, 0, 0], mass=0.1,
                  friction=[1.0, 0.01, 0.001], condim=4)
    scene = spec.compile()
    data = mujoco.MjData(scene)
    key = model.key("reach")
    nq_robot = model.nq - 7
    data.qpos[:nq_robot] = key.qpos[7:]
    data.ctrl[:] = key.ctrl
    mujoco.mj_kinematics(scene, data)
    tcp_id = scene.site(spec_toml["tcp_site"]).id
    data.qpos[nq_robot : nq_robot + 3] = data.site_xpos[tcp_id]
    data.qpos[nq_robot + 3 : nq_robot + 7] = (1, 0, 0, 0)
    gripper = scene.actuator(spec_toml["gripper_actuator"]).id
    data.ctrl[gripper] = spec_toml["gripper_closed_rad"]
    gravity = scene.opt.gravity.copy()
    scene.opt.gravity[:] = 0.0  # close first, then let go
    for _ in range(250):
        mujoco.mj_step(scene, data)
    ball_id = scene.body("ball").id
    ball_closed = data.xpos[ball_id] - data.site_xpos[tcp_id]
    scene.opt.gravity[:] = gravity
    for _ in range(750):
        mujoco.mj_step(scene, data)
    ball_held = data.xpos[ball_id] - data.site_xpos[tcp_id]
    # The hooks pull the ball against the palm (an enveloping grasp), then gravity must not move it.
    assert np.linalg.norm(ball_held) < 0.06, f"ball left the hand: {ball_held}"
    assert np.linalg.norm(ball_held - ball_closed) < 0.01, "the ball slipped under gravity"
    fingers = [data.qpos[scene.jnt_qposadr[scene.joint(j).id]] for j in spec_toml["gripper_joints"]]
    assert all(0.05 < q < 0.9 * spec_toml["gripper_closed_rad"] for q in fingers), fingers


def look_at(eye: np.ndarray, target: np.ndarray) -> list[float]:
    """MuJoCo camera xyaxes looking from `eye` at `target` with world +z up."""
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    return [*right, *np.cross(right, forward)]


def project(model: mujoco.MjModel, data: mujoco.MjData, cam: int, point: np.ndarray) -> np.ndarray:
    """Pixel (u, v) of a world point in a square-pixel MuJoCo camera; (0, 0) = top-left centre."""
    width, height = model.cam_resolution[cam]
    local = data.cam_xmat[cam].reshape(3, 3).T @ (point - data.cam_xpos[cam])
    x, y, z = local[0], -local[1], -local[2]  # optical frame: x right, y down, z forward
    assert z > 0
    f = (height / 2) / np.tan(np.radians(model.cam_fovy[cam]) / 2)
    return np.array([f * x / z + width / 2 - 0.5, f * y / z + height / 2 - 0.5])


def test_fingertip_markers_visible_from_head_cameras(spec_toml: dict) -> None:
    spec = mujoco.MjSpec.from_file(str(ATLAS_XML))
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[10, 10, 0.1],
                            rgba=[0.45, 0.5, 0.55, 1])
    spec.worldbody.add_light(pos=[1.0, -0.5, 3.0], dir=[-0.3, 0.15, -1.0], castshadow=False)
    eye, target = np.array([2.0, -1.6, 1.7]), np.array([0.3, -0.1, 1.0])
    spec.worldbody.add_camera(name="third_person", pos=eye, xyaxes=look_at(eye, target), fovy=50)
    scene = spec.compile()
    data = mujoco.MjData(scene)
    mujoco.mj_resetDataKeyframe(scene, data, scene.key("reach").id)
    mujoco.mj_forward(scene, data)
    width, height = IMAGE_SIZE
    cameras = spec_toml["cameras"]
    with mujoco.Renderer(scene, height, width) as renderer:
        for side in ("left", "right"):
            cam = scene.camera(cameras[side]).id
            renderer.update_scene(data, cam)
            rgb = renderer.render()
            cv2.imwrite(str(PNG_DIR / f"atlas_head_{side}.png"), rgb[:, :, ::-1])
            r, g, b = (rgb[..., i].astype(int) for i in range(3))
            yellow = (r > 180) & (g > 150) & (b < 90)
            for site in spec_toml["fingertip_sites"]:
                u, v = project(scene, data, cam, data.site_xpos[scene.site(site).id])
                assert 20 < u < width - 20 and 20 < v < height - 20, (side, site, u, v)
                iu, iv = round(u), round(v)
                window = yellow[iv - 12 : iv + 13, iu - 12 : iu + 13]
                assert window.sum() > 30, f"{site} marker not seen by the {side} camera"
                vs, us = np.nonzero(window)
                centroid = np.array([us.mean() + iu - 12, vs.mean() + iv - 12])
                assert np.linalg.norm(centroid - (u, v)) < 3.0, (side, site, centroid, (u, v))
        renderer.update_scene(data, "third_person")
        cv2.imwrite(str(PNG_DIR / "atlas_third_person.png"), renderer.render()[:, :, ::-1])
