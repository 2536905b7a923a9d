"""Typed, validated configuration (frozen dataclasses), loaded from TOML.

Every field has a documented default; `load_config(path)` overrides any subset and
rejects unknown keys, wrong types and out-of-range values with a clear message.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from qpservo.errors import InvalidConfigError
from qpservo.messages import MAX_QUEUE_IDS

COMMAND_OUTPUTS = ("velocity", "acceleration", "both")


class ControlMode(enum.StrEnum):
    """The control law `Controller` runs; the configuration value is the lower-case name."""

    QP = "qp"
    """The constrained QP (every limit)."""
    PINV = "pinv"
    """The paper's law (Eq. 8), `v = -(alpha / dt) J^+ e` (damped least squares), clipped to the joint box."""
    PBVS = "pbvs"
    """Baseline: triangulate the target once, servo the model's TCP there under the limits."""


class GainSchedule(enum.StrEnum):
    """How the image task's gain is chosen each frame (`qpservo.control.gain`)."""

    FIXED = "fixed"
    """`alpha` at every error."""
    ADAPTIVE = "adaptive"
    """ViSP's adaptive gain: `alpha_at_zero` at zero error, falling to `alpha` at large ones."""


class AfterConvergence(enum.StrEnum):
    """What the controller does once a target is reached."""

    BRAKE = "brake"
    """Stop and hold until the next target."""
    TRACK = "track"
    """Keep servoing the image error while reporting converged (moving targets or cameras)."""


Choice = TypeVar("Choice", bound=enum.Enum)


def parse_choice(choices: type[Choice], name: str, value: object) -> Choice:
    """`value` (a member or its value, e.g. the string from TOML) as a member of `choices`.

    Raises:
        InvalidConfigError: `value` is none of them; the message lists the valid values.
    """
    try:
        return choices(value)
    except ValueError:
        valid = [member.value for member in choices]
        raise InvalidConfigError(f"{name} must be one of {valid}, got {value!r}") from None


@dataclass(frozen=True)
class ControllerConfig:
    """Gains, weights, limit margins and tolerances of `Controller`.

    Attributes:
        mode: `qp` (the constrained QP), `pinv` (the paper's law, Eq. 8, as damped least
            squares, its command clipped to the joint velocity box), or
            `pbvs` (baseline: triangulate the target with the calibration, servo the
            model's TCP to it under the same limits; points only).
        solver: the QP backend (`qpservo.control.qp_backends`): `osqp` (persistent OSQP,
            the default), `daqp` or `proxsuite` (dense, warm started), any other installed
            qpsolvers backend by name (`proxqp`, ...) or as `qpsolvers-<name>`; another
            name is refused when the controller is built, with the list of valid ones.
        solver_eps: absolute and relative tolerance passed to the solver.
        control_period_s: time each command is applied for (the camera frame period).
        alpha: fraction of the image error corrected per period (mink task gain); with
            the adaptive gain, the fraction at large errors.
        gain_schedule: `fixed` (`alpha`) or `adaptive` (ViSP's `vpAdaptiveGain`,
            `alpha(x) = (a0 - alpha) exp(-a0' x / (a0 - alpha)) + alpha` with `x = || W e ||`
            [px], `a0 = alpha_at_zero`, `a0' = alpha_slope_per_px`; image laws only).
        alpha_at_zero: the adaptive gain at zero error (>= alpha).
        alpha_slope_per_px: how fast the adaptive gain falls from `alpha_at_zero` at zero
            error [1/px]: `(alpha_at_zero - alpha) / alpha_slope_per_px` px is its scale.
        max_feature_speed_px_s: cap on each camera's commanded feature speed.
        max_angle_speed_rad_s: cap on the commanded in-image angle speed.
        angle_weight_px_per_rad: weight of 1 rad of angle error against 1 px.
        posture_cost: weight of the posture task that keeps the null space near the start.
        posture_gain: fraction of the posture error corrected per period.
        damping_cost: weight of joint-velocity damping [px per rad].
        pinv_damping_px_per_rad: `pinv` mode's damping `lambda` of `J^+` (damped least
            squares, `qpservo.control.laws.pinv`): directions the features move less than
            `lambda` px per rad are not chased.
        lm_damping: Levenberg-Marquardt damping of the image task (mink), scaled by the
            squared step error: tames joint speeds near singular, out-of-reach targets.
        position_margin_rad: distance kept from every joint's range.
        fov_margin_px: distance kept between every fingertip feature and the image border.
        fov_gain: fraction of the distance to the field-of-view bound allowed per period.
        min_fingertip_separation_ratio: image distance between the fingertips kept above
            this fraction of its value with the fingers parallel to the image plane.
        max_tcp_speed_m_s: cap on the commanded TCP speed in `pbvs` mode.
        pbvs_tolerance_m: `pbvs` counts the target reached this close (model TCP).
        tolerance_px: each camera's point error counted as reached.
        tolerance_angle_deg: each camera's angle error counted as reached.
        settle_frames: consecutive frames within tolerance to declare convergence.
        after_convergence: `brake` (stop and hold) or `track` (keep servoing the image
            error while reporting converged: for targets or cameras that move).
        stall_window_s: no progress for this long means the target is unreachable.
        stall_min_improvement_px: progress smaller than this does not count.
        stall_min_improvement_frac: ... nor smaller than this fraction of the best error.
        velocity_feedback_1_s: with acceleration output, the command is
            `(v - v_prev) / dt + k (v_prev - qdot_measured)`: a robot that integrates the
            accelerations (Atlas's whole-body controller) otherwise keeps any velocity the
            controller did not know about (the noisy first measurement, a disturbance) as
            a constant drift. 0 disables it [1/s].
    """

    mode: ControlMode = ControlMode.QP
    solver: str = "osqp"
    solver_eps: float = 1e-5
    control_period_s: float = 1.0 / 30.0
    alpha: float = 0.12
    gain_schedule: GainSchedule = GainSchedule.FIXED
    alpha_at_zero: float = 0.3
    alpha_slope_per_px: float = 0.018
    max_feature_speed_px_s: float = 300.0
    max_angle_speed_rad_s: float = 1.0
    angle_weight_px_per_rad: float = 100.0
    posture_cost: float = 0.05
    posture_gain: float = 0.02
    damping_cost: float = 0.5
    lm_damping: float = 1.0
    pinv_damping_px_per_rad: float = 1.0
    position_margin_rad: float = 0.05
    fov_margin_px: float = 12.0
    fov_gain: float = 0.2
    min_fingertip_separation_ratio: float = 0.5
    max_tcp_speed_m_s: float = 0.3
    pbvs_tolerance_m: float = 0.001
    tolerance_px: float = 2.0
    tolerance_angle_deg: float = 2.0
    settle_frames: int = 5
    after_convergence: AfterConvergence = AfterConvergence.BRAKE
    stall_window_s: float = 1.5
    stall_min_improvement_px: float = 0.3
    stall_min_improvement_frac: float = 0.02
    velocity_feedback_1_s: float = 0.0

    def __post_init__(self) -> None:
        # strings (TOML, JSON, keyword arguments) become members; anything else is refused
        object.__setattr__(self, "mode", parse_choice(ControlMode, "mode", self.mode))
        object.__setattr__(
            self, "after_convergence", parse_choice(AfterConvergence, "after_convergence", self.after_convergence)
        )
        object.__setattr__(self, "gain_schedule", parse_choice(GainSchedule, "gain_schedule", self.gain_schedule))
        _check_range(self, "alpha", 0.0, 1.0, low_open=True)
        _check_range(self, "alpha_at_zero", 0.0, 1.0, low_open=True)
        if self.gain_schedule is GainSchedule.ADAPTIVE and self.alpha_at_zero < self.alpha:
            raise InvalidConfigError(
                f"alpha_at_zero must be >= alpha ({self.alpha}) with the adaptive gain, got {self.alpha_at_zero}"
            )
        _check_range(self, "fov_gain", 0.0, 1.0, low_open=True)
        _check_range(self, "posture_gain", 0.0, 1.0)
        _check_range(self, "min_fingertip_separation_ratio", 0.0, 1.0)
        for name in (
            "solver_eps", "control_period_s", "max_feature_speed_px_s", "max_angle_speed_rad_s",
            "angle_weight_px_per_rad", "pinv_damping_px_per_rad", "tolerance_px",
            "max_tcp_speed_m_s", "pbvs_tolerance_m", "tolerance_angle_deg", "stall_window_s",
        ):
            _check_range(self, name, 0.0, math.inf, low_open=True)
        for name in (
            "posture_cost", "damping_cost", "lm_damping", "position_margin_rad", "fov_margin_px",
            "stall_min_improvement_px", "stall_min_improvement_frac", "velocity_feedback_1_s", "alpha_slope_per_px",
        ):
            _check_range(self, name, 0.0, math.inf)
        if self.settle_frames < 1:
            raise InvalidConfigError(f"settle_frames must be >= 1, got {self.settle_frames}")


def _check_range(obj: Any, name: str, lo: float, hi: float, low_open: bool = False) -> None:
    value = getattr(obj, name)
    ok = (lo < value if low_open else lo <= value) and value <= hi and math.isfinite(value)
    if not ok:
        bracket = "(" if low_open else "["
        raise InvalidConfigError(f"{name} must be in {bracket}{lo}, {hi}], got {value!r}")


def from_mapping(cls: type, data: dict[str, Any], where: str) -> Any:
    """Build dataclass `cls` from a mapping, checking keys and value types against the defaults."""
    defaults = cls()
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise InvalidConfigError(f"{where}: unknown keys {unknown}; expected some of {names}")
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        default = getattr(defaults, key)
        if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
            if abs(value) > sys.float_info.max:
                raise InvalidConfigError(f"{where}.{key} must be a number within +-1.8e308, "
                                         f"got an integer of {len(str(abs(value)))} digits")
            value = float(value)
        if isinstance(default, enum.Enum):
            value = parse_choice(type(default), f"{where}.{key}", value)
        if type(value) is not type(default):
            raise InvalidConfigError(
                f"{where}.{key} must be {type(default).__name__}, got {type(value).__name__} {value!r}"
            )
        kwargs[key] = value
    return cls(**kwargs)


@dataclass(frozen=True)
class ServiceConfig:
    """Timeouts, rates and outputs of `qpservo serve`.

    Attributes:
        stale_timeout_s: no fresh image pair or joint state for this long halts.
        status_rate_hz: status publications per second (and on every change).
        command_output: publish `velocity`, `acceleration` or `both` commands.
        joint_filter_frames: rolling average over this many joint states, lag-compensated
            (`qpservo.service.joint_filter`; 1: none).
        track_target: follow the clicked target from frame to frame (moving cameras).
        grasp_settle_s: after a gripper action, the fingers must be still this long.
        grasp_timeout_s: a gripper action is done after this long in any case.
        max_queue: targets the queue holds behind the active one; one more is refused
            (`queue_full`) and nothing queued is lost.
    """

    stale_timeout_s: float = 0.2
    status_rate_hz: float = 30.0
    command_output: str = "velocity"
    joint_filter_frames: int = 1
    track_target: bool = False
    grasp_settle_s: float = 0.3
    grasp_timeout_s: float = 3.0
    max_queue: int = 32

    def __post_init__(self) -> None:
        if self.command_output not in COMMAND_OUTPUTS:
            raise InvalidConfigError(f"command_output must be one of {COMMAND_OUTPUTS}, got {self.command_output!r}")
        for name in ("stale_timeout_s", "status_rate_hz", "grasp_settle_s", "grasp_timeout_s"):
            _check_range(self, name, 0.0, math.inf, low_open=True)
        if isinstance(self.max_queue, bool) or not isinstance(self.max_queue, int) \
                or not 1 <= self.max_queue <= MAX_QUEUE_IDS:
            raise InvalidConfigError(f"max_queue must be an integer in [1, {MAX_QUEUE_IDS}], got {self.max_queue!r}")
        if not 1 <= self.joint_filter_frames <= 100:
            raise InvalidConfigError(f"joint_filter_frames must be in [1, 100], got {self.joint_filter_frames}")


@dataclass(frozen=True)
class Config:
    """The whole configuration file: `[controller]` and `[service]` tables."""

    controller: ControllerConfig = field(default_factory=ControllerConfig)
    service: ServiceConfig = field(default_factory=ServiceConfig)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-serialisable values (choices as their strings, as in the TOML)."""
        return dataclasses.asdict(self, dict_factory=_plain_values)


def _plain_values(items: list[tuple[str, Any]]) -> dict[str, Any]:
    return {key: value.value if isinstance(value, enum.Enum) else value for key, value in items}


def load_config(path: Path | None) -> Config:
    """Load a TOML configuration; `None` gives the defaults."""
    if path is None:
        return Config()
    try:
        with Path(path).open("rb") as f:
            data = tomllib.load(f)
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise InvalidConfigError(f"cannot read configuration {path}: {exc}") from exc
    sections = {f.name: f for f in dataclasses.fields(Config)}
    unknown = sorted(set(data) - set(sections))
    if unknown:
        raise InvalidConfigError(f"{path}: unknown sections {unknown}; expected {sorted(sections)}")
    kwargs = {}
    for name, value in data.items():
        if not isinstance(value, dict):
            raise InvalidConfigError(f"{path}: [{name}] must be a table")
        kwargs[name] = from_mapping(type(getattr(Config(), name)), value, f"{path}: [{name}]")
    return Config(**kwargs)
