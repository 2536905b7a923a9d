"""The simulated world: MuJoCo physics and stereo rendering of one scene, no transport.

A World compiles its scene to an `MjModel` with its `MjData` and composes the parts
that act on them, one file each (the math is in their docstrings):

    arm_servo       the arm's velocity/acceleration servo (the `q_ref` integration)
    gripper_servo   `open` / `close` at the hand's speed
    body_posture    the other joints at the start posture, the `[motion]` script
    stereo_rig      the true cameras, their poses now, projection, the images
    truth           the `sim/truth` dict

A `Perturbation` (`--perturb`) makes it a world that is not the controller's model: the
robot's links lengthened in the sim's copy of the model and the encoder zeros off
(`kinematic_errors`), the true lenses distorted and the images degraded (`stereo_rig`);
what is published about it (camera info, joint state, transport) the node perturbs.

Each physics step of `step_frame` sets the arm's and the gripper's servo targets,
then the scripted body, then steps MuJoCo.

The joint state reports every joint of the robot (names without a `/`: attached
snippets are prefixed): the controlled joints, the gripper joints, then the rest in
model order. The base pose is not a joint: it is not reported.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from qpservo.camera import PinholeCamera
from qpservo_sim.arm_servo import ArmServo
from qpservo_sim.body_posture import BodyPosture
from qpservo_sim.gripper_servo import GripperServo
from qpservo_sim.image_noise import ImageDegradation
from qpservo_sim.kinematic_errors import joint_offsets, lengthen_links
from qpservo_sim.model_lookup import joint
from qpservo_sim.motion import BodyMotion, BodyPose
from qpservo_sim.perturbation import Perturbation
from qpservo_sim.scene import Scene, load_scene
from qpservo_sim.stereo_rig import StereoRig
from qpservo_sim.truth import ground_truth


class World:
    """Physics and rendering of one scene.

    Args:
        scene: a `Scene`, a built-in scene name (`ball-1`) or a scene TOML path.
        seed: seeds the scripted motion's end jitter and sway phases (if any), and the
            perturbation's draws unless its file gives a seed.
        perturbation: how the world differs from the controller's model (None: it does not).

    Attributes:
        stereo: the cameras (`StereoRig`): models, poses now, projection, images.
        perturbation: the world's `Perturbation`; `perturbation_seed` seeds its draws.
        joint_offsets_rad: the controlled joints' encoder zero errors [rad] (published, not true).
        link_changes_m: how much each robot body's offset was lengthened [m].
    """

    def __init__(self, scene: Scene | str | Path = "ball-1", seed: int = 0,
                 perturbation: Perturbation | None = None) -> None:
        self.scene = scene if isinstance(scene, Scene) else load_scene(scene)
        self.perturbation = perturbation or Perturbation()
        self.perturbation_seed = self.perturbation.seed_or(seed)
        kinematics = self.perturbation.kinematics
        spec = self.scene.build_spec()
        self.link_changes_m = lengthen_links(spec, kinematics.link_length_error_m,
                                             np.random.default_rng([self.perturbation_seed, 0x1146]))
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        robot, name = self.scene.robot, self.scene.name
        self.arm_joints: tuple[str, ...] = robot.controlled_joints
        self.motion = BodyMotion(self.scene.motion, seed) if self.scene.motion is not None else None
        self._body = BodyPosture(self.model, self.data, self.scene, self.motion)
        self.joint_names: tuple[str, ...] = robot.controlled_joints + robot.gripper_joints + self._body.joints
        self._qadr = np.array([joint(self.model, n, name).qposadr[0] for n in self.joint_names])
        self._dofadr = np.array([joint(self.model, n, name).dofadr[0] for n in self.joint_names])
        self._arm = ArmServo(self.model, self.data, self.arm_joints, np.array(robot.velocity_limits_rad_s), name)
        self.q_min, self.q_max = self._arm.q_min, self._arm.q_max
        self._gripper = GripperServo(self.model, self.data, self.scene)
        self.joint_offsets_rad = joint_offsets(len(self.arm_joints), kinematics.joint_offset_rad,
                                               np.random.default_rng([self.perturbation_seed, 0x0FF5]))
        self.stereo = StereoRig(self.model, self.data, self.scene.image_encoding, name,
                                self.perturbation.cameras.distortion_k1,
                                ImageDegradation(self.perturbation.images, self.perturbation_seed))
        self.object_names: tuple[str, ...] = tuple(o.name for o in self.scene.objects)
        self.reset()

    @property
    def timestep_s(self) -> float:
        """Physics step [s]."""
        return float(self.model.opt.timestep)

    @property
    def time_s(self) -> float:
        """Simulated time since reset [s]."""
        return float(self.data.time)

    # -- state ----------------------------------------------------------------------
    def reset(self) -> None:
        """Back to the scene's start: objects at their poses, arm at the start pose, holding."""
        mujoco.mj_resetData(self.model, self.data)
        q0 = self._arm.q_rad()
        for i, name in enumerate(self.arm_joints):
            q0[i] = self.scene.start_q.get(name, q0[i])
        self.set_arm_q(q0)
        self._gripper.reset(self.scene.start_gripper)
        self._body.reset()
        self._body.apply_motion(0.0)
        mujoco.mj_forward(self.model, self.data)

    def body_pose(self, t_s: float | None = None) -> BodyPose | None:
        """The scripted base pose and joint offsets at `t_s` (default now); None if unscripted."""
        if self.motion is None:
            return None
        return self.motion.pose(self.time_s if t_s is None else t_s)

    # -- commands -------------------------------------------------------------------
    def set_arm_q(self, q_rad: Sequence[float] | np.ndarray) -> None:
        """Place the arm at `q_rad` (controlled-joint order, clipped to the joint ranges),
        at rest, and hold it there."""
        self._arm.place(q_rad)
        mujoco.mj_forward(self.model, self.data)

    def hold(self) -> None:
        """Stop: zero velocity command, the servo reference frozen where it is."""
        self._arm.hold()

    def apply_velocity(self, names: Sequence[str], qdot_rad_s: Sequence[float]) -> None:
        """Command joint velocities [rad/s] (joints not named: 0), until the next command."""
        self._arm.command_velocity(names, qdot_rad_s)

    def apply_acceleration(self, names: Sequence[str], qddot_rad_s2: Sequence[float],
                           duration_s: float | None = None) -> None:
        """Command joint accelerations [rad/s^2], integrated into the velocity command for
        `duration_s` of sim time (None: until the next command), then the velocity holds."""
        self._arm.command_acceleration(names, qddot_rad_s2, duration_s)

    def set_gripper(self, action: str) -> None:
        """`open` or `close` the gripper, at the hand's speed (`GripperSpec.speed_per_s`)."""
        self._gripper.set(action)

    def step_frame(self, dt_s: float) -> None:
        """Advance the physics by `dt_s` (rounded to whole physics steps, at least one)."""
        dt = self.timestep_s
        for _ in range(max(1, round(dt_s / dt))):
            self._arm.step(dt)
            self._gripper.step(dt)
            self._body.apply_motion(self.time_s)
            mujoco.mj_step(self.model, self.data)
        if self.motion is not None:
            self._body.apply_motion(self.time_s)
            mujoco.mj_forward(self.model, self.data)

    # -- observations ---------------------------------------------------------------
    def joint_state(self) -> dict[str, Any]:
        """`{"stamp", "name", "position", "velocity"}` of every reported joint [s, rad, m]."""
        return {
            "stamp": self.time_s,
            "name": list(self.joint_names),
            "position": self.data.qpos[self._qadr].tolist(),
            "velocity": self.data.qvel[self._dofadr].tolist(),
        }

    def site_world(self, name: str) -> np.ndarray:
        """World position of a site [m]."""
        return self.data.site(name).xpos.copy()

    def truth(self) -> dict[str, Any]:
        """Ground truth, INTERFACE `sim/truth` without `seq` (`qpservo_sim.truth`)."""
        return ground_truth(self)

    def camera_models(self) -> tuple[PinholeCamera, PinholeCamera]:
        """The TRUE (left, right) cameras: intrinsics and optical-frame pose in the parent
        (`world`, or the body the camera is mounted on)."""
        return self.stereo.camera_models()

    def render_stereo(self) -> tuple[np.ndarray, np.ndarray]:
        """The (left, right) RGB images, (H, W, 3) uint8."""
        return self.stereo.render_stereo()

    def camera_images(self) -> tuple[np.ndarray, np.ndarray]:
        """The (left, right) images as the cameras deliver them: (H, W, 3) rgb8, or (H, W) mono8."""
        return self.stereo.images()

    def close(self) -> None:
        """Free the renderer's GL context."""
        self.stereo.close()
