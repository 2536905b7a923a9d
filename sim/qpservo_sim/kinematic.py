"""A rendering-free world for controller tests and benchmarks: the Panda model, two
eye-to-hand cameras like the paper's (about 1.7 m away, 0.3 m apart), commanded
velocities integrated exactly, fingertips "measured" by projecting the model."""

from __future__ import annotations

import numpy as np

from qpservo.camera import PinholeCamera, look_at
from qpservo.control.controller import Command, Observation
from qpservo.control.features import project_fingertips
from qpservo.robot import RobotModel, RobotSpec

START_Q = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])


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
    """Integrates commanded velocities exactly; measures fingertips by projecting the model."""

    def __init__(self, q0: np.ndarray = START_Q, cameras: tuple[PinholeCamera, PinholeCamera] | None = None) -> None:
        self.spec = RobotSpec.load("panda")
        self.truth = RobotModel(self.spec)
        self.cameras = cameras or stereo_cameras()
        self.names = self.spec.controlled_joints + self.spec.gripper_joints
        self.q = np.concatenate([q0, [0.04, 0.04]])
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
