"""The rest of the robot: every joint neither commanded nor a finger, and the scripted base.

These joints (the robot's hinge and slide joints without a `/`, attached snippets
being prefixed, beyond the controlled and gripper joints, in model order) start at
the scene's start posture and hold there on their servos (neck, other arm).

Scenes with a `[motion]` table drive the body kinematically (`qpservo_sim.motion`):
the base is a mocap body and the scripted joints (legs `_hpy`, `_kny`, `_aky`, and
the sway joints) are set before every physics step to the start posture plus the
script's offsets, with the velocity by differencing,

    q = q_start + dq(t),  qdot = (q(t + dt) - q(t)) / dt,

and their servos get the same reference.
"""

from __future__ import annotations

import mujoco

from qpservo.errors import RobotModelError
from qpservo_sim.model_lookup import joint, joint_actuator
from qpservo_sim.motion import BodyMotion
from qpservo_sim.scene import Scene

_HINGE_OR_SLIDE = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
_LEG_JOINTS = ("_hpy", "_kny", "_aky")


class BodyPosture:
    """The start posture and, if `motion` is given, the scripted body of `scene`.

    Attributes:
        joints: the joints this holds, in model order.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, scene: Scene,
                 motion: BodyMotion | None) -> None:
        self.model, self.data = model, data
        self.motion = motion
        robot = scene.robot
        first = robot.controlled_joints + robot.gripper_joints
        self.joints: tuple[str, ...] = tuple(
            name for i in range(model.njnt)
            if (name := model.joint(i).name) and "/" not in name and name not in first
            and int(model.jnt_type[i]) in _HINGE_OR_SLIDE
        )
        self._q_start = {n: v for n, v in scene.start_q.items() if n not in robot.controlled_joints}
        for name in self._q_start:
            if name not in self.joints:
                raise RobotModelError(f"scene {scene.name}: start joint {name!r} is not a joint "
                                      f"of {robot.name}; joints: {list(first + self.joints)}")
        self._act = {n: joint_actuator(model, n, scene.name) for n in self.joints}
        self._qadr = {n: joint(model, n, scene.name).qposadr[0] for n in self.joints}
        self._dofadr = {n: joint(model, n, scene.name).dofadr[0] for n in self.joints}
        self._scripted: tuple[str, ...] = ()
        if motion is not None:
            self._mocap = int(model.body(motion.spec.base_body).mocapid[0])
            self._scripted = tuple(n for n in self.joints
                                   if n.endswith(_LEG_JOINTS) or n in motion.spec.sway_joints_deg)

    def reset(self) -> None:
        """Every joint and its servo at the start posture (0 where the scene gives none)."""
        for name in self.joints:
            value = self._q_start.get(name, 0.0)
            self.data.qpos[self._qadr[name]] = value
            act = self._act[name]
            if act is not None:
                self.data.ctrl[act] = value

    def apply_motion(self, t_s: float) -> None:
        """Set the base and the scripted joints to the script at `t_s` (none: nothing)."""
        if self.motion is None:
            return
        dt_s = float(self.model.opt.timestep)
        now, ahead = self.motion.pose(t_s), self.motion.pose(t_s + dt_s)
        self.data.mocap_pos[self._mocap] = now.base_pos
        self.data.mocap_quat[self._mocap] = now.base_quat
        for name in self._scripted:
            q = self._q_start.get(name, 0.0) + now.joint_offsets_rad.get(name, 0.0)
            q_ahead = self._q_start.get(name, 0.0) + ahead.joint_offsets_rad.get(name, 0.0)
            self.data.qpos[self._qadr[name]] = q
            self.data.qvel[self._dofadr[name]] = (q_ahead - q) / dt_s
            act = self._act[name]
            if act is not None:
                self.data.ctrl[act] = q
