"""The service's lag-compensated rolling average of joint states (`qpservo.service.joint_filter`)."""

from __future__ import annotations

import numpy as np

from qpservo.messages import JointState
from qpservo.service.joint_filter import rolling_average

NAMES = ("a", "b")
DT_S = 1.0 / 30.0


def _ramp(n: int, qdot: np.ndarray, rng: np.random.Generator, q_std: float = 0.0,
          qdot_std: float = 0.0) -> list[JointState]:
    """`n` states of joints moving at constant `qdot` from 0, with Gaussian sensor noise."""
    return [JointState(k * DT_S, k, NAMES, qdot * k * DT_S + rng.normal(0.0, q_std, 2),
                       qdot + rng.normal(0.0, qdot_std, 2)) for k in range(n)]


def test_constant_velocity_has_no_lag() -> None:
    qdot = np.array([0.5, -1.2])
    states = _ramp(5, qdot, np.random.default_rng(0))
    out = rolling_average(states)
    assert out.stamp == states[-1].stamp and out.seq == 4
    assert np.allclose(out.position, states[-1].position, atol=1e-12)  # a plain mean lags 2 frames: 33 / 80 mrad
    assert np.allclose(out.velocity, qdot)


def test_noise_is_averaged_down() -> None:
    rng = np.random.default_rng(1)
    errors = []
    for _ in range(400):
        states = _ramp(5, np.array([0.3, 0.0]), rng, q_std=1e-3, qdot_std=1e-2)
        errors.append(rolling_average(states).position - 0.3 * np.array([1.0, 0.0]) * 4 * DT_S)
    # var = (q_std^2 + qdot_std^2 mean_i (t - t_i)^2) / 5 -> std 0.58 mrad (a plain mean: 0.45, but lagging)
    assert 0.52e-3 < float(np.std(errors)) < 0.64e-3


def test_states_naming_other_joints_are_left_out() -> None:
    states = _ramp(3, np.array([1.0, 1.0]), np.random.default_rng(2))
    other = JointState(states[-1].stamp, 9, ("x", "y"), np.zeros(2), np.zeros(2))
    assert rolling_average([*states, other]) is other
    assert np.allclose(rolling_average([other, *states]).position, states[-1].position)
