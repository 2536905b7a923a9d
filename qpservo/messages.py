"""Wire schemas (INTERFACE.md section 2): decode + validate + encode, in one place.

Every decoder takes the raw Zenoh payload and raises `InvalidInputError` with a reason
fit for `{ns}/errors`: oversized payloads, malformed JSON, wrong types, NaN/inf,
out-of-range values, wrong joint names or counts. Every encoder returns UTF-8 JSON.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from qpservo.camera import PinholeCamera
from qpservo.errors import InvalidCameraError, InvalidInputError

MAX_JSON_BYTES = 65536
"""Largest JSON control message accepted [bytes]."""

MAX_IMAGE_SIDE_PX = 8192
ENCODINGS = {"rgb8": 3, "mono8": 1}
TARGET_MODES = ("replace", "queue")
GRIPPER_ACTIONS = ("open", "close")
MAX_TOLERANCE_PX = 100.0
MAX_ID_CHARS = 128


# ------------------------------------------------------------------ primitives
def decode_json(payload: bytes) -> dict[str, Any]:
    """Parse a JSON object of at most `MAX_JSON_BYTES`."""
    if len(payload) > MAX_JSON_BYTES:
        raise InvalidInputError(f"payload of {len(payload)} bytes exceeds the {MAX_JSON_BYTES}-byte limit")
    try:
        message = json.loads(payload) if payload.strip() else {}
    except (UnicodeDecodeError, ValueError) as exc:
        raise InvalidInputError(f"malformed JSON: {exc}") from exc
    if not isinstance(message, dict):
        raise InvalidInputError(f"expected a JSON object, got {type(message).__name__}")
    return message


def number(message: dict[str, Any], key: str, lo: float = -math.inf, hi: float = math.inf) -> float:
    """A finite real `message[key]` in [lo, hi] (booleans are not numbers)."""
    if key not in message:
        raise InvalidInputError(f"missing field {key!r}")
    value = message[key]
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InvalidInputError(f"{key} must be a number, got {type(value).__name__} {value!r:.40}")
    if not math.isfinite(value):
        raise InvalidInputError(f"{key} must be finite, got {value}")
    if not lo <= value <= hi:
        raise InvalidInputError(f"{key} must be in [{lo}, {hi}], got {value}")
    return float(value)


def integer(message: dict[str, Any], key: str, lo: int = 0, hi: int = 2**63 - 1) -> int:
    """An integer `message[key]` in [lo, hi]."""
    value = message.get(key)
    if isinstance(value, bool) or not isinstance(value, int):
        raise InvalidInputError(f"{key} must be an integer, got {type(value).__name__} {value!r:.40}")
    if not lo <= value <= hi:
        raise InvalidInputError(f"{key} must be in [{lo}, {hi}], got {value}")
    return value


def number_list(message: dict[str, Any], key: str, length: int) -> np.ndarray:
    """A list of exactly `length` finite numbers."""
    value = message.get(key)
    if not isinstance(value, list):
        raise InvalidInputError(f"{key} must be a list of {length} numbers, got {type(value).__name__}")
    if len(value) != length:
        raise InvalidInputError(f"{key} must have {length} entries, got {len(value)}")
    if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value):
        raise InvalidInputError(f"{key} must contain only numbers")
    array = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(array)):
        raise InvalidInputError(f"{key} must be finite, got {value}")
    return array


def choice(message: dict[str, Any], key: str, options: Sequence[str | None], default: str | None) -> str | None:
    value = message.get(key, default)
    if value not in options:
        raise InvalidInputError(f"{key} must be one of {list(options)}, got {value!r:.40}")
    return value


def stamp_of(message: dict[str, Any]) -> float:
    return number(message, "stamp") if "stamp" in message else 0.0


def encode(message: dict[str, Any]) -> bytes:
    """UTF-8 JSON (NaN-free: non-finite floats become null)."""
    return json.dumps(_finite(message), allow_nan=False).encode()


def _finite(value: Any) -> Any:
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    if isinstance(value, np.ndarray):
        return _finite(value.tolist())
    if isinstance(value, np.generic):
        return _finite(value.item())
    return value


# ------------------------------------------------------------------ client -> service
@dataclass(frozen=True)
class TargetRequest:
    """A `{ns}/target` message. Pixels are (u, v); the angle is in degrees."""

    id: str
    left_px: tuple[float, float]
    right_px: tuple[float, float]
    angle_deg: float | None
    mode: str
    on_arrival: str | None
    tolerance_px: float


def decode_target(payload: bytes, image_sizes: Sequence[tuple[int, int]], default_id: str) -> TargetRequest:
    """Decode `{ns}/target`; `image_sizes` are (width, height) of the left and right images."""
    message = decode_json(payload)
    pixels = []
    for side, (width, height) in zip(("left", "right"), image_sizes, strict=True):
        uv = number_list(message, side, 2)
        if not (-0.5 <= uv[0] <= width - 0.5 and -0.5 <= uv[1] <= height - 0.5):
            raise InvalidInputError(f"{side} pixel {uv.tolist()} is outside the {width}x{height} image")
        pixels.append((float(uv[0]), float(uv[1])))
    angle = None
    if message.get("angle_deg") is not None:
        angle = number(message, "angle_deg", -360.0, 360.0)
    target_id = message.get("id", default_id)
    if not isinstance(target_id, str) or not 0 < len(target_id) <= MAX_ID_CHARS:
        raise InvalidInputError(f"id must be a string of 1 to {MAX_ID_CHARS} characters, got {target_id!r:.40}")
    tolerance = number(message, "tolerance_px", 0.1, MAX_TOLERANCE_PX) if "tolerance_px" in message else 2.0
    mode = choice(message, "mode", TARGET_MODES, "replace")
    on_arrival = choice(message, "on_arrival", (*GRIPPER_ACTIONS, None), None)
    assert mode is not None
    return TargetRequest(target_id, pixels[0], pixels[1], angle, mode, on_arrival, tolerance)


def encode_target(request: TargetRequest) -> bytes:
    message: dict[str, Any] = {
        "id": request.id,
        "left": list(request.left_px),
        "right": list(request.right_px),
        "mode": request.mode,
        "on_arrival": request.on_arrival,
        "tolerance_px": request.tolerance_px,
    }
    if request.angle_deg is not None:
        message["angle_deg"] = request.angle_deg
    return encode(message)


def decode_gripper(payload: bytes) -> str:
    """`{ns}/gripper` and `{ns}/command/gripper`: `{"action": "open"|"close"}`."""
    action = choice(decode_json(payload), "action", GRIPPER_ACTIONS, None)
    assert action is not None
    return action


def decode_trigger(payload: bytes) -> None:
    """`{ns}/stop`, `{ns}/resume`: an empty payload or any JSON object."""
    decode_json(payload)


# ------------------------------------------------------------------ sim -> service
@dataclass(frozen=True)
class JointState:
    stamp: float
    seq: int | None
    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray


def decode_joint_state(payload: bytes, required: Sequence[str], known: Sequence[str]) -> JointState:
    """`{ns}/joint_state`; must name every joint in `required`, each once, and only `known` ones."""
    message = decode_json(payload)
    names = message.get("name")
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise InvalidInputError("name must be a list of joint names (strings)")
    if len(set(names)) != len(names):
        raise InvalidInputError("name must not repeat a joint")
    unknown = [n for n in names if n not in known]
    if unknown:
        raise InvalidInputError(f"unknown joints {unknown[:5]}: expected names from {list(known)}")
    missing = [j for j in required if j not in names]
    if missing:
        raise InvalidInputError(f"joint_state lacks joints {missing}")
    position = number_list(message, "position", len(names))
    velocity = number_list(message, "velocity", len(names)) if "velocity" in message else np.zeros(len(names))
    seq = integer(message, "seq") if "seq" in message else None
    return JointState(stamp_of(message), seq, tuple(names), position, velocity)


def encode_joint_state(stamp: float, seq: int, names: Sequence[str], position: Sequence[float],
                       velocity: Sequence[float]) -> bytes:
    return encode({"stamp": stamp, "seq": seq, "name": list(names), "position": list(position),
                   "velocity": list(velocity)})


@dataclass(frozen=True)
class Image:
    seq: int
    stamp: float
    pixels: np.ndarray  # H x W x 3 (rgb8) or H x W (mono8), uint8


def decode_image(payload: bytes, attachment: bytes | None) -> Image:
    """A camera image: raw bytes plus the JSON attachment `{seq, stamp, width, height, encoding}`."""
    if attachment is None:
        raise InvalidInputError("image without its attachment {seq, stamp, width, height, encoding}")
    meta = decode_json(attachment)
    width = integer(meta, "width", 1, MAX_IMAGE_SIDE_PX)
    height = integer(meta, "height", 1, MAX_IMAGE_SIDE_PX)
    encoding = choice(meta, "encoding", tuple(ENCODINGS), None)
    assert encoding is not None
    channels = ENCODINGS[encoding]
    expected = width * height * channels
    if len(payload) != expected:
        raise InvalidInputError(
            f"{encoding} {width}x{height} image needs {expected} bytes, got {len(payload)}"
        )
    shape = (height, width, channels) if channels > 1 else (height, width)
    pixels = np.frombuffer(payload, dtype=np.uint8).reshape(shape)
    return Image(integer(meta, "seq"), stamp_of(meta), pixels)


def image_attachment(seq: int, stamp: float, pixels: np.ndarray) -> bytes:
    encoding = "rgb8" if pixels.ndim == 3 else "mono8"
    return encode({"seq": seq, "stamp": stamp, "width": int(pixels.shape[1]), "height": int(pixels.shape[0]),
                   "encoding": encoding})


def decode_camera_info(payload: bytes) -> PinholeCamera:
    """`{ns}/camera/*/info` -> a validated `PinholeCamera`."""
    message = decode_json(payload)
    try:
        return PinholeCamera.from_info(message)
    except InvalidCameraError as exc:
        raise InvalidInputError(f"camera info: {exc}") from exc


# ------------------------------------------------------------------ service -> sim / clients
def encode_joint_command(stamp: float, frame_seq: int | None, names: Sequence[str], values: np.ndarray,
                         field: str) -> bytes:
    """`{ns}/command/joint_velocity` (field `velocity`) or `.../joint_acceleration` (`acceleration`)."""
    return encode({"stamp": stamp, "frame_seq": frame_seq, "name": list(names), field: list(map(float, values))})


def encode_gripper(stamp: float, action: str) -> bytes:
    return encode({"stamp": stamp, "action": action})


def encode_error(stamp: float, key: str, reason: str) -> bytes:
    return encode({"stamp": stamp, "key": key, "reason": reason})
