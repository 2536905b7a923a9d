"""The robot the controller knows: an MJCF model plus a TOML spec of what to control.

`RobotSpec` is the TOML next to the MJCF (`qpservo/robots/{name}.toml`): controlled
joints, fingertip marker sites, limits, the gripper's set-points. It is the one loader of
a robot description: the controller, the service and the sim all read it. `RobotModel`
wraps a `mink.Configuration` and gives what the image features need: frame poses in the
world and world-frame point Jacobians (`mujoco.mj_jac`; mink's frame Jacobian is in the
LOCAL frame).

Joints a joint state does not mention (a floating base, say) stay at their reference
value: image features are relative to cameras on the same tree, so they cancel.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mink
import mujoco
import numpy as np

from qpservo.errors import InvalidInputError, RobotModelError

ROBOTS_DIR = Path(__file__).parent / "robots"
WORLD_FRAME = "world"
_SCALAR_JOINT_TYPES = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))


GRIPPER_UNITS = ("m", "rad")
"""Finger units: prismatic fingers (the Panda) in metres, hinge fingers (Atlas) in radians."""


@dataclass(frozen=True)
class GripperSpec:
    """The hand as its actuator drives it: the set-point when `open` and when closed, and how
    fast the set-point moves (the hand's closing speed), in the fingers' `unit` [m or rad, per s].

    TOML: `gripper_open_{unit}`, `gripper_closed_{unit}`, `gripper_speed_{unit}_s`.
    """

    open_position: float
    closed_position: float
    speed_per_s: float
    unit: str

    def position(self, action: str) -> float:
        """The set-point of gripper action `open` or `close`."""
        if action == "open":
            return self.open_position
        if action == "close":
            return self.closed_position
        raise InvalidInputError(f"gripper action must be 'open' or 'close', got {action!r}")


@dataclass(frozen=True, eq=False)
class RobotSpec:
    """What the controller knows about a robot besides its kinematic tree.

    Attributes:
        name: robot kind (`panda`, `atlas`).
        mjcf_path: the MJCF model.
        controlled_joints: joints the controller commands, in command order.
        fingertip_sites: the two fingertip marker sites (image features).
        tcp_site: fingertip centre (evaluation only).
        gripper_joints: finger joints (reported, never commanded by the QP).
        velocity_limits_rad_s, acceleration_limits_rad_s2: per controlled joint.
        gripper: the hand's set-points and speed; None for a robot without finger joints.
        extra: the rest of the TOML (robot-specific sections).
    """

    name: str
    mjcf_path: Path
    controlled_joints: tuple[str, ...]
    fingertip_sites: tuple[str, str]
    tcp_site: str
    gripper_joints: tuple[str, ...]
    velocity_limits_rad_s: np.ndarray
    acceleration_limits_rad_s2: np.ndarray
    gripper: GripperSpec | None = None
    extra: Mapping[str, Any] = field(default_factory=dict)

    @property
    def default_config_path(self) -> Path | None:
        """`qpservo/robots/{name}.config.toml`: the service defaults for this robot, if any."""
        path = ROBOTS_DIR / f"{self.name}.config.toml"
        return path if path.is_file() else None

    @classmethod
    def load(cls, name_or_path: str | Path) -> RobotSpec:
        """Load `qpservo/robots/{name}.toml`, or a TOML file given by path.

        Raises:
            RobotModelError: no such robot or file, invalid TOML, a missing or malformed field.
        """
        path = Path(name_or_path)
        if path.suffix != ".toml":
            path = ROBOTS_DIR / f"{name_or_path}.toml"
        if not path.is_file():
            known = sorted(p.stem for p in ROBOTS_DIR.glob("*.toml") if "." not in p.stem)
            raise RobotModelError(f"unknown robot {name_or_path!r}: expected one of {known} or a .toml path")
        try:
            with path.open("rb") as f:
                data = tomllib.load(f)
        except tomllib.TOMLDecodeError as exc:
            raise RobotModelError(f"{path}: invalid TOML: {exc}") from exc
        try:
            limits = data["limits"]
            joints = tuple(data["controlled_joints"])
            spec = cls(
                name=str(data["name"]),
                mjcf_path=path.parent / data["mjcf"],
                controlled_joints=joints,
                fingertip_sites=(data["fingertip_sites"][0], data["fingertip_sites"][1]),
                tcp_site=str(data["tcp_site"]),
                gripper_joints=tuple(data.get("gripper_joints", ())),
                velocity_limits_rad_s=np.asarray(limits["velocity_rad_s"], dtype=float),
                acceleration_limits_rad_s2=np.asarray(limits["acceleration_rad_s2"], dtype=float),
                gripper=_gripper(path, data),
                extra={k: v for k, v in data.items() if k not in _SPEC_KEYS},
            )
        except (KeyError, IndexError, TypeError, ValueError) as exc:
            raise RobotModelError(f"{path}: missing or malformed field ({exc!r})") from exc
        for name in ("velocity_limits_rad_s", "acceleration_limits_rad_s2"):
            values = getattr(spec, name)
            if values.shape != (len(joints),) or np.any(values <= 0):
                raise RobotModelError(f"{path}: {name} needs {len(joints)} positive values")
        if spec.gripper_joints and spec.gripper is None:
            raise RobotModelError(f"{path}: gripper_joints need the hand's set-points: "
                                  f"{', '.join(_gripper_keys('m'))} (or the same in rad)")
        return spec


def _gripper_keys(unit: str) -> tuple[str, str, str]:
    return f"gripper_open_{unit}", f"gripper_closed_{unit}", f"gripper_speed_{unit}_s"


def _gripper(path: Path, data: Mapping[str, Any]) -> GripperSpec | None:
    """The `GripperSpec` of a robot TOML: all three keys in one unit, or none of them."""
    present = {unit: [k for k in _gripper_keys(unit) if k in data] for unit in GRIPPER_UNITS}
    units = [unit for unit, keys in present.items() if keys]
    if not units:
        return None
    if len(units) > 1:
        raise RobotModelError(f"{path}: gripper set-points mix units {units}: give them all in m or all in rad")
    unit = units[0]
    keys = _gripper_keys(unit)
    if len(present[unit]) != len(keys):
        raise RobotModelError(f"{path}: the gripper needs all of {list(keys)}, got {present[unit]}")
    values = [data[k] for k in keys]
    for key, value in zip(keys, values, strict=True):
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise RobotModelError(f"{path}: {key} must be a finite number, got {value!r}")
    open_position, closed_position, speed = (float(v) for v in values)
    if speed <= 0.0:
        raise RobotModelError(f"{path}: {keys[2]} must be positive, got {speed}")
    return GripperSpec(open_position, closed_position, speed, unit)


_SPEC_KEYS = {
    "name", "mjcf", "controlled_joints", "fingertip_sites", "tcp_site", "gripper_joints", "limits",
    *(key for unit in GRIPPER_UNITS for key in _gripper_keys(unit)),
}


class RobotModel:
    """Kinematics of one robot at one configuration (not thread-safe: one per controller)."""

    def __init__(self, spec: RobotSpec, model: mujoco.MjModel | None = None) -> None:
        self.spec = spec
        self.model = model if model is not None else mujoco.MjModel.from_xml_path(str(spec.mjcf_path))
        self.configuration = mink.Configuration(self.model)
        m = self.model
        self._joint_ids = {m.joint(i).name: i for i in range(m.njnt) if m.joint(i).name}
        for joint in (*spec.controlled_joints, *spec.gripper_joints):
            if joint not in self._joint_ids:
                raise RobotModelError(f"{spec.name}: joint {joint!r} is not in {spec.mjcf_path.name}")
            if int(m.jnt_type[self._joint_ids[joint]]) not in _SCALAR_JOINT_TYPES:
                raise RobotModelError(f"{spec.name}: joint {joint!r} must be a hinge or slide joint")
        for site in (*spec.fingertip_sites, spec.tcp_site):
            if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, site) < 0:
                raise RobotModelError(f"{spec.name}: site {site!r} is not in {spec.mjcf_path.name}")
        self.controlled_dofs = np.array(
            [m.jnt_dofadr[self._joint_ids[j]] for j in spec.controlled_joints], dtype=int
        )
        self.controlled_qpos = np.array(
            [m.jnt_qposadr[self._joint_ids[j]] for j in spec.controlled_joints], dtype=int
        )
        ranges = np.array([m.jnt_range[self._joint_ids[j]] for j in spec.controlled_joints])
        self.q_min = ranges[:, 0].copy()
        self.q_max = ranges[:, 1].copy()
        self.scalar_joints = tuple(
            name for name, jid in self._joint_ids.items()
            if int(m.jnt_type[jid]) in _SCALAR_JOINT_TYPES
        )
        self._qpos_of: dict[tuple[str, ...], np.ndarray] = {}
        self._jacp = np.zeros((3, m.nv))
        self._jacr = np.zeros((3, m.nv))

    @property
    def nv(self) -> int:
        return int(self.model.nv)

    @property
    def data(self) -> mujoco.MjData:
        return self.configuration.data

    @property
    def q_controlled(self) -> np.ndarray:
        return np.asarray(self.configuration.q[self.controlled_qpos], dtype=float).copy()

    def set_joint_positions(self, names: Sequence[str], positions: np.ndarray) -> None:
        """Set named joint positions [rad or m] and run forward kinematics.

        Raises:
            InvalidInputError: unknown joint, count mismatch, or non-finite value.
        """
        positions = np.asarray(positions, dtype=float)
        if positions.shape != (len(names),):
            raise InvalidInputError(
                f"expected one position per joint name ({len(names)}), got shape {positions.shape}"
            )
        if not np.isfinite(positions).all():
            raise InvalidInputError(f"joint positions must be finite, got {positions.tolist()}")
        key = tuple(names)
        qpos = self._qpos_of.get(key)
        if qpos is None:  # looked up once per list of names
            unknown = [name for name in names if name not in self._joint_ids]
            if unknown:
                raise InvalidInputError(f"unknown joint {unknown[0]!r}: expected names from {list(self.scalar_joints)}")
            qpos = self._qpos_of[key] = np.array([self.model.jnt_qposadr[self._joint_ids[n]] for n in names], int)
        self.data.qpos[qpos] = positions
        # forward kinematics and what `mj_jac` needs (mink's `Configuration.update` without its
        # equality-constraint rows, which the controller has no use for)
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)

    def set_controlled_positions(self, q_controlled: np.ndarray) -> None:
        """Set the controlled joints (command order) and run forward kinematics."""
        self.set_joint_positions(self.spec.controlled_joints, q_controlled)

    def frame_pose(self, frame: str) -> tuple[np.ndarray, np.ndarray]:
        """World position (3,) and rotation (3, 3) of `world`, a site or a body."""
        if frame == WORLD_FRAME:
            return np.zeros(3), np.eye(3)
        kind, idx = self.frame_id(frame)
        if kind == "site":
            return self.data.site_xpos[idx].copy(), self.data.site_xmat[idx].reshape(3, 3).copy()
        return self.data.xpos[idx].copy(), self.data.xmat[idx].reshape(3, 3).copy()

    def site_position(self, site: str) -> np.ndarray:
        """World position (3,) of a site [m]."""
        return self.frame_pose(site)[0]

    def point_jacobian(self, frame: str, point_world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World-frame Jacobians (3, nv) of a point fixed to `frame`: linear and angular."""
        if frame == WORLD_FRAME:
            return np.zeros((3, self.nv)), np.zeros((3, self.nv))
        kind, idx = self.frame_id(frame)
        body = int(self.model.site_bodyid[idx]) if kind == "site" else idx
        mujoco.mj_jac(self.model, self.data, self._jacp, self._jacr, np.asarray(point_world, float), body)
        return self._jacp.copy(), self._jacr.copy()

    def frame_id(self, frame: str) -> tuple[str, int]:
        """(`site` or `body`, its MuJoCo id) of a frame name (not `world`)."""
        sid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, frame)
        if sid >= 0:
            return "site", sid
        bid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, frame)
        if bid >= 0:
            return "body", bid
        raise RobotModelError(
            f"frame {frame!r} is not 'world', a site or a body of {self.spec.mjcf_path.name}"
        )
