"""Shaping a joint velocity into the command sent: braking, clipping, acceleration output.

All on the controlled joints, velocities [rad/s], accelerations [rad/s^2]:

* `brake_velocity`: toward zero as fast as the acceleration limit allows,
  `v = clip(0, v_prev - a_max dt, v_prev + a_max dt)`.
* `intersect_boxes` and `clip_to_box`: the joint velocity box is the intersection of the
  velocity, acceleration and braking-position boxes, `lo = max_i lo_i`, `hi = min_i hi_i`;
  a command is clipped into it so solver tolerance never leaks past a hard limit. When
  the boxes do not meet (`hi < lo`: a velocity the joint can no longer brake from in
  range with the acceleration it has) no command keeps every limit; the joint then gets
  the `fallback` the controller passes, braking at the acceleration limit: the one limit
  a command can always keep, and the fastest way back inside the others.
* `acceleration_command`: `a = (v - v_prev) / dt + k (v_prev - qdot_measured)` within
  `+-a_max`; the feedback term (k = `velocity_feedback_1_s`) makes a robot that
  integrates accelerations forget velocities the controller did not command.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable

import numpy as np

Box = tuple[np.ndarray, np.ndarray]
"""(lo, hi) per-joint velocity bounds [rad/s]."""


def brake_velocity(v_prev: np.ndarray, a_max: np.ndarray, dt_s: float) -> np.ndarray:
    """The velocity after one period of braking toward zero at `a_max`."""
    step = a_max * dt_s
    return np.minimum(np.maximum(0.0, v_prev - step), v_prev + step)


def intersect_boxes(boxes: Iterable[Box]) -> Box:
    """The intersection `(max lo, min hi)` of per-joint boxes."""
    los, his = zip(*boxes, strict=True)
    return functools.reduce(np.maximum, los), functools.reduce(np.minimum, his)  # no stacking: a few joints


def clip_to_box(v: np.ndarray, box: Box, fallback: np.ndarray) -> np.ndarray:
    """`v` clipped into `box`, and `fallback` where the box is empty (`hi < lo`)."""
    lo, hi = box
    clipped = np.minimum(np.maximum(v, lo), hi)
    empty = hi < lo
    return np.where(empty, fallback, clipped) if empty.any() else clipped


def acceleration_command(
    v: np.ndarray,
    v_prev: np.ndarray,
    dt_s: float,
    a_max: np.ndarray,
    feedback_1_s: float = 0.0,
    qdot_measured: np.ndarray | None = None,
) -> np.ndarray:
    """`(v - v_prev) / dt + k (v_prev - qdot_measured)` within `+-a_max`; without feedback
    (k = 0 or no measurement) just `(v - v_prev) / dt`."""
    a = (v - v_prev) / dt_s
    if feedback_1_s > 0.0 and qdot_measured is not None:
        a = np.clip(a + feedback_1_s * (v_prev - qdot_measured), -a_max, a_max)
    return np.asarray(a)
