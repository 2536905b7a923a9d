"""The service's lag-compensated rolling average of joint states (`qpservo.service.joint_filter`)."""

from __future__ import annotations

import numpy as np

from qpservo.messages import JointState
from qpservo.service.joint_filter import rolling_average

NAMES = ("a", "b")
DT_S = 1.0 / 30.0
MAX_AGE_S = 0.2


def _ramp(n: int, qdot: np.ndarray, rng: np.random.Generator, q_std: float = 0.0,
          qdot_std: float = 0.0) -> list[JointState]:
    """`n` states of joints moving at constant `qdot` from 0, with Gaussian sensor noise."""
    return [JointState(k * DT_S, k, NAMES, qdot * k * DT_S + rng.normal(0.0, q_std, 2),
                       qdot + rng.normal(0.0, qdot_std, 2)) for k in range(n)]


def test_constant_velocity_has_no_lag() -> None:
    qdot = np.array([0.5, -1.2])
    states = _ramp(5, qdot, np.random.default_rng(0))
    out = rolling_average(states, MAX_AGE_S)
    assert out.stamp == states[-1].stamp and out.seq == 4
    assert np.allclose(out.position, states[-1].position, atol=1e-12)  # a plain mean lags 2 frames: 33 / 80 mrad
    assert np.allclose(out.velocity, qdot)


def test_noise_is_averaged_down() -> None:
    rng = np.random.default_rng(1)
    errors = []
    for _ in range(400):
        states = _ramp(5, np.array([0.3, 0.0]), rng, q_std=1e-3, qdot_std=1e-2)
        errors.append(rolling_average(states, MAX_AGE_S).position - 0.3 * np.array([1.0, 0.0]) * 4 * DT_S)
    # var = (q_std^2 + qdot_std^2 mean_i (t - t_i)^2) / 5 -> std 0.58 mrad (a plain mean: 0.45, but lagging)
    assert 0.52e-3 < float(np.std(errors)) < 0.64e-3


def test_states_naming_other_joints_are_left_out() -> None:
    states = _ramp(3, np.array([1.0, 1.0]), np.random.default_rng(2))
    other = JointState(states[-1].stamp, 9, ("x", "y"), np.zeros(2), np.zeros(2))
    assert rolling_average([*states, other], MAX_AGE_S) is other
    assert np.allclose(rolling_average([other, *states], MAX_AGE_S).position, states[-1].position)


def test_samples_older_than_the_age_limit_are_left_out() -> None:
    """After a 1 s gap at 0.5 rad/s the old samples would add 0.5 rad each if carried over."""
    qdot = np.array([0.5, 0.0])
    old = _ramp(4, qdot, np.random.default_rng(3))
    stopped = JointState(old[-1].stamp + 1.0, 99, NAMES, np.array([0.3, 0.0]), np.zeros(2))
    out = rolling_average([*old, stopped], MAX_AGE_S)
    assert np.array_equal(out.position, stopped.position) and np.array_equal(out.velocity, stopped.velocity)


def test_samples_from_before_a_clock_jump_back_are_left_out() -> None:
    before = [JointState(5.0 + s.stamp, s.seq, NAMES, s.position, s.velocity)  # 5.0 to 5.1 s
              for s in _ramp(4, np.array([0.5, 0.5]), np.random.default_rng(4))]
    reset = JointState(0.0, 0, NAMES, np.array([-1.0, 2.0]), np.zeros(2))  # the sim was reset
    out = rolling_average([*before, reset], MAX_AGE_S)
    assert np.array_equal(out.position, reset.position)
