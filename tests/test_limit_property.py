"""Property, on 10^5 sampled states (seeded), infeasible joint boxes included: the command
never breaks the velocity or the acceleration limit; from every state from which a joint
could still stop inside its range (less the margin) it never leaves the range and can still
stop from the next state; every joint that could not is reported as `limit_conflict`.

Whether a joint can stop is decided here from the motion itself, not from the controller's
boxes: with `v*` the command closest to zero that the velocity and acceleration limits
allow, moving at `v*` for one period and then braking at `a_max` travels
`v* dt + v* |v*| / (2 a_max)`; the joint can stop if that ends inside the range."""

from __future__ import annotations

import numpy as np
import pytest
from controller_states import sample_state

from qpservo.config import ControllerConfig
from qpservo.control.controller import Controller
from qpservo.robot import RobotModel
from qpservo_sim.kinematic import KinematicWorld

STATES = 100_000
TOL = 1e-9
EDGE = 1e-7
"""Joints this close to being able to stop, or not, are left out of the classification [rad]."""


def stopping_end(q: np.ndarray, v_prev: np.ndarray, v_max: np.ndarray, a_max: np.ndarray, dt: float) -> np.ndarray:
    """Where each joint ends when it brakes as hard as the limits allow from (q, v_prev)."""
    v = np.clip(0.0, np.maximum(v_prev - a_max * dt, -v_max), np.minimum(v_prev + a_max * dt, v_max))
    return np.asarray(q + v * dt + v * np.abs(v) / (2 * a_max))


@pytest.mark.slow
def test_no_limit_is_broken_from_any_state_that_can_keep_them() -> None:
    world = KinematicWorld()
    controllers = [Controller(RobotModel(world.spec), world.cameras, ControllerConfig(solver=s))
                   for s in ("osqp", "daqp")]
    spec = world.spec
    v_max, a_max = spec.velocity_limits_rad_s, spec.acceleration_limits_rad_s2
    rng = np.random.default_rng(2026)
    conflicts = servoing = 0
    for i in range(STATES):
        controller = controllers[i % 2]
        robot, dt, margin = controller.robot, controller.dt_s, controller.config.position_margin_rad
        low, high = robot.q_min + margin, robot.q_max - margin
        state = sample_state(rng, controller, stoppable=rng.uniform() < 0.5, offset_px=float(rng.uniform(0, 20)))
        controller.reset()
        controller.set_target(state.target)
        command, status = controller.step(state.observation)
        q, v_prev, v = state.q, state.v_prev, command.velocity_rad_s
        assert np.all(np.abs(v) <= v_max + TOL), "velocity limit"
        assert np.all(np.abs(v - v_prev) <= a_max * dt + TOL), "acceleration limit"
        end = stopping_end(q, v_prev, v_max, a_max, dt)
        can_stop = (end >= low + EDGE) & (end <= high - EDGE)
        cannot_stop = (end < low - EDGE) | (end > high + EDGE)
        q_next = q + v * dt
        assert np.all((q_next >= robot.q_min - TOL) & (q_next <= robot.q_max + TOL) | ~can_stop), "position limit"
        end_next = stopping_end(q_next, v, v_max, a_max, dt)
        assert np.all((end_next >= low - TOL) & (end_next <= high + TOL) | ~can_stop), "can still stop"
        for j in np.flatnonzero(cannot_stop):
            assert f"limit_conflict:{spec.controlled_joints[j]}" in status.active_limits, "conflict reported"
        conflicts += bool(cannot_stop.any())
        servoing += status.code.is_moving_to_target
    assert conflicts > 0.05 * STATES and servoing > 0.2 * STATES, (conflicts, servoing)  # both kinds, often
