"""What goes into `Controller.step` and comes out of it: targets, observations, commands, status."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from qpservo.control.status import StatusCode
from qpservo.errors import InvalidInputError


@dataclass(frozen=True)
class StereoTarget:
    """Where the gripper centre should be in each image, and optionally its angle.

    Attributes:
        left_px, right_px: measured (distorted) target pixels (u, v).
        angle_rad: desired in-image gripper angle in both images, or None.
        tolerance_px: each camera's point error counted as reached.
    """

    left_px: tuple[float, float]
    right_px: tuple[float, float]
    angle_rad: float | None = None
    tolerance_px: float = 2.0

    def __post_init__(self) -> None:
        for name in ("left_px", "right_px"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (2,) or not np.all(np.isfinite(value)):
                raise InvalidInputError(f"target {name} must be two finite pixels (u, v), got {getattr(self, name)!r}")
        if self.angle_rad is not None and not math.isfinite(self.angle_rad):
            raise InvalidInputError(f"target angle must be finite, got {self.angle_rad!r}")
        if not (math.isfinite(self.tolerance_px) and self.tolerance_px > 0):
            raise InvalidInputError(f"tolerance_px must be a positive number, got {self.tolerance_px!r}")

    @property
    def with_angle(self) -> bool:
        return self.angle_rad is not None


@dataclass(frozen=True)
class Observation:
    """One synchronised frame: joint state and the fingertips measured in each image.

    Attributes:
        joint_names, q, qdot: the joint state (any superset of the controlled joints).
        fingertips_px: per camera (left, right), the two fingertip pixels (2, 2) as
            measured (distorted), or None when not found.
    """

    joint_names: tuple[str, ...]
    q: np.ndarray
    qdot: np.ndarray
    fingertips_px: tuple[np.ndarray | None, np.ndarray | None]

    def joint_state(self, controlled_joints: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
        """Every named joint's position and the controlled joints' velocities, in their order.

        Raises:
            InvalidInputError: not one finite position and velocity per name, or a
                controlled joint missing.
        """
        names = self.joint_names
        q = np.asarray(self.q, dtype=float)
        qdot = np.asarray(self.qdot, dtype=float)
        if q.shape != (len(names),) or qdot.shape != (len(names),):
            raise InvalidInputError(
                f"joint state needs one position and one velocity per name ({len(names)}), "
                f"got {q.shape} and {qdot.shape}"
            )
        index = _indices(tuple(names), tuple(controlled_joints))
        if index is None:
            missing = [j for j in controlled_joints if j not in names]
            raise InvalidInputError(f"joint state lacks controlled joints {missing}")
        if not (np.isfinite(q).all() and np.isfinite(qdot).all()):
            raise InvalidInputError("joint positions and velocities must be finite")
        return q, qdot[index]


@functools.lru_cache(maxsize=64)
def _indices(names: tuple[str, ...], joints: tuple[str, ...]) -> np.ndarray | None:
    """Where each of `joints` is in `names` (None: one is missing), found once per pair of lists."""
    if not set(joints) <= set(names):
        return None
    index = {n: i for i, n in enumerate(names)}
    return np.array([index[j] for j in joints], dtype=int)


@dataclass(frozen=True)
class Command:
    """Joint command for the controlled joints, in the robot spec's order."""

    joint_names: tuple[str, ...]
    velocity_rad_s: np.ndarray
    acceleration_rad_s2: np.ndarray


@dataclass(frozen=True)
class ControllerStatus:
    """What happened this frame. `error` is `s - s*` (px, and rad for angles); `build_us` and
    `solve_us` the time spent building the QP and in its solver [us]."""

    code: StatusCode
    error: np.ndarray
    error_norm_px: float
    initial_error_norm_px: float
    solve_us: float
    solver: str
    active_limits: tuple[str, ...]
    build_us: float = 0.0
