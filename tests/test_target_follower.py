"""`TargetFollower` on Atlas's swaying head cameras, against the sim's truth.

Real MuJoCo physics and rendering (mono8, as the head delivers), the real detector: the
walk of `atlas-walk` ends, the user clicks the ball's marker, and the body keeps
swaying while the arm holds still away from the ball. The marker moves in the images
(the pelvis sway is in no joint state); the followed click must move with it.
"""

from __future__ import annotations

import numpy as np

from qpservo.perception.gripper import detect_gripper, detector_params
from qpservo.robot import RobotModel, RobotSpec
from qpservo.service.following import TRACK_CLEAN_SCORE
from qpservo.service.target_follower import TargetFollower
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
