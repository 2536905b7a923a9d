"""`JointMover`: drive the controlled joints to a goal configuration, gently and inside
the limits, one velocity command per joint state.

Per joint, with position error e = q_goal - q [rad], the commanded velocity is

    v_des = sign(e) min(v_max, k |e|, sqrt(2 a_max |e|))     (stops within a_max)
    v     = clip(v_des, v_prev - a_max dt, v_prev + a_max dt)

with `v_max` and `a_max` a fraction of the robot's limits, so the move is slow enough for
the markers to stay in view and for a person to step in. Goals lie inside the position
limits (the pose planner keeps a margin), so the path between two goals does too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpservo.robot import RobotSpec


@dataclass(frozen=True)
class MoveLimits:
    """Fractions of the robot's velocity and acceleration limits, and the P gain [1/s]."""

    velocity_fraction: float = 0.15
    acceleration_fraction: float = 0.1
    gain_per_s: float = 2.0
    arrived_rad: float = 1e-3


class JointMover:
    """Velocity commands toward `goal` for `spec`'s controlled joints."""

    def __init__(self, spec: RobotSpec, limits: MoveLimits = MoveLimits()) -> None:
        self.v_max = limits.velocity_fraction * spec.velocity_limits_rad_s
        self.a_max = limits.acceleration_fraction * spec.acceleration_limits_rad_s2
        self.limits = limits
        self.v_prev = np.zeros(len(spec.controlled_joints))
        self.goal: np.ndarray | None = None

    def command(self, q: np.ndarray, dt_s: float) -> np.ndarray:
        """The velocity [rad/s] to send now, at controlled-joint positions `q` [rad]."""
        if self.goal is None:
            target = np.zeros_like(self.v_prev)
        else:
            e = self.goal - q
            target = np.sign(e) * np.minimum(np.minimum(self.v_max, self.limits.gain_per_s * np.abs(e)),
                                             np.sqrt(2.0 * self.a_max * np.abs(e)))
        step = self.a_max * dt_s
        self.v_prev = np.clip(target, self.v_prev - step, self.v_prev + step)
        return self.v_prev.copy()

    def arrived(self, q: np.ndarray) -> bool:
        """Every joint within `arrived_rad` of the goal (the command is then <= k arrived_rad)."""
        return self.goal is not None and bool(np.max(np.abs(self.goal - q)) < self.limits.arrived_rad)
