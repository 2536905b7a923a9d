"""The simulated world: MuJoCo physics and stereo rendering of one scene, no transport.

Arm joints follow velocity commands through the robot's position servos: every
physics step the reference integrates the clipped command,

    q_ref <- clip(q_ref + clip(qdot_cmd, -qdot_max, qdot_max) dt, q_min, q_max),

and the servo target is `q_ref + (kv / kp) qdot_ref`, which cancels the servo's
velocity damping, so `kp (q_ref - q) + kv (qdot_ref - qdot)` tracks the command.
Holding still freezes `q_ref`. Gravity is compensated by the model (`gravcomp`).
Acceleration commands integrate into the velocity command each step, for the duration
the command is given for (the node: one frame period), then the velocity holds.

Scenes with a `[motion]` table drive the rest of the robot kinematically
(`qpservo_sim.motion`): the base is a mocap body and the scripted joints (legs, back)
are set, position and velocity, before every physics step, to the start posture plus
the script's offsets; their servos get the same reference. Start-posture joints that
are neither controlled nor scripted (neck, other arm) hold there on their servos.

The joint state reports every joint of the robot (names without a `/`: attached
snippets are prefixed): the controlled joints, the gripper joints, then the rest in
model order. The base pose is not a joint: it is not reported.

Cameras: MuJoCo cameras look along -z with y up; the optical frame (x right, y
down, z forward) is that frame turned by pi about x. Intrinsics from the vertical
field of view: fx = fy = (h / 2) / tan(fovy / 2), cx = (w - 1) / 2, cy = (h - 1) / 2
(pixel centres at integers, OpenCV).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import cv2
import mujoco
import numpy as np

from qpservo.camera import PinholeCamera
from qpservo.errors import InvalidCameraError, InvalidInputError, RobotModelError
from qpservo_sim.motion import BodyMotion, BodyPose
from qpservo_sim.scene import MARKER_SITE, OBJECT_BODY, Scene, load_scene

STEREO = ("left", "right")
R_MJCAM_OPTICAL = np.diag([1.0, -1.0, -1.0])
"""Optical frame axes in MuJoCo camera axes (a rotation by pi about x)."""


class World:
    """Physics and rendering of one scene.

    Args:
        scene: a `Scene`, a built-in scene name (`ball-1`) or a scene TOML path.
        seed: seeds the scripted motion's end jitter and sway phases (if any).
    """

    def __init__(self, scene: Scene | str | Path = "ball-1", seed: int = 0) -> None:
        self.scene = scene if isinstance(scene, Scene) else load_scene(scene)
        self.model = self.scene.build_spec().compile()
        self.data = mujoco.MjData(self.model)
        robot = self.scene.robot
        self.arm_joints: tuple[str, ...] = robot.controlled_joints
        first = robot.controlled_joints + robot.gripper_joints
        others = tuple(
            name for i in range(self.model.njnt)
            if (name := self.model.joint(i).name) and "/" not in name and name not in first
            and int(self.model.jnt_type[i]) in (int(mujoco.mjtJoint.mjJNT_HINGE),
                                                 int(mujoco.mjtJoint.mjJNT_SLIDE))
        )
        self.joint_names: tuple[str, ...] = first + others
        self.motion = BodyMotion(self.scene.motion, seed) if self.scene.motion is not None else None
        self._posture = {n: v for n, v in self.scene.start_q.items() if n not in self.arm_joints}
        for name in self._posture:
            if name not in others:
                raise RobotModelError(f"scene {self.scene.name}: start joint {name!r} is not a joint "
                                      f"of {robot.name}; joints: {list(self.joint_names)}")
        self._posture_act = {n: self._joint_actuator(n) for n in others}
        self._scripted: tuple[str, ...] = ()
        if self.motion is not None:
            script = self.motion.spec
            self._mocap = int(self.model.body(script.base_body).mocapid[0])
            self._scripted = tuple(n for n in others if n.endswith(("_hpy", "_kny", "_aky"))
                                   or n in script.sway_joints_deg)
        self._qadr = np.array([self._joint(n).qposadr[0] for n in self.joint_names])
        self._dofadr = np.array([self._joint(n).dofadr[0] for n in self.joint_names])
        n_arm = len(self.arm_joints)
        self._arm_qadr, self._arm_dofadr = self._qadr[:n_arm], self._dofadr[:n_arm]
        ranges = np.array([self._joint(n).range for n in self.arm_joints])
        self.q_min, self.q_max = ranges[:, 0], ranges[:, 1]
        self.qdot_max = np.array(robot.velocity_limits_rad_s)
        self._arm_act = np.array([self._arm_actuator(n) for n in self.arm_joints])
        kp = self.model.actuator_gainprm[self._arm_act, 0]
        self._kv_over_kp = -self.model.actuator_biasprm[self._arm_act, 2] / kp
        self._gripper_act = (self._actuator_id(self.scene.gripper_actuator)
                             if self.scene.gripper_actuator else None)
        self._gripper_target: float | None = None
        for cam in STEREO:
            if mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, cam) < 0:
                raise RobotModelError(f"scene {self.scene.name} needs cameras {STEREO}")
        self.object_names: tuple[str, ...] = tuple(o.name for o in self.scene.objects)
        self._renderer: mujoco.Renderer | None = None
        self._q_ref = np.zeros(n_arm)
        self._qdot_cmd = np.zeros(n_arm)
        self._qddot_cmd: np.ndarray | None = None
        self._qddot_left_s = math.inf
        self.reset()

    # -- model look-ups -------------------------------------------------------------
    def _joint(self, name: str) -> Any:
        try:
            return self.model.joint(name)
        except KeyError as exc:
            raise RobotModelError(f"scene {self.scene.name} has no joint {name!r}") from exc

    def _actuator_id(self, name: str) -> int:
        act = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        if act < 0:
            raise RobotModelError(f"scene {self.scene.name} has no actuator {name!r}")
        return int(act)

    def _arm_actuator(self, joint: str) -> int:
        act = self._joint_actuator(joint)
        if act is None:
            raise RobotModelError(f"no actuator drives joint {joint!r}")
        return act

    def _joint_actuator(self, joint: str) -> int | None:
        jid = self._joint(joint).id
        for act in range(self.model.nu):
            if (self.model.actuator_trntype[act] == mujoco.mjtTrn.mjTRN_JOINT
                    and self.model.actuator_trnid[act, 0] == jid):
                return act
        return None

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
        q0 = self.data.qpos[self._arm_qadr].copy()
        for i, name in enumerate(self.arm_joints):
            q0[i] = self.scene.start_q.get(name, q0[i])
        self.set_arm_q(q0)
        if self._gripper_act is not None:
            self.set_gripper(self.scene.start_gripper, at_once=True)
        robot = self.scene.robot
        n_fingers = len(robot.gripper_joints)
        if robot.gripper is not None:
            opening = robot.gripper.position(self.scene.start_gripper)
            self.data.qpos[self._qadr[len(self.arm_joints):len(self.arm_joints) + n_fingers]] = opening
        for name in self.joint_names[len(self.arm_joints) + n_fingers:]:
            value = self._posture.get(name, 0.0)
            self.data.qpos[self._joint(name).qposadr[0]] = value
            act = self._posture_act[name]
            if act is not None:
                self.data.ctrl[act] = value
        self._apply_motion(0.0)
        mujoco.mj_forward(self.model, self.data)

    # -- the scripted body -----------------------------------------------------------
    def body_pose(self, t_s: float | None = None) -> BodyPose | None:
        """The scripted base pose and joint offsets at `t_s` (default now); None if unscripted."""
        if self.motion is None:
            return None
        return self.motion.pose(self.time_s if t_s is None else t_s)

    def _apply_motion(self, t_s: float) -> None:
        """Set the base and scripted joints to the script at `t_s` (velocity by differencing)."""
        if self.motion is None:
            return
        now, ahead = self.motion.pose(t_s), self.motion.pose(t_s + self.timestep_s)
        self.data.mocap_pos[self._mocap] = now.base_pos
        self.data.mocap_quat[self._mocap] = now.base_quat
        for name in self._scripted:
            joint = self._joint(name)
            q = self._posture.get(name, 0.0) + now.joint_offsets_rad.get(name, 0.0)
            q_ahead = self._posture.get(name, 0.0) + ahead.joint_offsets_rad.get(name, 0.0)
            self.data.qpos[joint.qposadr[0]] = q
            self.data.qvel[joint.dofadr[0]] = (q_ahead - q) / self.timestep_s
            act = self._posture_act[name]
            if act is not None:
                self.data.ctrl[act] = q

    def set_arm_q(self, q_rad: Sequence[float] | np.ndarray) -> None:
        """Place the arm at `q_rad` (controlled-joint order, clipped to the joint ranges),
        at rest, and hold it there."""
        q = np.asarray(q_rad, dtype=float)
        if q.shape != (len(self.arm_joints),) or not np.all(np.isfinite(q)):
            raise InvalidInputError(
                f"arm q must be {len(self.arm_joints)} finite values for {list(self.arm_joints)}"
            )
        q = np.clip(q, self.q_min, self.q_max)
        self.data.qpos[self._arm_qadr] = q
        self.data.qvel[self._arm_dofadr] = 0.0
        self._q_ref = q.copy()
        self.hold()
        self.data.ctrl[self._arm_act] = q
        mujoco.mj_forward(self.model, self.data)

    def hold(self) -> None:
        """Stop: zero velocity command, the servo reference frozen where it is."""
        self._qdot_cmd = np.zeros(len(self.arm_joints))
        self._qddot_cmd = None

    def _order(self, names: Sequence[str], values: Sequence[float], what: str) -> np.ndarray:
        if len(names) != len(values):
            raise InvalidInputError(f"{len(names)} joint names but {len(values)} {what} values")
        if len(set(names)) != len(names):
            raise InvalidInputError(f"joint names repeat: {list(names)}")
        out = np.zeros(len(self.arm_joints))
        for name, value in zip(names, values, strict=True):
            if name not in self.arm_joints:
                raise InvalidInputError(
                    f"unknown joint {name!r}; controlled joints are {list(self.arm_joints)}"
                )
            if not math.isfinite(value):
                raise InvalidInputError(f"{what} of {name} must be finite, got {value}")
            out[self.arm_joints.index(name)] = value
        return out

    def apply_velocity(self, names: Sequence[str], qdot_rad_s: Sequence[float]) -> None:
        """Command joint velocities [rad/s] (joints not named: 0), until the next command."""
        self._qdot_cmd = self._order(names, qdot_rad_s, "velocity")
        self._qddot_cmd = None

    def apply_acceleration(self, names: Sequence[str], qddot_rad_s2: Sequence[float],
                           duration_s: float | None = None) -> None:
        """Command joint accelerations [rad/s^2], integrated into the velocity command for
        `duration_s` of sim time (None: until the next command), then the velocity holds.

        A bounded duration (the node passes one frame period) makes each command change
        the velocity by exactly `qddot duration_s`, the controller's `v - v_prev`; else a
        command applied a little longer than the controller assumed (whole physics steps,
        a late successor) leaves a velocity residue and the arm drifts.
        """
        self._qddot_cmd = self._order(names, qddot_rad_s2, "acceleration")
        self._qddot_left_s = math.inf if duration_s is None else float(duration_s)

    def set_gripper(self, action: str, at_once: bool = False) -> None:
        """`open` or `close` the gripper: a position servo on the finger opening whose
        set-point moves at the hand's speed (`GripperSpec.speed_per_s`; `at_once`: jumps)."""
        gripper = self.scene.robot.gripper
        if self._gripper_act is None or gripper is None:
            raise InvalidInputError(f"scene {self.scene.name} has no gripper actuator")
        self._gripper_target = gripper.position(action)
        if at_once:
            self.data.ctrl[self._gripper_act] = self._gripper_target

    def _move_gripper(self, dt_s: float) -> None:
        """Move the gripper set-point toward its target by at most `speed dt`."""
        gripper = self.scene.robot.gripper
        if self._gripper_act is None or self._gripper_target is None or gripper is None:
            return
        ctrl = float(self.data.ctrl[self._gripper_act])
        step = gripper.speed_per_s * dt_s
        self.data.ctrl[self._gripper_act] = ctrl + float(np.clip(self._gripper_target - ctrl, -step, step))

    def step_frame(self, dt_s: float) -> None:
        """Advance the physics by `dt_s` (rounded to whole physics steps, at least one)."""
        dt = self.timestep_s
        for _ in range(max(1, round(dt_s / dt))):
            if self._qddot_cmd is not None and self._qddot_left_s > 0.0:
                dt_a = min(dt, self._qddot_left_s)
                self._qddot_left_s -= dt_a
                self._qdot_cmd = np.clip(self._qdot_cmd + self._qddot_cmd * dt_a,
                                         -self.qdot_max, self.qdot_max)
            qdot = np.clip(self._qdot_cmd, -self.qdot_max, self.qdot_max)
            q_ref = np.clip(self._q_ref + qdot * dt, self.q_min, self.q_max)
            qdot_ref = (q_ref - self._q_ref) / dt
            self._q_ref = q_ref
            self.data.ctrl[self._arm_act] = q_ref + self._kv_over_kp * qdot_ref
            self._move_gripper(dt)
            self._apply_motion(self.time_s)
            mujoco.mj_step(self.model, self.data)
        if self.motion is not None:
            self._apply_motion(self.time_s)
            mujoco.mj_forward(self.model, self.data)

    # -- observations ---------------------------------------------------------------
    def joint_state(self) -> dict[str, Any]:
        """`{"stamp", "name", "position", "velocity"}` of arm and finger joints [s, rad, m]."""
        return {
            "stamp": self.time_s,
            "name": list(self.joint_names),
            "position": self.data.qpos[self._qadr].tolist(),
            "velocity": self.data.qvel[self._dofadr].tolist(),
        }

    def camera_models(self) -> tuple[PinholeCamera, PinholeCamera]:
        """The TRUE (left, right) cameras: intrinsics and optical-frame pose in the parent
        (`world`, or the body the camera is mounted on)."""
        left, right = (self._camera_model(name) for name in STEREO)
        return left, right

    def _camera_model(self, name: str) -> PinholeCamera:
        cam = self.model.camera(name)
        width, height = (int(v) for v in self.model.cam_resolution[cam.id])
        fy = (height / 2.0) / math.tan(math.radians(float(cam.fovy[0])) / 2.0)
        K = np.array([[fy, 0.0, (width - 1) / 2.0], [0.0, fy, (height - 1) / 2.0], [0, 0, 1]])
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, cam.quat)
        T = np.eye(4)
        T[:3, :3] = R.reshape(3, 3) @ R_MJCAM_OPTICAL
        T[:3, 3] = cam.pos
        body = int(cam.bodyid[0])
        parent = "world" if body == 0 else self.model.body(body).name
        return PinholeCamera(width, height, K, parent_frame=parent, T_parent_cam=T)

    def T_world_cam(self, name: str) -> np.ndarray:
        """Pose of camera `name`'s optical frame in the world, now [m]."""
        cam = self.data.camera(name)
        T = np.eye(4)
        T[:3, :3] = cam.xmat.reshape(3, 3) @ R_MJCAM_OPTICAL
        T[:3, 3] = cam.xpos
        return T

    def project(self, p_world: np.ndarray) -> dict[str, list[float]]:
        """True pixels of a world point in each camera that sees it in front (else omitted)."""
        out = {}
        for name, model in zip(STEREO, self.camera_models(), strict=True):
            T = self.T_world_cam(name)
            p_cam = T[:3, :3].T @ (np.asarray(p_world) - T[:3, 3])
            try:
                out[name] = model.project(p_cam).tolist()
            except InvalidCameraError:
                continue
        return out

    def site_world(self, name: str) -> np.ndarray:
        """World position of a site [m]."""
        return self.data.site(name).xpos.copy()

    def truth(self) -> dict[str, Any]:
        """Ground truth (INTERFACE `sim/truth` without `seq`): q, TCP, object markers, and
        (extensions) the fingertip marker sites, `fingertips: {site: {world, px}}`, and for a
        scripted body `body: {phase, walk_end_s, base_pos, base_quat}` (phase `waiting`,
        `walking` or `standing`)."""
        tcp = self.site_world(self.scene.robot.tcp_site)
        fingertips = {}
        for site in self.scene.robot.fingertip_sites:
            p_world = self.site_world(site)
            fingertips[site] = {"world": p_world.tolist(), "px": self.project(p_world)}
        objects = {}
        for name in self.object_names:
            marker = self.site_world(f"{name}/{MARKER_SITE}")
            objects[name] = {
                "pos": self.data.body(f"{name}/{OBJECT_BODY}").xpos.tolist(),
                "marker_world": marker.tolist(),
                "marker_px": self.project(marker),
            }
        extra: dict[str, Any] = {}
        pose = self.body_pose()
        if pose is not None and self.motion is not None:
            extra["body"] = {"phase": pose.phase, "walk_end_s": self.motion.spec.walk_end_s,
                             "base_pos": pose.base_pos.tolist(), "base_quat": pose.base_quat.tolist()}
        return {
            **extra,
            "stamp": self.time_s,
            "q": self.data.qpos[self._qadr].tolist(),
            "tcp_world": tcp.tolist(),
            "tcp_px": self.project(tcp),
            "fingertips": fingertips,
            "objects": objects,
            "cameras": {name: {"T_world_camera": self.T_world_cam(name).tolist()} for name in STEREO},
        }

    def render(self, camera: str) -> np.ndarray:
        """RGB image (H, W, 3) uint8 of one camera."""
        if self._renderer is None:
            cam = self.model.camera(STEREO[0]).id
            width, height = (int(v) for v in self.model.cam_resolution[cam])
            self._renderer = mujoco.Renderer(self.model, height=height, width=width)
        self._renderer.update_scene(self.data, camera=camera)
        return np.asarray(self._renderer.render())

    def render_stereo(self) -> tuple[np.ndarray, np.ndarray]:
        """The (left, right) RGB images, (H, W, 3) uint8."""
        return self.render(STEREO[0]), self.render(STEREO[1])

    @property
    def image_encoding(self) -> str:
        """What the cameras deliver: `rgb8` or `mono8` (the scene's `[images] encoding`)."""
        return self.scene.image_encoding

    def camera_images(self) -> tuple[np.ndarray, np.ndarray]:
        """The (left, right) images as the cameras deliver them: (H, W, 3) rgb8, or (H, W)
        mono8 (BT.601 luma of the render, like a grayscale imager)."""
        left, right = self.render_stereo()
        if self.image_encoding == "mono8":
            return (cv2.cvtColor(left, cv2.COLOR_RGB2GRAY), cv2.cvtColor(right, cv2.COLOR_RGB2GRAY))
        return left, right

    def close(self) -> None:
        """Free the renderer's GL context."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
