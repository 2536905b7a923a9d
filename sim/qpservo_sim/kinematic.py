"""A rendering-free world for controller tests and benchmarks: a robot model, two cameras,
commanded velocities integrated exactly, fingertips "measured" by projecting the model.

`KinematicWorld()` is the Panda with two eye-to-hand cameras like the paper's (about
1.7 m away, 0.3 m apart); `atlas_world()` is Atlas in its `reach` keyframe with the
MultiSense pair on its head (the MJCF's cameras), the body still."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from qpservo.camera import PinholeCamera, look_at
from qpservo.control.controller import Command, Observation
from qpservo.control.features import project_fingertips
from qpservo.robot import RobotModel, RobotSpec
from qpservo_sim.stereo_rig import mjcf_camera_model

START_Q = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])
PANDA_FINGERS = {"finger_joint1": 0.04, "finger_joint2": 0.04}
ATLAS_CAMERAS = ("multisense_left", "multisense_right")


def stereo_cameras(baseline_m: float = 0.3, distance_m: float = 1.7) -> tuple[PinholeCamera, PinholeCamera]:
    """Left and right cameras in front of the robot looking back at its workspace."""
    look = np.array([0.45, 0.0, 0.35])
    K = np.array([[550.0, 0.0, 319.5], [0.0, 550.0, 239.5], [0.0, 0.0, 1.0]])
    cams = []
    for side in (-1.0, 1.0):  # left camera is on the robot's -y side when facing it
        pos = look + np.array([distance_m, side * baseline_m / 2.0, 0.35])
        cams.append(PinholeCamera(640, 480, K, parent_frame="world", T_parent_cam=look_at(pos, look)))
    return cams[0], cams[1]


class KinematicWorld:
    """Integrates commanded velocities exactly; measures fingertips by projecting the model.

    Args:
        q0: the controlled joints' start (spec order).
        cameras: (left, right); default the Panda's `stereo_cameras()`.
        spec: the robot; default the Panda.
        still_joints: other joints reported at fixed positions (default the Panda's open fingers).
    """

    def __init__(self, q0: np.ndarray = START_Q, cameras: tuple[PinholeCamera, PinholeCamera] | None = None,
                 spec: RobotSpec | None = None, still_joints: Mapping[str, float] | None = None) -> None:
        self.spec = spec or RobotSpec.load("panda")
        self.truth = RobotModel(self.spec)
        self.cameras = cameras or stereo_cameras()
        still = dict(PANDA_FINGERS if still_joints is None else still_joints)
        self.names = self.spec.controlled_joints + tuple(still)
        self.q = np.concatenate([q0, list(still.values())])
        self.qdot = np.zeros_like(self.q)

    def observe(self) -> Observation:
        self.truth.set_joint_positions(self.names, self.q)
        fingertips = []
        for cam in self.cameras:
            px, _ = project_fingertips(self.truth, cam)
            fingertips.append(px if cam.contains(px).all() else None)
        return Observation(self.names, self.q.copy(), self.qdot.copy(), (fingertips[0], fingertips[1]))

    def apply(self, command: Command, dt_s: float) -> None:
        n = len(command.joint_names)
        self.qdot[:n] = command.velocity_rad_s
        self.q[:n] += command.velocity_rad_s * dt_s

    def tcp_px(self) -> list[np.ndarray]:
        """Model pixels of the fingertip centre feature in each camera."""
        self.truth.set_joint_positions(self.names, self.q)
        return [project_fingertips(self.truth, cam)[0].mean(axis=0) for cam in self.cameras]


def atlas_reach_q(spec: RobotSpec) -> dict[str, float]:
    """Every scalar joint of Atlas's `reach` keyframe (head down, right hand in view)."""
    robot = RobotModel(spec)
    key = robot.model.key("reach")
    return {name: float(key.qpos[robot.model.joint(name).qposadr[0]]) for name in robot.scalar_joints}


def atlas_world(q0: np.ndarray | None = None) -> KinematicWorld:
    """Atlas at `reach` (or its right arm at `q0`), the head cameras the MJCF's."""
    spec = RobotSpec.load("atlas")
    reach = atlas_reach_q(spec)
    model = RobotModel(spec).model
    cameras = (mjcf_camera_model(model, ATLAS_CAMERAS[0]), mjcf_camera_model(model, ATLAS_CAMERAS[1]))
    arm = np.array([reach[j] for j in spec.controlled_joints]) if q0 is None else q0
    still = {j: q for j, q in reach.items() if j not in spec.controlled_joints}
    return KinematicWorld(arm, cameras, spec, still)
