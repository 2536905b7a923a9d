"""Sampled controller states for the QP tests: joint positions anywhere inside the margins,
previous commands anywhere inside the velocity limit (`stoppable=False`, so some joints can
no longer stop in range) or only where every joint can still stop, targets anywhere in the
images, measured fingertips off the model's by up to `offset_px` (calibration error)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpservo.control.controller import Controller, Observation, StereoTarget
from qpservo.control.features import project_fingertips


@dataclass(frozen=True)
class State:
    """One sampled frame: the observation, its target, the controlled joints' q and v_prev."""

    observation: Observation
    target: StereoTarget
    q: np.ndarray
    v_prev: np.ndarray


def sample_state(rng: np.random.Generator, controller: Controller, stoppable: bool, offset_px: float) -> State:
    """A random state of `controller`'s robot (module docstring); the robot is left at `q`."""
    robot, dt, spec = controller.robot, controller.dt_s, controller.robot.spec
    margin = controller.config.position_margin_rad
    q = robot.q_min + margin + rng.uniform(0.0, 1.0, len(robot.q_min)) * (robot.q_max - robot.q_min - 2 * margin)
    if rng.uniform() < 0.3:  # right at a margin
        j = rng.integers(len(q))
        q[j] = robot.q_min[j] + margin if rng.uniform() < 0.5 else robot.q_max[j] - margin
    robot.set_controlled_positions(q)
    v_max = spec.velocity_limits_rad_s
    lo, hi = -v_max, v_max
    if stoppable:
        lo_p, hi_p = controller.position_limit.velocity_bounds(robot.configuration, dt)
        lo, hi = np.maximum(lo, lo_p), np.minimum(hi, hi_p)
    v_prev = lo + rng.uniform(0.0, 1.0, len(q)) * (hi - lo)
    fingertips = []
    for camera in controller.cameras:
        px, _ = project_fingertips(robot, camera)
        measured = px + rng.uniform(-offset_px, offset_px, 2)  # the same offset on both tips
        fingertips.append(measured if camera.contains(measured).all() else None)
    names = spec.controlled_joints + spec.gripper_joints
    q_all = np.concatenate([q, np.full(len(spec.gripper_joints), 0.04)])
    v_all = np.concatenate([v_prev, np.zeros(len(spec.gripper_joints))])
    observation = Observation(names, q_all, v_all, (fingertips[0], fingertips[1]))
    width, height = controller.cameras[0].width, controller.cameras[0].height
    u, v = rng.uniform(0, width - 1), rng.uniform(0, height - 1)
    right = (min(max(u + rng.uniform(-30, 30), 0), width - 1), min(max(v + rng.uniform(-30, 30), 0), height - 1))
    angle = None if rng.uniform() < 0.5 else float(rng.uniform(-np.pi / 2, np.pi / 2))
    return State(observation, StereoTarget((u, v), right, angle), q, v_prev)
