"""Named look-ups in a compiled scene (`mujoco.MjModel`), failing with the scene's name.

A joint's actuator is the one whose transmission is that joint (`mjTRN_JOINT`,
`actuator_trnid[a, 0] == joint id`); the first such actuator in model order.
"""

from __future__ import annotations

from typing import Any

import mujoco

from qpservo.errors import RobotModelError


def joint(model: mujoco.MjModel, name: str, scene: str) -> Any:
    """The joint `name` of `scene`'s model (its `qposadr`, `dofadr`, `range`, `id`)."""
    try:
        return model.joint(name)
    except KeyError as exc:
        raise RobotModelError(f"scene {scene} has no joint {name!r}") from exc


def actuator_id(model: mujoco.MjModel, name: str, scene: str) -> int:
    """The index of actuator `name` in `scene`'s model."""
    act = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
    if act < 0:
        raise RobotModelError(f"scene {scene} has no actuator {name!r}")
    return int(act)


def joint_actuator(model: mujoco.MjModel, name: str, scene: str) -> int | None:
    """The index of the actuator driving joint `name`; None if no actuator does."""
    jid = joint(model, name, scene).id
    for act in range(model.nu):
        if model.actuator_trntype[act] == mujoco.mjtTrn.mjTRN_JOINT and model.actuator_trnid[act, 0] == jid:
            return act
    return None
