"""The arm's velocity servo: joint velocity or acceleration commands to position-servo targets.

Arm joints follow velocity commands through the robot's position servos: every
physics step the reference integrates the clipped command,

    q_ref <- clip(q_ref + clip(qdot_cmd, -qdot_max, qdot_max) dt, q_min, q_max),

and the servo target is `q_ref + (kv / kp) qdot_ref`, which cancels the servo's
velocity damping, so `kp (q_ref - q) + kv (qdot_ref - qdot)` tracks the command
(MuJoCo's position actuator: gain `kp`, bias `-kp q - kv qdot`, so `kv / kp =
-biasprm[2] / gainprm[0]`). Holding still freezes `q_ref`. Gravity is compensated
by the model (`gravcomp`).

Acceleration commands integrate into the velocity command each step,

    qdot_cmd <- clip(qdot_cmd + qddot_cmd dt_a, -qdot_max, qdot_max),

for the duration the command is given for (`dt_a` is the step, the last one cut
short), then the velocity holds. A bounded duration (the node gives one frame period)
makes each command change the velocity by exactly `qddot duration_s`, the
controller's `v - v_prev`; else a command applied a little longer than the controller
assumed (whole physics steps, a late successor) leaves a velocity residue and the arm
drifts.

Commands name their joints: any subset of the controlled joints, each once, finite
values; joints not named get 0.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from qpservo.errors import InvalidInputError, RobotModelError
from qpservo_sim.model_lookup import joint, joint_actuator


class ArmServo:
    """The velocity servo of the controlled joints `joints` of a scene's model.

    Args:
        qdot_max: velocity limits [rad/s], `joints` order.
        scene: the scene's name, for the errors.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, joints: tuple[str, ...],
                 qdot_max: np.ndarray, scene: str) -> None:
        self.joints = joints
        self._data = data
        self._qadr = np.array([joint(model, n, scene).qposadr[0] for n in joints])
        self._dofadr = np.array([joint(model, n, scene).dofadr[0] for n in joints])
        ranges = np.array([joint(model, n, scene).range for n in joints])
        self.q_min, self.q_max = ranges[:, 0], ranges[:, 1]
        self.qdot_max = qdot_max
        self._act = np.array([self._actuator(model, n, scene) for n in joints])
        kp = model.actuator_gainprm[self._act, 0]
        self._kv_over_kp = -model.actuator_biasprm[self._act, 2] / kp
        self._q_ref = np.zeros(len(joints))
        self._qdot_cmd = np.zeros(len(joints))
        self._qddot_cmd: np.ndarray | None = None
        self._qddot_left_s = math.inf

    @staticmethod
    def _actuator(model: mujoco.MjModel, name: str, scene: str) -> int:
        act = joint_actuator(model, name, scene)
        if act is None:
            raise RobotModelError(f"no actuator drives joint {name!r}")
        return act

    def q_rad(self) -> np.ndarray:
        """The arm's joint positions now [rad] (a copy)."""
        return self._data.qpos[self._qadr].copy()

    def place(self, q_rad: Sequence[float] | np.ndarray) -> None:
        """Put the arm at `q_rad` (clipped to the joint ranges), at rest, holding there.
        The caller runs `mj_forward`."""
        q = np.asarray(q_rad, dtype=float)
        if q.shape != (len(self.joints),) or not np.all(np.isfinite(q)):
            raise InvalidInputError(f"arm q must be {len(self.joints)} finite values for {list(self.joints)}")
        q = np.clip(q, self.q_min, self.q_max)
        self._data.qpos[self._qadr] = q
        self._data.qvel[self._dofadr] = 0.0
        self._q_ref = q.copy()
        self.hold()
        self._data.ctrl[self._act] = q

    def hold(self) -> None:
        """Stop: zero velocity command, the servo reference frozen where it is."""
        self._qdot_cmd = np.zeros(len(self.joints))
        self._qddot_cmd = None

    def command_velocity(self, names: Sequence[str], qdot_rad_s: Sequence[float]) -> None:
        """Joint velocities [rad/s] (joints not named: 0), until the next command."""
        self._qdot_cmd = self._order(names, qdot_rad_s, "velocity")
        self._qddot_cmd = None

    def command_acceleration(self, names: Sequence[str], qddot_rad_s2: Sequence[float],
                             duration_s: float | None) -> None:
        """Joint accelerations [rad/s^2] for `duration_s` of sim time (None: until the next
        command), then the velocity they reached holds."""
        self._qddot_cmd = self._order(names, qddot_rad_s2, "acceleration")
        self._qddot_left_s = math.inf if duration_s is None else float(duration_s)

    def step(self, dt_s: float) -> None:
        """Integrate the command over one physics step `dt_s` and set the servo targets."""
        if self._qddot_cmd is not None and self._qddot_left_s > 0.0:
            dt_a = min(dt_s, self._qddot_left_s)
            self._qddot_left_s -= dt_a
            self._qdot_cmd = np.clip(self._qdot_cmd + self._qddot_cmd * dt_a, -self.qdot_max, self.qdot_max)
        qdot = np.clip(self._qdot_cmd, -self.qdot_max, self.qdot_max)
        q_ref = np.clip(self._q_ref + qdot * dt_s, self.q_min, self.q_max)
        qdot_ref = (q_ref - self._q_ref) / dt_s
        self._q_ref = q_ref
        self._data.ctrl[self._act] = q_ref + self._kv_over_kp * qdot_ref

    def _order(self, names: Sequence[str], values: Sequence[float], what: str) -> np.ndarray:
        """`values` by `names` in controlled-joint order, 0 where not named."""
        if len(names) != len(values):
            raise InvalidInputError(f"{len(names)} joint names but {len(values)} {what} values")
        if len(set(names)) != len(names):
            raise InvalidInputError(f"joint names repeat: {list(names)}")
        out = np.zeros(len(self.joints))
        for name, value in zip(names, values, strict=True):
            if name not in self.joints:
                raise InvalidInputError(f"unknown joint {name!r}; controlled joints are {list(self.joints)}")
            if not math.isfinite(value):
                raise InvalidInputError(f"{what} of {name} must be finite, got {value}")
            out[self.joints.index(name)] = value
        return out
