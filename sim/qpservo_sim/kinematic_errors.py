"""Kinematic errors (`[kinematics]` of a `--perturb` file): the sim's robot is not the model.

Link lengths: in the SIM's copy of the robot (the controller loads its own, untouched),
every robot body's offset `p` from its parent body (the robot's bodies: names without a
`/`, attached snippets being prefixed; bodies directly under the world, the base, excepted)
is lengthened along itself,

    p' = p + n p / |p|,   n ~ N(0, link_length_error_m^2)   (p = 0: unchanged).

Joint offsets: each controlled joint's encoder zero is off by `N(0, joint_offset_rad^2)`;
the sensor (`qpservo_sim.noise`) adds it to the published position.
"""

from __future__ import annotations

import mujoco
import numpy as np


def lengthen_links(spec: mujoco.MjSpec, sigma_m: float, rng: np.random.Generator) -> dict[str, float]:
    """Lengthen the robot's body offsets in `spec` in place; returns each body's change [m]."""
    changes: dict[str, float] = {}
    if sigma_m <= 0.0:
        return changes
    for body in spec.worldbody.find_all(mujoco.mjtObj.mjOBJ_BODY):
        if "/" in body.name or body.parent is None or body.parent.name == "world":
            continue
        p = np.array(body.pos, dtype=float)
        length = float(np.linalg.norm(p))
        n = float(rng.normal(0.0, sigma_m))  # drawn for every body, so the draws line up across runs
        if length < 1e-9:
            continue
        body.pos = p + n * p / length
        changes[body.name] = n
    return changes


def joint_offsets(n_joints: int, sigma_rad: float, rng: np.random.Generator) -> np.ndarray:
    """Encoder zero errors of the `n_joints` controlled joints [rad]."""
    return rng.normal(0.0, sigma_rad, n_joints) if sigma_rad > 0.0 else np.zeros(n_joints)
