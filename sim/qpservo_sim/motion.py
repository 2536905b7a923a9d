"""A kinematically driven body: a scripted walk, then the sway of a balancing robot.

The base body (Atlas's pelvis) becomes a mocap body: its pose is set, not simulated.
Leg and back joints are set too (position and velocity, every physics step); the
arm stays dynamic and follows the commands. All poses are in the world frame [m, rad].

Walk (`steps` steps of about `step_length_m`, each `step_duration_s` long, starting
after `start_delay_s`). With `T = steps * step_duration_s`, `s(x) = 10x^3 - 15x^4 + 6x^5`
(minimum jerk) and `phi = (t - start_delay_s) / step_duration_s` (steps done):

    p_xy(t)  = p0 + (p1 - p0) s(t' / T),  yaw(t) = yaw0 + (yaw1 - yaw0) s(t' / T)
    z(t)     = z0 - bob_m sin^2(pi phi)              (the pelvis dips between stances)
    y_lat(t) = lateral_m sin(pi phi)                 (over the stance foot, alternating)
    swing leg k = floor(phi) (right first): hpy, kny, aky += (-a, 2a, -a) sin(pi frac(phi))

where `p1 = p0 + steps * step_length_m * (cos yaw0, sin yaw0) + jitter` and the end
jitter (uniform in +/- `end_jitter_m` per axis and +/- `end_jitter_deg` of yaw) is drawn
from the world's seed: the walk ends somewhere slightly different every run, and the
controller is told nothing about it.

Sway (after the walk, faded in over `sway_ramp_s`): every pelvis coordinate (x, y, z,
roll, pitch, yaw) and every swaying joint follows `A_i sin(2 pi t / P_i + phase_i)`,
with periods `P_i` spread over `sway_period_s` and seeded phases: slow, small,
never repeating exactly, like the IHMC balance controller's corrections in the paper.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from qpservo.errors import InvalidConfigError

LEG_PITCH_JOINTS = {"right": ("r_leg_hpy", "r_leg_kny", "r_leg_aky"),
                    "left": ("l_leg_hpy", "l_leg_kny", "l_leg_aky")}
"""Hip, knee and ankle pitch of each leg (Atlas names); absent joints are skipped."""
SWING_PATTERN = (-1.0, 2.0, -1.0)
"""Swing-leg hip, knee, ankle pitch offsets in units of `swing_rad`: the foot lifts, level."""


@dataclass(frozen=True)
class MotionSpec:
    """The `[motion]` table of a scene (see module docstring) [m, deg, s]."""

    base_body: str
    start_pos: tuple[float, float, float]
    start_yaw_deg: float = 0.0
    steps: int = 5
    step_length_m: float = 0.2
    step_duration_s: float = 0.8
    start_delay_s: float = 0.5
    bob_m: float = 0.012
    lateral_m: float = 0.03
    swing_rad: float = 0.3
    end_jitter_m: float = 0.0
    end_jitter_deg: float = 0.0
    sway_ramp_s: float = 1.0
    sway_pelvis_mm: tuple[float, float, float] = (0.0, 0.0, 0.0)
    sway_pelvis_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    sway_joints_deg: Mapping[str, float] = field(default_factory=dict)
    sway_period_s: tuple[float, float] = (2.5, 6.0)

    def __post_init__(self) -> None:
        if self.steps < 0 or self.step_duration_s <= 0.0 or self.start_delay_s < 0.0:
            raise InvalidConfigError("motion: steps >= 0, step_duration_s > 0, start_delay_s >= 0")
        lo, hi = self.sway_period_s
        if not 0.0 < lo <= hi:
            raise InvalidConfigError(f"motion: sway_period_s must be 0 < lo <= hi, got {self.sway_period_s}")

    @property
    def walk_end_s(self) -> float:
        """Sim time at which the walk is over and the sway begins [s]."""
        return self.start_delay_s + self.steps * self.step_duration_s


def _min_jerk(x: float) -> float:
    x = min(max(x, 0.0), 1.0)
    return x * x * x * (10.0 - 15.0 * x + 6.0 * x * x)


def quat_from_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """(w, x, y, z) of R = Rz(yaw) Ry(pitch) Rx(roll) [rad]."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return np.array([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy])


@dataclass(frozen=True)
class BodyPose:
    """The scripted state at one instant: base pose and joint offsets from the start posture."""

    base_pos: np.ndarray
    base_quat: np.ndarray
    joint_offsets_rad: dict[str, float]
    phase: str  # "waiting" | "walking" | "standing"


class BodyMotion:
    """The scripted base and joint motion of one run (end jitter and sway phases seeded)."""

    def __init__(self, spec: MotionSpec, seed: int = 0) -> None:
        self.spec = spec
        rng = np.random.default_rng(seed)
        yaw0 = math.radians(spec.start_yaw_deg)
        distance = spec.steps * spec.step_length_m
        jitter = rng.uniform(-1.0, 1.0, 3) * np.array([spec.end_jitter_m, spec.end_jitter_m,
                                                       math.radians(spec.end_jitter_deg)])
        self.start_xy = np.array(spec.start_pos[:2], dtype=float)
        self.end_xy = self.start_xy + distance * np.array([math.cos(yaw0), math.sin(yaw0)]) + jitter[:2]
        self.start_yaw, self.end_yaw = yaw0, yaw0 + float(jitter[2])
        n_sway = 6 + len(spec.sway_joints_deg)
        lo, hi = spec.sway_period_s
        self._periods = np.exp(rng.uniform(math.log(lo), math.log(hi), n_sway))
        self._phases = rng.uniform(0.0, 2.0 * math.pi, n_sway)
        self._amplitudes = np.array([*(a / 1000.0 for a in spec.sway_pelvis_mm),
                                     *(math.radians(a) for a in spec.sway_pelvis_deg),
                                     *(math.radians(a) for a in spec.sway_joints_deg.values())])

    def pose(self, t_s: float) -> BodyPose:
        """Base pose and joint offsets at sim time `t_s` [s]."""
        s = self.spec
        walk_s = t_s - s.start_delay_s
        T = s.steps * s.step_duration_s
        progress = _min_jerk(walk_s / T) if T > 0 else 1.0
        xy = self.start_xy + (self.end_xy - self.start_xy) * progress
        yaw = self.start_yaw + (self.end_yaw - self.start_yaw) * progress
        z = s.start_pos[2]
        offsets: dict[str, float] = {}
        rpy = np.zeros(3)
        if 0.0 <= walk_s < T:
            phase = "walking"
            phi = walk_s / s.step_duration_s
            z -= s.bob_m * math.sin(math.pi * phi) ** 2
            lateral = s.lateral_m * math.sin(math.pi * phi)
            xy = xy + lateral * np.array([-math.sin(yaw), math.cos(yaw)])
            leg = "right" if int(phi) % 2 == 0 else "left"
            lift = math.sin(math.pi * (phi - int(phi)))
            for joint, k in zip(LEG_PITCH_JOINTS[leg], SWING_PATTERN, strict=True):
                offsets[joint] = k * s.swing_rad * lift
        elif walk_s < 0.0:
            phase = "waiting"
        else:
            phase = "standing"
            fade = _min_jerk((walk_s - T) / s.sway_ramp_s) if s.sway_ramp_s > 0 else 1.0
            sway = fade * self._amplitudes * np.sin(2.0 * math.pi * t_s / self._periods + self._phases)
            xy = xy + sway[:2]
            z += float(sway[2])
            rpy = sway[3:6]
            for joint, value in zip(s.sway_joints_deg, sway[6:], strict=True):
                offsets[joint] = offsets.get(joint, 0.0) + float(value)
        quat = quat_from_rpy(float(rpy[0]), float(rpy[1]), yaw + float(rpy[2]))
        return BodyPose(np.array([xy[0], xy[1], z]), quat, offsets, phase)


def parse_motion(table: Mapping[str, object]) -> MotionSpec:
    """A `MotionSpec` from a scene's `[motion]` table (unknown keys rejected)."""
    known = set(MotionSpec.__dataclass_fields__)
    unknown = sorted(set(table) - known)
    if unknown:
        raise InvalidConfigError(f"[motion]: unknown keys {unknown}; expected some of {sorted(known)}")
    kwargs: dict[str, object] = {}
    for key, value in table.items():
        if key in ("start_pos", "sway_pelvis_mm", "sway_pelvis_deg", "sway_period_s"):
            kwargs[key] = tuple(float(v) for v in value)  # type: ignore[attr-defined]
        elif key == "sway_joints_deg":
            kwargs[key] = {str(k): float(v) for k, v in value.items()}  # type: ignore[attr-defined]
        elif key in ("base_body",):
            kwargs[key] = str(value)
        elif key == "steps":
            kwargs[key] = int(value)  # type: ignore[call-overload]
        else:
            kwargs[key] = float(value)  # type: ignore[arg-type]
    return MotionSpec(**kwargs)  # type: ignore[arg-type]
