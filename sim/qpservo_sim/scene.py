"""Scenes: a TOML file that composes a MuJoCo model around a robot description.

A scene names the robot (`qpservo/robots/{robot}.xml` + `.toml`, never copied, read by
`qpservo.robot.RobotSpec` as the controller reads it) and its gripper actuator, a
stage (an MJCF snippet: floor, table, lights), objects (MJCF snippets attached at
a pose, each with a body `object` and a site `marker`), the cameras and the start
pose. Snippet paths resolve against the scene file's folder, then `sim/assets/`.
Copy a file from `sim/scenes/` and edit it to make a new scene.

Cameras are given by position, look-at point and up vector in their parent frame
(`world` or a body), and a vertical field of view. MuJoCo cameras look along -z
with y up; `scene_camera_quat` builds that frame: z_cam = -forward,
x_cam = forward x up (image right), y_cam = z_cam x x_cam.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from qpservo.errors import InvalidConfigError, RobotModelError
from qpservo.robot import RobotSpec
from qpservo_sim.motion import MotionSpec, parse_motion

SCENES_DIR = Path(__file__).parent / "scenes"
ASSETS_DIR = Path(__file__).parent / "assets"
OBJECT_BODY = "object"
MARKER_SITE = "marker"
DEFAULT_QUALITY = (("shadowsize", 0), ("offsamples", 0), ("numslices", 16), ("numstacks", 8))
"""`<visual><quality>` for CPU rendering: no shadows, no multisampling, coarser spheres."""


@dataclass(frozen=True)
class CameraSpec:
    """A pinhole camera in the scene (pose in `parent`, `world` or a body name) [m, deg, px]."""

    name: str
    pos: tuple[float, float, float]
    look_at: tuple[float, float, float]
    up: tuple[float, float, float]
    fovy_deg: float
    width: int
    height: int
    parent: str = "world"


@dataclass(frozen=True)
class ObjectSpec:
    """An MJCF snippet attached at `pos` [m], turned by intrinsic xyz Euler angles
    `euler_deg`, or, if `face` is given, turned about +z so that its +x points at `face`."""

    name: str
    mjcf: Path
    pos: tuple[float, float, float]
    euler_deg: tuple[float, float, float]
    face: tuple[float, float, float] | None = None

    def quat(self) -> np.ndarray:
        """Orientation (w, x, y, z) of the snippet's frame in the world."""
        if self.face is None:
            return euler_xyz_quat(self.euler_deg)
        dx, dy = self.face[0] - self.pos[0], self.face[1] - self.pos[1]
        return euler_xyz_quat((0.0, 0.0, math.degrees(math.atan2(dy, dx))))


IMAGE_ENCODINGS = ("rgb8", "mono8")


@dataclass(frozen=True)
class JointNoiseSpec:
    """`[joint_state]`: zero-mean Gaussian noise on the published (not the true) joint state,
    standard deviations [rad or m, rad/s or m/s]."""

    position_std: float = 0.0
    velocity_std: float = 0.0


@dataclass(frozen=True)
class Scene:
    """A parsed scene file. `build_spec()` composes the MuJoCo model.

    `robot` is the robot's description; `gripper_actuator` (the scene's `[robot]`) the
    actuator the sim drives to the robot's gripper set-points ("" for none).
    """

    name: str
    description: str
    source: Path
    robot: RobotSpec
    stage: Path | None
    cameras: tuple[CameraSpec, ...]
    objects: tuple[ObjectSpec, ...]
    start_q: dict[str, float]
    start_gripper: str
    timestep_s: float
    impratio: float = 10.0
    elliptic_cone: bool = True
    quality: tuple[tuple[str, int], ...] = DEFAULT_QUALITY
    image_encoding: str = "rgb8"
    motion: MotionSpec | None = None
    joint_noise: JointNoiseSpec = field(default_factory=lambda: JointNoiseSpec())
    gripper_actuator: str = ""

    def build_spec(self) -> mujoco.MjSpec:
        """The robot spec with stage, objects and cameras attached; CPU-cheap visuals."""
        spec = mujoco.MjSpec.from_file(str(self.robot.mjcf_path))
        for key in list(spec.keys):  # robot keyframes do not fit once objects add joints
            spec.delete(key)
        if self.motion is not None:  # a scripted base: its free joint becomes a mocap pose
            base = spec.body(self.motion.base_body)
            if base is None or base.parent.name != "world":
                raise InvalidConfigError(
                    f"scene {self.name}: motion base_body {self.motion.base_body!r} must be a "
                    "body directly under the world"
                )
            for joint in list(base.joints):
                spec.delete(joint)
            base.mocap = True
        spec.option.timestep = self.timestep_s
        spec.option.impratio = self.impratio  # stiff friction: grasped objects do not creep
        spec.option.cone = (mujoco.mjtCone.mjCONE_ELLIPTIC if self.elliptic_cone
                            else mujoco.mjtCone.mjCONE_PYRAMIDAL)
        for key, value in self.quality:
            setattr(spec.visual.quality, key, value)
        spec.visual.global_.offwidth = max([640, *(c.width for c in self.cameras)])
        spec.visual.global_.offheight = max([480, *(c.height for c in self.cameras)])
        if self.stage is not None:
            spec.attach(mujoco.MjSpec.from_file(str(self.stage)), prefix="stage/",
                        frame=spec.worldbody.add_frame())
        for obj in self.objects:
            frame = spec.worldbody.add_frame(pos=list(obj.pos), quat=list(obj.quat()))
            spec.attach(mujoco.MjSpec.from_file(str(obj.mjcf)), prefix=f"{obj.name}/",
                        frame=frame)
        for cam in self.cameras:
            parent = spec.worldbody if cam.parent == "world" else spec.body(cam.parent)
            if parent is None:
                raise InvalidConfigError(
                    f"scene {self.name}: camera {cam.name} parent {cam.parent!r} is not a body"
                )
            parent.add_camera(name=cam.name, pos=list(cam.pos),
                              quat=list(scene_camera_quat(cam.pos, cam.look_at, cam.up)),
                              fovy=cam.fovy_deg, resolution=[cam.width, cam.height])
        return spec


def euler_xyz_quat(euler_deg: tuple[float, float, float]) -> np.ndarray:
    """Quaternion (w, x, y, z) of intrinsic x-y-z Euler angles [deg] (MuJoCo's default)."""
    quat = np.array([1.0, 0.0, 0.0, 0.0])
    for axis, angle_deg in enumerate(euler_deg):
        half = math.radians(angle_deg) / 2.0
        q_axis = np.zeros(4)
        q_axis[0] = math.cos(half)
        q_axis[1 + axis] = math.sin(half)
        out = np.zeros(4)
        mujoco.mju_mulQuat(out, quat, q_axis)
        quat = out
    return quat


def scene_camera_quat(pos: Any, look_at: Any, up: Any) -> np.ndarray:
    """Quaternion (w, x, y, z) of a MuJoCo camera at `pos` looking at `look_at`."""
    forward = np.asarray(look_at, float) - np.asarray(pos, float)
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, np.asarray(up, float))
    if np.linalg.norm(right) < 1e-9:
        raise InvalidConfigError(f"camera up {up} is parallel to its view direction")
    right /= np.linalg.norm(right)
    R = np.column_stack([right, np.cross(-forward, right), -forward])
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, R.flatten())
    return quat


def list_scenes() -> list[str]:
    """Names of the built-in scenes."""
    return sorted(p.stem for p in SCENES_DIR.glob("*.toml"))


def scene_path(name_or_file: str | Path) -> Path:
    """A built-in scene name (`ball-1`) or a path to a scene TOML file."""
    path = Path(name_or_file)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise InvalidConfigError(f"scene file {path} does not exist")
        return path
    builtin = SCENES_DIR / f"{name_or_file}.toml"
    if not builtin.is_file():
        raise InvalidConfigError(
            f"unknown scene {name_or_file!r}; built-in scenes: {', '.join(list_scenes())}, "
            "or give a path to a .toml file"
        )
    return builtin


def load_scene(name_or_file: str | Path) -> Scene:
    """Parse a scene file (see module docstring).

    Raises:
        InvalidConfigError: the file is missing, malformed, or names unknown files.
    """
    path = scene_path(name_or_file)
    try:
        data = tomllib.loads(path.read_text())
        return _parse(data, path)
    except tomllib.TOMLDecodeError as exc:
        raise InvalidConfigError(f"scene {path}: invalid TOML: {exc}") from exc
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, InvalidConfigError):
            raise
        raise InvalidConfigError(f"scene {path}: missing or invalid field: {exc!r}") from exc


def _resolve(file: str, scene_file: Path) -> Path:
    for folder in (scene_file.parent, ASSETS_DIR):
        candidate = (folder / file).resolve()
        if candidate.is_file():
            return candidate
    raise InvalidConfigError(
        f"scene {scene_file}: {file} found neither next to the scene nor in {ASSETS_DIR}"
    )


def _vec3(value: Any) -> tuple[float, float, float]:
    x, y, z = (float(v) for v in value)
    return (x, y, z)


def _load_robot(section: dict[str, Any], path: Path) -> tuple[RobotSpec, str]:
    """The scene's `[robot]`: the robot's description (by name) and its gripper actuator."""
    name = str(section["name"])
    if "/" in name or name.endswith(".toml"):
        raise InvalidConfigError(f"scene {path}: robot must be a robot name such as 'panda', got {name!r}")
    try:
        robot = RobotSpec.load(name)
    except RobotModelError as exc:
        raise InvalidConfigError(f"scene {path}: {exc}") from exc
    actuator = str(section.get("gripper_actuator", ""))
    if actuator and robot.gripper is None:
        raise InvalidConfigError(f"scene {path}: gripper_actuator {actuator!r} but robot {name} "
                                 "has no gripper set-points")
    return robot, actuator


def _parse(data: dict[str, Any], path: Path) -> Scene:
    robot, gripper_actuator = _load_robot(data["robot"], path)
    cameras = tuple(
        CameraSpec(
            name=str(c["name"]),
            pos=_vec3(c["pos"]),
            look_at=_vec3(c["look_at"]),
            up=_vec3(c.get("up", (0.0, 0.0, 1.0))),
            fovy_deg=float(c["fovy_deg"]),
            width=int(c.get("width", 640)),
            height=int(c.get("height", 480)),
            parent=str(c.get("parent", "world")),
        )
        for c in data["cameras"]
    )
    objects = tuple(
        ObjectSpec(
            name=str(o["name"]),
            mjcf=_resolve(str(o["mjcf"]), path),
            pos=_vec3(o["pos"]),
            euler_deg=_vec3(o.get("euler_deg", (0.0, 0.0, 0.0))),
            face=_vec3(o["face"]) if "face" in o else None,
        )
        for o in data.get("objects", [])
    )
    start = data.get("start", {})
    start_q = {str(k): float(v) for k, v in start.get("joints", {}).items()}
    # start joints other than the controlled ones (a humanoid's neck, back, other arm) are
    # checked against the compiled model by the World
    gripper = str(start.get("gripper", "open"))
    if gripper not in ("open", "close"):
        raise InvalidConfigError(
            f"scene {path}: start gripper must be open or close, got {gripper!r}"
        )
    stage = data.get("stage")
    quality = dict(DEFAULT_QUALITY) | {str(k): int(v) for k, v in data.get("render", {}).items()}
    unknown_quality = set(quality) - set(dict(DEFAULT_QUALITY))
    if unknown_quality:
        raise InvalidConfigError(
            f"scene {path}: unknown [render] keys {sorted(unknown_quality)}; "
            f"known: {[k for k, _ in DEFAULT_QUALITY]}"
        )
    physics = data.get("physics", {})
    cone = str(physics.get("cone", "elliptic"))
    if cone not in ("elliptic", "pyramidal"):
        raise InvalidConfigError(f"scene {path}: physics.cone must be elliptic or pyramidal")
    encoding = str(data.get("images", {}).get("encoding", "rgb8"))
    if encoding not in IMAGE_ENCODINGS:
        raise InvalidConfigError(f"scene {path}: images.encoding must be one of {IMAGE_ENCODINGS}")
    noise = data.get("joint_state", {})
    unknown_noise = set(noise) - {"position_noise_std", "velocity_noise_std"}
    if unknown_noise or any(float(v) < 0.0 for v in noise.values()):
        raise InvalidConfigError(f"scene {path}: [joint_state] takes position_noise_std and "
                                 "velocity_noise_std >= 0")
    return Scene(
        name=str(data.get("name", path.stem)),
        description=str(data.get("description", "")),
        source=path,
        robot=robot,
        stage=_resolve(str(stage), path) if stage else None,
        cameras=cameras,
        objects=objects,
        start_q=start_q,
        start_gripper=gripper,
        timestep_s=float(physics.get("timestep_s", 0.002)),
        impratio=float(physics.get("impratio", 10.0)),
        elliptic_cone=cone == "elliptic",
        quality=tuple(quality.items()),
        image_encoding=encoding,
        motion=parse_motion(data["motion"]) if "motion" in data else None,
        joint_noise=JointNoiseSpec(float(noise.get("position_noise_std", 0.0)),
                                   float(noise.get("velocity_noise_std", 0.0))),
        gripper_actuator=gripper_actuator,
    )
