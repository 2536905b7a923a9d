"""Shaping (`qpservo.control.shaping`): braking, clipping to the joint velocity box, acceleration output."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from qpservo.control.shaping import acceleration_command, brake_velocity, clip_to_box, intersect_boxes

N = 7
DT_S = 1.0 / 30.0
speeds = arrays(float, N, elements=st.floats(-5.0, 5.0))
limits = arrays(float, N, elements=st.floats(0.1, 20.0))


@given(v_prev=speeds, a_max=limits)
def test_braking_never_exceeds_a_max_dt_and_never_overshoots_zero(v_prev: np.ndarray, a_max: np.ndarray) -> None:
    v = brake_velocity(v_prev, a_max, DT_S)
    assert np.all(np.abs(v - v_prev) <= a_max * DT_S + 1e-12)
    assert np.all(np.abs(v) <= np.abs(v_prev)) and np.all(v * v_prev >= 0.0), "toward zero, never past it"
    slow = np.abs(v_prev) <= a_max * DT_S
    assert np.all(v[slow] == 0.0), "a joint that can stop within one period stops"


def test_braking_from_rest_stays_at_rest() -> None:
    assert np.array_equal(brake_velocity(np.zeros(N), np.ones(N), DT_S), np.zeros(N))


@given(v=speeds, centres=st.lists(speeds, min_size=3, max_size=3), widths=st.lists(limits, min_size=3, max_size=3))
def test_clipping_respects_every_box(v: np.ndarray, centres: list[np.ndarray], widths: list[np.ndarray]) -> None:
    boxes = [(c - w, c + w) for c, w in zip(centres, widths, strict=True)]
    lo, hi = intersect_boxes(boxes)
    fallback = -v
    clipped = clip_to_box(v, (lo, hi), fallback)
    meets = lo <= hi
    for box_lo, box_hi in boxes:
        assert np.all(clipped[meets] >= box_lo[meets]) and np.all(clipped[meets] <= box_hi[meets])
    inside = meets & np.all([(v >= b_lo) & (v <= b_hi) for b_lo, b_hi in boxes], axis=0)
    assert np.array_equal(clipped[inside], v[inside]), "a velocity inside every box is left alone"
    assert np.array_equal(clipped[~meets], fallback[~meets]), "boxes that do not meet: the fallback"


def test_intersection_of_velocity_acceleration_and_position_boxes() -> None:
    v_max = np.array([2.0, 2.0])
    lo, hi = intersect_boxes([(-v_max, v_max), (np.array([-0.5, 1.5]), np.array([0.5, 2.5])),
                              (np.array([-3.0, -3.0]), np.array([0.2, 3.0]))])
    assert np.array_equal(lo, [-0.5, 1.5]) and np.array_equal(hi, [0.2, 2.0])


@given(v=speeds, v_prev=speeds, qdot=speeds, a_max=limits, k=st.floats(0.1, 50.0))
def test_acceleration_feedback_is_clipped_to_the_limits(
    v: np.ndarray, v_prev: np.ndarray, qdot: np.ndarray, a_max: np.ndarray, k: float
) -> None:
    a = acceleration_command(v, v_prev, DT_S, a_max, k, qdot)
    assert np.all(np.abs(a) <= a_max)
    raw = (v - v_prev) / DT_S + k * (v_prev - qdot)
    within = np.abs(raw) <= a_max
    assert np.allclose(a[within], raw[within]), "inside the limits the formula is untouched"


def test_acceleration_without_feedback_is_the_velocity_difference() -> None:
    v, v_prev = np.array([1.0, -2.0]), np.array([0.5, 0.0])
    expected = (v - v_prev) / DT_S  # 15 and -60 rad/s^2: not clipped without feedback
    assert np.array_equal(acceleration_command(v, v_prev, DT_S, np.ones(2)), expected)
    assert np.array_equal(acceleration_command(v, v_prev, DT_S, np.ones(2), 5.0, None), expected)
    a = acceleration_command(v, v_prev, DT_S, np.full(2, 100.0), 2.0, np.array([0.0, 1.0]))
    assert np.allclose(a, expected + 2.0 * (v_prev - np.array([0.0, 1.0])))
