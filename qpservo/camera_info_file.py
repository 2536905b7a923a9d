"""Camera info files: a stereo pair's intrinsics and poses, read and written.

Two forms, one content (INTERFACE.md section 2's camera info per camera):

- JSON, what `qpservo calibrate` and `qpservo sim --record` write:
  `{"left": {width, height, K, D, parent_frame, T_parent_camera}, "right": {...}}`.
- YAML as ROS `camera_info_manager` and OpenCV calibration tools write it, read with
  OpenCV's `FileStorage`: `image_width`, `image_height`, `camera_matrix` and
  `distortion_coefficients` (`{rows, cols, data}` or an `opencv-matrix`), plus the two
  fields ROS keeps elsewhere (in tf): `parent_frame` and `T_parent_camera` (4x4, same
  forms). One file holds both cameras under `left:` and `right:`, or each camera has its
  own file (`load_camera_infos([left, right])`).

Every problem is an `InvalidConfigError` naming the file, the camera and the field.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from qpservo.camera import SIDES, PinholeCamera
from qpservo.errors import InvalidCameraError, InvalidConfigError


def load_camera_infos(paths: Sequence[Path]) -> dict[str, PinholeCamera]:
    """Both cameras from one stereo file or two per-camera files (`.json`, `.yaml`, `.yml`)."""
    if len(paths) not in (1, 2):
        raise InvalidConfigError(f"camera info: give one stereo file or two (left, right), got {len(paths)}")
    if len(paths) == 1:
        infos = _read(paths[0])
        missing = [s for s in SIDES if s not in infos]
        if missing:
            raise InvalidConfigError(f"{paths[0]}: a stereo camera info file needs sections 'left' and "
                                     f"'right' (or give one file per camera); missing {missing}")
        return {side: _camera(infos[side], f"{paths[0]} [{side}]") for side in SIDES}
    return {side: _camera(_read(path), f"{path} [{side}]") for side, path in zip(SIDES, paths, strict=True)}


def save_camera_infos(path: Path, cameras: Mapping[str, PinholeCamera]) -> None:
    """Write both cameras to `path`: the stereo JSON form, or for `.yaml`/`.yml` the ROS
    fields in OpenCV's YAML (`load_camera_infos([path])` reads either back)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() not in (".yaml", ".yml"):
        path.write_text(json.dumps({side: cameras[side].to_info() for side in SIDES}, indent=2) + "\n")
        return
    storage = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE | cv2.FILE_STORAGE_FORMAT_YAML)
    for side in SIDES:
        camera = cameras[side]
        storage.startWriteStruct(side, cv2.FILE_NODE_MAP)
        storage.write("image_width", int(camera.width))
        storage.write("image_height", int(camera.height))
        storage.write("camera_matrix", camera.K)
        storage.write("distortion_coefficients", camera.D.reshape(1, 5))
        storage.write("parent_frame", camera.parent_frame)
        storage.write("T_parent_camera", camera.T_parent_cam)
        storage.endWriteStruct()
    storage.release()


def _read(path: Path) -> dict[str, Any]:
    if not path.is_file():
        raise InvalidConfigError(f"camera info file {path} does not exist")
    suffix = path.suffix.lower()
    if suffix == ".json":
        try:
            data = json.loads(path.read_text())
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise InvalidConfigError(f"{path}: not valid JSON ({exc})") from exc
        if not isinstance(data, dict):
            raise InvalidConfigError(f"{path}: expected a JSON object, got {type(data).__name__}")
        return data
    if suffix in (".yaml", ".yml"):
        return _read_yaml(path)
    raise InvalidConfigError(f"camera info file {path}: expected .json, .yaml or .yml")


def _read_yaml(path: Path) -> dict[str, Any]:
    try:
        storage = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ | cv2.FILE_STORAGE_FORMAT_YAML)
    except cv2.error as exc:
        raise InvalidConfigError(f"{path}: not a YAML file OpenCV can read ({exc.err})") from exc
    try:
        if not storage.isOpened():
            raise InvalidConfigError(f"{path}: not a YAML file OpenCV can read")
        root = storage.root()
        sections = {side: root.getNode(side) for side in SIDES}
        if all(node.isMap() for node in sections.values()):
            return {side: _ros_fields(node, f"{path} [{side}]") for side, node in sections.items()}
        return _ros_fields(root, str(path))
    finally:
        storage.release()


def _ros_fields(node: cv2.FileNode, where: str) -> dict[str, Any]:
    """A ROS/OpenCV camera-info YAML node -> the camera info dictionary."""
    width, height = _scalar(node, "image_width", where), _scalar(node, "image_height", where)
    frame = node.getNode("parent_frame")
    return {
        "width": width, "height": height,
        "K": _matrix(node, "camera_matrix", where, (3, 3)),
        "D": _distortion(node, where),
        "parent_frame": frame.string() if frame.isString() else None,
        "T_parent_camera": _matrix(node, "T_parent_camera", where, (4, 4)),
    }


def _scalar(node: cv2.FileNode, key: str, where: str) -> int:
    value = node.getNode(key)
    if not value.isInt():
        raise InvalidConfigError(f"{where}: '{key}' must be an integer number of pixels")
    return int(value.real())


def _numbers(entry: cv2.FileNode) -> list[float]:
    """The numbers of an `opencv-matrix`, a ROS `{rows, cols, data}` or a plain list."""
    if entry.isMap() and not entry.getNode("dt").empty():
        return np.asarray(entry.mat(), dtype=float).ravel().tolist()
    data = entry.getNode("data") if entry.isMap() else entry
    if not data.isSeq() or not all(data.at(i).isReal() or data.at(i).isInt() for i in range(data.size())):
        return []
    return [data.at(i).real() for i in range(data.size())]


def _matrix(node: cv2.FileNode, key: str, where: str, shape: tuple[int, int]) -> list[list[float]]:
    entry = node.getNode(key)
    if entry.empty() or entry.isNone():
        raise InvalidConfigError(f"{where}: '{key}' ({shape[0]}x{shape[1]}) is missing")
    values = _numbers(entry)
    if len(values) != shape[0] * shape[1]:
        raise InvalidConfigError(f"{where}: '{key}' must hold {shape[0]}x{shape[1]} numbers "
                                 f"(rows, cols, data), got {len(values)}")
    return np.array(values).reshape(shape).tolist()


def _distortion(node: cv2.FileNode, where: str) -> list[float]:
    entry = node.getNode("distortion_coefficients")
    if entry.empty() or entry.isNone():
        return [0.0] * 5
    values = _numbers(entry)
    if len(values) not in (4, 5, 8):  # plumb_bob, or OpenCV's rational model cut to 5
        raise InvalidConfigError(f"{where}: 'distortion_coefficients' must hold 4, 5 or 8 numbers "
                                 f"(k1 k2 p1 p2 [k3 ...]), got {len(values)}")
    if len(values) == 8 and any(v != 0.0 for v in values[5:]):
        raise InvalidConfigError(f"{where}: the rational distortion model (k4-k6 non-zero) is not supported")
    return [*values, 0.0][:5]


def _camera(info: Any, where: str) -> PinholeCamera:
    if not isinstance(info, dict):
        raise InvalidConfigError(f"{where}: expected a camera info object, got {type(info).__name__}")
    if info.get("parent_frame") is None:
        raise InvalidConfigError(f"{where}: 'parent_frame' (the robot frame the pose is given in) is missing")
    try:
        return PinholeCamera.from_info(info)
    except InvalidCameraError as exc:
        raise InvalidConfigError(f"{where}: {exc}") from exc
