"""`qpservo sim --perturb FILE`: a world that is not the controller's model (INTERFACE.md section 5).

A TOML file; every field is optional and zero or absent means ideal. The sim applies it,
the controller is never told (it sees only what is published); `sim/truth` stays true.

    seed                       the draws below (default: the sim's --seed)
    [kinematics]
    joint_offset_rad           each controlled joint's zero is off by N(0, this): the published
                               position is the true one plus this joint's offset
    link_length_error_m        each robot body's offset from its parent (bodies under the
                               world excepted) lengthened along itself by N(0, this), in the
                               SIM's copy of the model
    [cameras]                  the true cameras differ from the published camera info:
    position_error_m           published pose off by exactly this, in a random direction,
    rotation_error_deg         ... and by exactly this rotation about a random axis
    focal_error_frac           published fx, fy each scaled by 1 + N(0, this)
    principal_error_px         published (cx, cy) off by exactly this, in a random direction
    distortion_k1              the true lens's radial k1 (OpenCV model), never announced;
                               signed (> 0 pincushion, < 0 barrel)
    [images]
    noise_std                  Gaussian pixel noise, 0-255 scale, per pixel and frame
    blur_px                    Gaussian blur sigma [px] (before the noise)
    [joint_state]
    noise_std_rad              N(0, this) on each published position, per joint and frame
    delay_s                    the published state is the one of this long ago (sim time)
    [transport]
    image_delay_s              images reach the network this late (real time: wall clock;
                               lockstep: rounded to whole frames)
    frame_drop                 fraction of frame pairs never published (in [0, 1))

`--calib-error-mm MM --calib-error-deg DEG` is the shorthand for `[cameras]
position_error_m = MM / 1000, rotation_error_deg = DEG` (they add to a file's values).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from qpservo.errors import InvalidConfigError

PROFILES_DIR = Path(__file__).parent / "perturbations"
REALISTIC = PROFILES_DIR / "realistic.toml"
"""The shipped "realistic" profile (`qpservo demo --realistic`, the eval)."""


@dataclass(frozen=True)
class KinematicErrors:
    """`[kinematics]` [rad, m]."""

    joint_offset_rad: float = 0.0
    link_length_error_m: float = 0.0


@dataclass(frozen=True)
class CameraErrors:
    """`[cameras]` [m, deg, fraction, px, -]."""

    position_error_m: float = 0.0
    rotation_error_deg: float = 0.0
    focal_error_frac: float = 0.0
    principal_error_px: float = 0.0
    distortion_k1: float = 0.0


@dataclass(frozen=True)
class ImageErrors:
    """`[images]` [0-255, px]."""

    noise_std: float = 0.0
    blur_px: float = 0.0


@dataclass(frozen=True)
class JointStateErrors:
    """`[joint_state]` [rad, s]."""

    noise_std_rad: float = 0.0
    delay_s: float = 0.0


@dataclass(frozen=True)
class TransportErrors:
    """`[transport]` [s, fraction]."""

    image_delay_s: float = 0.0
    frame_drop: float = 0.0


SIGNED = {("cameras", "distortion_k1")}
"""The only fields that may be negative."""
LIMITS = {("transport", "frame_drop"): 1.0}
"""Fields that must stay below a bound (exclusive)."""


@dataclass(frozen=True)
class Perturbation:
    """A parsed `--perturb` file (module docstring); `Perturbation()` is the ideal world."""

    seed: int | None = None
    kinematics: KinematicErrors = field(default_factory=KinematicErrors)
    cameras: CameraErrors = field(default_factory=CameraErrors)
    images: ImageErrors = field(default_factory=ImageErrors)
    joint_state: JointStateErrors = field(default_factory=JointStateErrors)
    transport: TransportErrors = field(default_factory=TransportErrors)

    @property
    def ideal(self) -> bool:
        """Nothing is perturbed."""
        return all(getattr(getattr(self, s), f.name) == 0.0 for s in SECTIONS for f in fields(SECTIONS[s]))

    def with_calibration_error(self, error_mm: float, error_deg: float) -> Perturbation:
        """This plus the `--calib-error-mm/-deg` shorthand (added to `[cameras]`)."""
        if error_mm < 0.0 or error_deg < 0.0:
            raise InvalidConfigError(f"calibration errors must be >= 0, got {error_mm} mm, {error_deg} deg")
        cams = replace(self.cameras, position_error_m=self.cameras.position_error_m + error_mm / 1000.0,
                       rotation_error_deg=self.cameras.rotation_error_deg + error_deg)
        return replace(self, cameras=cams)

    def seed_or(self, default: int) -> int:
        """The file's seed, else `default` (the sim's `--seed`)."""
        return default if self.seed is None else self.seed


SECTIONS: dict[str, type] = {"kinematics": KinematicErrors, "cameras": CameraErrors, "images": ImageErrors,
                             "joint_state": JointStateErrors, "transport": TransportErrors}


def parse_perturbation(data: dict[str, Any], source: str = "perturbation") -> Perturbation:
    """Validate a parsed TOML table: known sections and keys only, numbers, >= 0 (k1 signed),
    `frame_drop` < 1, `seed` an integer.

    Raises:
        InvalidConfigError: naming the offending key and what it takes.
    """
    unknown = sorted(set(data) - {"seed", *SECTIONS})
    if unknown:
        raise InvalidConfigError(f"{source}: unknown keys {unknown}; known: seed, {', '.join(SECTIONS)}")
    seed = data.get("seed")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise InvalidConfigError(f"{source}: seed must be a non-negative integer, got {seed!r}")
    parts: dict[str, Any] = {}
    for name, cls in SECTIONS.items():
        table = data.get(name, {})
        if not isinstance(table, dict):
            raise InvalidConfigError(f"{source}: [{name}] must be a table, got {type(table).__name__}")
        known = [f.name for f in fields(cls)]
        extra = sorted(set(table) - set(known))
        if extra:
            raise InvalidConfigError(f"{source}: unknown keys {extra} in [{name}]; known: {', '.join(known)}")
        values = {key: _number(table[key], name, key, source) for key in table}
        parts[name] = cls(**values)
    return Perturbation(seed=seed, **parts)


def _number(value: Any, section: str, key: str, source: str) -> float:
    where = f"{source}: [{section}] {key}"
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InvalidConfigError(f"{where} must be a finite number, got {value!r}")
    if value < 0.0 and (section, key) not in SIGNED:
        raise InvalidConfigError(f"{where} must be >= 0, got {value}")
    bound = LIMITS.get((section, key))
    if bound is not None and value >= bound:
        raise InvalidConfigError(f"{where} must be < {bound:g}, got {value}")
    return float(value)


def load_perturbation(path: str | Path) -> Perturbation:
    """Read and validate a `--perturb` TOML file (`realistic`: the shipped profile)."""
    file = REALISTIC if str(path) == "realistic" else Path(path)
    if not file.is_file():
        raise InvalidConfigError(f"perturbation file {file} does not exist")
    try:
        data = tomllib.loads(file.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise InvalidConfigError(f"perturbation {file}: invalid TOML: {exc}") from exc
    return parse_perturbation(data, str(file))
