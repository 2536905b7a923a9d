"""`TargetFollower` on Atlas's swaying head cameras, against the sim's truth.

Real MuJoCo physics and rendering (mono8, as the head delivers), the real detector: the
walk of `atlas-walk` ends, the user clicks the ball's marker, and the body keeps
swaying while the arm holds still away from the ball. The marker moves in the images
(the pelvis sway is in no joint state); the followed click must move with it.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from qpservo.camera import PinholeCamera
from qpservo.config import ControllerConfig
from qpservo.control.controller import Controller, StereoTarget
from qpservo.control.features import camera_pose_world
from qpservo.perception.gripper import GripperDetection, detect_gripper, detector_params
from qpservo.robot import RobotModel, RobotSpec
from qpservo.service.following import TRACK_CLEAN_SCORE
from qpservo.service.target_follower import TargetFollower
from qpservo_sim.kinematic import START_Q, stereo_cameras
from qpservo_sim.world import World

DT_S = 1.0 / 30.0
FRAMES = 90


def _marker_px(world: World) -> np.ndarray:
    px = world.truth()["objects"]["ball"]["marker_px"]
    return np.array([px["left"], px["right"]], float)


def test_followed_click_stays_on_the_ball_while_the_body_sways() -> None:
    world = World("atlas-walk", seed=1)
    spec = RobotSpec.load("atlas")
    robot = RobotModel(spec)
    params = detector_params(spec.extra.get("perception"))
    try:
        assert world.motion is not None
        while world.time_s < world.motion.spec.walk_end_s + 1.5:  # the sway has faded in
            world.step_frame(DT_S)
        click = _marker_px(world)
        follower = TargetFollower(robot, world.camera_models(), world.camera_images(),
                                  [tuple(p) for p in click], TRACK_CLEAN_SCORE)
        errors, motion = [], []
        for _ in range(FRAMES):
            world.step_frame(DT_S)
            images = world.camera_images()
            state = world.joint_state()
            robot.set_joint_positions(state["name"], state["position"])
            tracked = follower.update(images, [detect_gripper(img, params=params) for img in images])
            assert tracked is not None, "the ball is in plain view: never lost"
            truth = _marker_px(world)
            errors.append(np.linalg.norm(np.array(tracked) - truth, axis=1))
            motion.append(np.linalg.norm(truth - click, axis=1))
    finally:
        world.close()
    worst_px, moved_px = max(map(np.max, errors)), max(map(np.max, motion))
    print(f"\nfollowed click: max error {worst_px:.2f} px, ball moved up to {moved_px:.2f} px")
    assert moved_px >= 1.0, "the sway must move the ball in the images for this to test anything"
    assert worst_px <= 0.5, (worst_px, moved_px)


def _measured_px(robot: RobotModel, camera: PinholeCamera, P_w: np.ndarray) -> np.ndarray:
    p_wc, R_wc = camera_pose_world(robot, camera)
    return camera.distort_pixels(camera.project(R_wc.T @ (P_w - p_wc)))[0]


def test_an_anchored_target_is_undistorted_exactly_once() -> None:
    """Distorting cameras (k1 = -0.25) carried by the Panda's link1: the click is the
    measured pixel of the fingertip centre P; once anchored, joint 1 turns the cameras and
    the followed pixel must stay the measured pixel of P, and the controller's target its
    ideal pixel. Undistorting twice (or never) puts it ~10 px off."""
    spec = RobotSpec.load("panda")
    robot = RobotModel(spec)
    robot.set_controlled_positions(START_Q)
    p_l1, R_l1 = robot.frame_pose("link1")
    T_w_l1 = np.eye(4)
    T_w_l1[:3, :3], T_w_l1[:3, 3] = R_l1, p_l1
    D = np.array([-0.25, 0.08, 0.001, -0.001, 0.0])
    cameras = tuple(dataclasses.replace(cam, D=D, parent_frame="link1",
                                        T_parent_cam=np.linalg.inv(T_w_l1) @ cam.T_parent_cam)
                    for cam in stereo_cameras())
    P_w = np.mean([robot.site_position(s) for s in spec.fingertip_sites], axis=0)
    clicks = [_measured_px(robot, cam, P_w) for cam in cameras]
    rng = np.random.default_rng(0)
    images = [rng.integers(0, 255, (cam.height, cam.width, 3), dtype=np.uint8) for cam in cameras]
    follower = TargetFollower(robot, cameras, images, [tuple(c) for c in clicks], TRACK_CLEAN_SCORE)
    near = [GripperDetection(True, np.array([c - 5.0, c + 5.0]), c + 3.0, 0.0, 5.0, 1.0) for c in clicks]
    assert np.allclose(follower.update(images, near), clicks, atol=1e-6)  # anchored where clicked
    robot.set_controlled_positions(START_Q + np.array([0.15, 0, 0, 0, 0, 0, 0]))
    expected = [_measured_px(robot, cam, P_w) for cam in cameras]
    assert min(np.linalg.norm(e - c) for e, c in zip(expected, clicks, strict=True)) > 15.0  # the cameras moved
    followed = follower.update(images, near)
    assert followed is not None
    assert np.allclose(followed, expected, atol=1e-3)
    controller = Controller(robot, cameras, ControllerConfig())
    controller.set_target(StereoTarget(tuple(clicks[0]), tuple(clicks[1])))
    controller.retarget(tuple(followed[0]), tuple(followed[1]))
    ideal = [cam.undistort_pixels(e)[0] for cam, e in zip(cameras, expected, strict=True)]
    assert controller._target_s is not None
    assert np.allclose(controller._target_s, np.concatenate(ideal), atol=1e-3)


def test_distort_pixels_inverts_undistort_pixels() -> None:
    camera = dataclasses.replace(stereo_cameras()[0], D=np.array([-0.25, 0.08, 0.001, -0.001, 0.0]))
    measured = np.array([[10.0, 20.0], [320.0, 240.0], [600.0, 450.0]])
    ideal = camera.undistort_pixels(measured)
    assert np.max(np.linalg.norm(ideal - measured, axis=1)) > 10.0
    assert np.allclose(camera.distort_pixels(ideal), measured, atol=0.02)  # undistortPoints iterates 5 times
