"""Test helper: world poses of MuJoCo bodies and sites, for the kinematics oracles."""

from __future__ import annotations

import mujoco
import numpy as np


def mujoco_pose(model: mujoco.MjModel, data: mujoco.MjData, frame: str) -> tuple[np.ndarray, np.ndarray]:
    """World position (3,) and rotation (3, 3) of a site or, failing that, a body."""
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, frame)
    if sid >= 0:
        return data.site_xpos[sid].copy(), data.site_xmat[sid].reshape(3, 3).copy()
    bid = model.body(frame).id
    return data.xpos[bid].copy(), data.xmat[bid].reshape(3, 3).copy()
