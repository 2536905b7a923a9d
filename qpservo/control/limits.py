"""Joint and image limits mink lacks, as `mink.Limit`s on `dq = v dt`.

mink's `VelocityLimit` is used as it is. Joint position and acceleration limits are
written here as per-joint velocity boxes `lo <= v <= hi` on the controlled joints, whose
QP rows on `dq = v dt` are `box_constraint` (the same rows as mink's velocity limit):

* `AccelerationLimit`: `|v - v_prev| <= a_max dt`, built each frame with that frame's `v_prev`.
* `PositionLimit`: the joint must be able to stop inside its range (less a margin)
  with the acceleration it has: moving at `v` for one period then braking at `a_max`
  covers `v dt + v^2 / (2 a_max)`, so with `d` the distance left to the limit,
  `v <= a_max (sqrt(dt^2 + 2 d / a_max) - dt)`. Unlike mink's `ConfigurationLimit`
  (`dq <= gain (q_max - q)`) this stays feasible together with the acceleration
  limit: if the previous command met it, braking by `a_max dt` meets it again.
* `FieldOfViewLimit`: every fingertip stays `margin_px` inside every image, linearised:
  `px + J_px dq` inside the box, approached at `gain` per period, never pushed further
  out when already outside.
* `FingertipSeparationLimit`: the image distance between the two fingertips stays at
  least `ratio` of what it would be with the fingers parallel to the image plane
  (`f L / Z`), i.e. the finger line stays within `acos(ratio)` of every image plane,
  so neither marker hides behind the other and the angle feature stays defined (the
  paper assumes this; here it is enforced). Linearised like the field of view.

The image limits are built each frame with that frame's model view (`StereoView.views`,
the fingertips' model pixels and Jacobians at the measured joint positions). Every limit
returns its constraint as data; none keeps state between frames.
"""

from __future__ import annotations

import abc
from collections.abc import Sequence

import mink
import numpy as np

from qpservo.control.features import CameraView
from qpservo.robot import RobotModel


def joint_box_rows(robot: RobotModel) -> np.ndarray:
    """`G = [S; -S]` (2n, nv), `S` selecting the controlled joints' DoFs: every joint box's rows."""
    n = len(robot.controlled_dofs)
    S = np.zeros((n, robot.nv))
    S[np.arange(n), robot.controlled_dofs] = 1.0
    return np.vstack([S, -S])


def box_constraint(rows: np.ndarray, box: tuple[np.ndarray, np.ndarray], dt: float) -> mink.Constraint:
    """`lo <= v <= hi` on `dq = v dt` as `G dq <= h`: `G = rows` (`joint_box_rows`), `h = [hi dt; -lo dt]`."""
    lo, hi = box
    return mink.Constraint(G=rows, h=np.concatenate([hi * dt, -lo * dt]))


class JointVelocityBoxLimit(mink.Limit, abc.ABC):
    """A limit of the form `lo <= v <= hi` on the controlled joints (velocities [rad/s])."""

    name: str

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot

    @abc.abstractmethod
    def velocity_bounds(self, configuration: mink.Configuration, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi) velocity bounds of the controlled joints at `configuration` [rad/s]."""

    def compute_qp_inequalities(self, configuration: mink.Configuration, dt: float) -> mink.Constraint:
        return box_constraint(joint_box_rows(self.robot), self.velocity_bounds(configuration, dt), dt)


class AccelerationLimit(JointVelocityBoxLimit):
    """`|v - v_prev| <= a_max dt` on the controlled joints, `v_prev` [rad/s] the previous command."""

    name = "acceleration"

    def __init__(self, robot: RobotModel, previous_velocity: np.ndarray) -> None:
        super().__init__(robot)
        self.a_max = robot.spec.acceleration_limits_rad_s2
        self.previous_velocity = np.asarray(previous_velocity, dtype=float)

    def velocity_bounds(self, configuration: mink.Configuration, dt: float) -> tuple[np.ndarray, np.ndarray]:
        step = self.a_max * dt
        return self.previous_velocity - step, self.previous_velocity + step


class PositionLimit(JointVelocityBoxLimit):
    """Joint range less `margin_rad`, reachable with a stop at the acceleration limit."""

    name = "position"

    def __init__(self, robot: RobotModel, margin_rad: float) -> None:
        super().__init__(robot)
        self.margin_rad = margin_rad
        self.a_max = robot.spec.acceleration_limits_rad_s2

    def velocity_bounds(self, configuration: mink.Configuration, dt: float) -> tuple[np.ndarray, np.ndarray]:
        q = configuration.q[self.robot.controlled_qpos]
        d_hi = np.maximum(self.robot.q_max - self.margin_rad - q, 0.0)
        d_lo = np.maximum(q - (self.robot.q_min + self.margin_rad), 0.0)
        a = self.a_max
        return -a * (np.sqrt(dt**2 + 2 * d_lo / a) - dt), a * (np.sqrt(dt**2 + 2 * d_hi / a) - dt)


class FieldOfViewLimit(mink.Limit):
    """Keep both fingertip features `margin_px` inside every image (linearised)."""

    name = "fov"

    def __init__(self, views: Sequence[CameraView], margin_px: float, gain: float) -> None:
        self.views = tuple(views)
        self.margin_px = margin_px
        self.gain = gain

    def compute_qp_inequalities(self, configuration: mink.Configuration, dt: float) -> mink.Constraint:
        G_rows, h_rows = [], []
        for v in self.views:
            lo = -0.5 + self.margin_px
            hi = np.array([v.camera.width, v.camera.height]) - 0.5 - self.margin_px
            for k in range(2):
                for axis in range(2):
                    G_rows += [v.J[k, axis], -v.J[k, axis]]
                    h_rows += [
                        max(self.gain * (hi[axis] - v.px[k, axis]), 0.0),
                        max(self.gain * (v.px[k, axis] - lo), 0.0),
                    ]
        return mink.Constraint(G=np.array(G_rows), h=np.array(h_rows))


class FingertipSeparationLimit(mink.Limit):
    """Keep the fingertips apart in every image: `|a - b| >= ratio f L / Z` (linearised)."""

    name = "separation"

    def __init__(self, views: Sequence[CameraView], ratio: float, gain: float) -> None:
        self.views = tuple(views)
        self.ratio = ratio
        self.gain = gain

    def compute_qp_inequalities(self, configuration: mink.Configuration, dt: float) -> mink.Constraint:
        G_rows, h_rows = [], []
        for v in self.views:
            length_m = float(np.linalg.norm(v.P_cam[0] - v.P_cam[1]))
            focal_px = 0.5 * (v.camera.fx + v.camera.fy)
            required = self.ratio * focal_px * length_m / float(np.mean(v.P_cam[:, 2]))
            delta = v.px[0] - v.px[1]
            separation = float(np.linalg.norm(delta))
            # d separation = (delta / |delta|)^T (J_a - J_b) dq  >=  -gain (separation - required)
            G_rows.append(-(delta / max(separation, 1e-9)) @ (v.J[0] - v.J[1]))
            h_rows.append(max(self.gain * (separation - required), 0.0))
        return mink.Constraint(G=np.array(G_rows), h=np.array(h_rows))
