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
* `field_of_view_rows`: every fingertip stays `margin_px` inside every image, linearised:
  `px + J_px dq` inside the box, approached at `gain` per period, never pushed further
  out when already outside.
* `separation_rows`: the image distance between the two fingertips stays at
  least `ratio` of what it would be with the fingers parallel to the image plane
  (`f L / Z`), i.e. the finger line stays within `acos(ratio)` of every image plane,
  so neither marker hides behind the other and the angle feature stays defined (the
  paper assumes this; here it is enforced). Linearised like the field of view.
* `image_rows`: both image limits' rows at once (what the compiled QP takes).

The image rows are built each frame about the MEASURED fingertip pixels (a model pixel can
be tens of pixels off with calibration error, and one outside the image would block a
direction for good) with the model's Jacobians (`StereoView.model`, at the measured joint
positions), on the columns asked for: the controlled DoFs in the compiled QP, every DoF in
`FieldOfViewLimit` and `FingertipSeparationLimit`, their mink form (the reference model the
compiled QP is checked against). Every limit returns its constraint as data; none keeps
state between frames.
"""

from __future__ import annotations

import abc
import math

import mink
import numpy as np

from qpservo.control.features import ModelView
from qpservo.robot import RobotModel

Columns = slice | np.ndarray
"""Which DoFs' columns a limit's rows have: the controlled DoFs, or every DoF."""
ALL_COLUMNS = slice(None)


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
        self.rows = joint_box_rows(robot)

    @abc.abstractmethod
    def velocity_bounds(self, configuration: mink.Configuration, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi) velocity bounds of the controlled joints at `configuration` [rad/s]."""

    def compute_qp_inequalities(self, configuration: mink.Configuration, dt: float) -> mink.Constraint:
        return box_constraint(self.rows, self.velocity_bounds(configuration, dt), dt)


def acceleration_bounds(v_prev: np.ndarray, a_max: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """`v_prev -+ a_max dt`: the velocities one period at the acceleration limit reaches [rad/s]."""
    step = a_max * dt
    return v_prev - step, v_prev + step


class AccelerationLimit(JointVelocityBoxLimit):
    """`|v - v_prev| <= a_max dt` on the controlled joints, `v_prev` [rad/s] the previous command."""

    name = "acceleration"

    def __init__(self, robot: RobotModel, previous_velocity: np.ndarray) -> None:
        super().__init__(robot)
        self.a_max = robot.spec.acceleration_limits_rad_s2
        self.previous_velocity = np.asarray(previous_velocity, dtype=float)

    def velocity_bounds(self, configuration: mink.Configuration, dt: float) -> tuple[np.ndarray, np.ndarray]:
        return acceleration_bounds(self.previous_velocity, self.a_max, dt)


class PositionLimit(JointVelocityBoxLimit):
    """Joint range less `margin_rad`, reachable with a stop at the acceleration limit."""

    name = "position"

    def __init__(self, robot: RobotModel, margin_rad: float) -> None:
        super().__init__(robot)
        self.margin_rad = margin_rad
        self.a_max = robot.spec.acceleration_limits_rad_s2
        # the distances left, d = max(sign q + offset, 0): (q_max - margin - q, q - q_min - margin)
        self._sign = np.array([[-1.0], [1.0]])
        self._offset = np.array([robot.q_max - margin_rad, -(robot.q_min + margin_rad)])
        self._two_over_a = 2.0 / self.a_max

    def velocity_bounds(self, configuration: mink.Configuration, dt: float) -> tuple[np.ndarray, np.ndarray]:
        d = np.maximum(self._sign * configuration.data.qpos[self.robot.controlled_qpos] + self._offset, 0.0)
        v = self.a_max * (np.sqrt(dt**2 + d * self._two_over_a) - dt)  # (2, n): toward q_max, toward q_min
        return -v[1], v[0]


def image_rows(
    view: ModelView, pixels: np.ndarray, margin_px: float, ratio: float, gain: float, columns: Columns
) -> tuple[np.ndarray, np.ndarray]:
    """`G dq <= h` of both image limits on `columns`, linearised about `pixels` (c, 2, 2: the
    measured fingertips, or the model's) with the model's Jacobian, in one pass:

    * rows `0 .. 8c`, the field of view: each fingertip `margin_px` inside every image,
      `+-J_px dq <= max(gain (bound - px), 0)`, `+J_px` rows for every camera, fingertip and
      axis, then the `-J_px` rows;
    * rows `8c .. 9c`, the separation: the fingertips `ratio f L / Z` apart in every image,
      `L` and `Z` the model's, `d separation = (delta / |delta|)^T (J_a - J_b) dq >=
      -gain (separation - required)`, one row per camera."""
    J = view.J[..., columns]
    c, n = len(J), J.shape[-1]
    G, h = np.empty((9 * c, n)), np.empty(9 * c)
    G[: 4 * c] = J.reshape(4 * c, n)
    np.negative(G[: 4 * c], out=G[4 * c : 8 * c])
    px = pixels.ravel()  # the bounds' rows: (c, fingertip, u/v) as J's
    np.subtract(np.repeat(view.image_size, 2, axis=0).ravel() - (0.5 + margin_px), px, out=h[: 4 * c])
    np.subtract(px, margin_px - 0.5, out=h[4 * c : 8 * c])
    # per camera, in Python floats (two cameras: cheaper than arrays of two)
    weights, h_sep = [], []
    for (a, b), (P_a, P_b), f_px in zip(pixels.tolist(), view.P_cam.tolist(), view.focal_px.tolist(), strict=True):
        du, dv = a[0] - b[0], a[1] - b[1]
        separation = math.hypot(du, dv)
        required = ratio * f_px * math.dist(P_a, P_b) / (0.5 * (P_a[2] + P_b[2]))
        su, sv = du / max(separation, 1e-9), dv / max(separation, 1e-9)
        weights.append((-su, -sv, su, sv))  # (delta / |delta|)^T (J_b - J_a)
        h_sep.append(separation - required)
    G[8 * c :] = (np.array(weights)[:, None] @ J.reshape(c, 4, n))[:, 0]
    h[8 * c :] = h_sep
    h *= gain
    return G, np.maximum(h, 0.0, out=h)


def field_of_view_rows(
    view: ModelView, pixels: np.ndarray, margin_px: float, gain: float, columns: Columns
) -> tuple[np.ndarray, np.ndarray]:
    """The field-of-view rows of `image_rows`, 8 per camera."""
    G, h = image_rows(view, pixels, margin_px, 0.0, gain, columns)
    return G[: 8 * len(pixels)], h[: 8 * len(pixels)]


def separation_rows(
    view: ModelView, pixels: np.ndarray, ratio: float, gain: float, columns: Columns
) -> tuple[np.ndarray, np.ndarray]:
    """The separation rows of `image_rows`, one per camera."""
    G, h = image_rows(view, pixels, 0.0, ratio, gain, columns)
    return G[8 * len(pixels) :], h[8 * len(pixels) :]


class FieldOfViewLimit(mink.Limit):
    """`field_of_view_rows` on every DoF, as a mink limit (the QP's reference model)."""

    name = "fov"

    def __init__(self, view: ModelView, pixels: np.ndarray, margin_px: float, gain: float) -> None:
        self.view = view
        self.pixels = pixels
        self.margin_px = margin_px
        self.gain = gain

    def compute_qp_inequalities(self, configuration: mink.Configuration, dt: float) -> mink.Constraint:
        G, h = field_of_view_rows(self.view, self.pixels, self.margin_px, self.gain, ALL_COLUMNS)
        return mink.Constraint(G=G, h=h)


class FingertipSeparationLimit(mink.Limit):
    """`separation_rows` on every DoF, as a mink limit (the QP's reference model)."""

    name = "separation"

    def __init__(self, view: ModelView, pixels: np.ndarray, ratio: float, gain: float) -> None:
        self.view = view
        self.pixels = pixels
        self.ratio = ratio
        self.gain = gain

    def compute_qp_inequalities(self, configuration: mink.Configuration, dt: float) -> mink.Constraint:
        G, h = separation_rows(self.view, self.pixels, self.ratio, self.gain, ALL_COLUMNS)
        return mink.Constraint(G=G, h=h)
