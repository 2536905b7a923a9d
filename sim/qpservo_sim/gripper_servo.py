"""The gripper servo: `open` and `close` as a position servo on the finger opening.

The robot's hand (`qpservo.robot.GripperSpec`) gives the set-point of each action
and the hand's speed; the set-point moves toward its target by at most that speed
every physics step,

    ctrl <- ctrl + clip(target - ctrl, -speed dt, speed dt),

so the fingers close at the hand's speed rather than slam (`at_once`: the set-point
jumps, for a reset).
"""

from __future__ import annotations

import mujoco
import numpy as np

from qpservo.errors import InvalidInputError
from qpservo_sim.model_lookup import actuator_id, joint
from qpservo_sim.scene import Scene


class GripperServo:
    """The gripper actuator of `scene` (`[robot] gripper_actuator`; none: commands fail)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, scene: Scene) -> None:
        self._data = data
        self._scene_name = scene.name
        self._spec = scene.robot.gripper
        self._act = actuator_id(model, scene.gripper_actuator, scene.name) if scene.gripper_actuator else None
        self._finger_qadr = np.array([joint(model, n, scene.name).qposadr[0] for n in scene.robot.gripper_joints],
                                     dtype=int)
        self._target: float | None = None

    def reset(self, action: str) -> None:
        """Fingers and set-point at `action`'s opening at once (no actuator: fingers only)."""
        if self._act is not None:
            self.set(action, at_once=True)
        if self._spec is not None:
            self._data.qpos[self._finger_qadr] = self._spec.position(action)

    def set(self, action: str, at_once: bool = False) -> None:
        """Move toward `open` or `close` at the hand's speed (`at_once`: jump there)."""
        if self._act is None or self._spec is None:
            raise InvalidInputError(f"scene {self._scene_name} has no gripper actuator")
        self._target = self._spec.position(action)
        if at_once:
            self._data.ctrl[self._act] = self._target

    def step(self, dt_s: float) -> None:
        """Move the set-point toward its target by at most `speed dt_s`."""
        if self._act is None or self._target is None or self._spec is None:
            return
        ctrl = float(self._data.ctrl[self._act])
        step = self._spec.speed_per_s * dt_s
        self._data.ctrl[self._act] = ctrl + float(np.clip(self._target - ctrl, -step, step))
