"""Wire schemas (INTERFACE.md section 2): decode + validate + encode, in one place.

Every decoder takes the raw Zenoh payload and raises `InvalidInputError` with a reason
fit for `{ns}/errors`: oversized payloads, malformed JSON, wrong types, NaN/inf,
out-of-range values, wrong joint names or counts. Every encoder returns UTF-8 JSON.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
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
    value = _real(key, value)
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
    array = np.array([_real(key, v) for v in value], dtype=float)
    if not np.all(np.isfinite(array)):
        raise InvalidInputError(f"{key} must be finite, got {value}")
    return array


def _real(key: str, value: int | float) -> float:
    """`value` as a float; an integer beyond the float range is refused, not an OverflowError."""
    try:
        return float(value)
    except OverflowError:
        raise InvalidInputError(f"{key} must be a number within +-1.8e308, got an integer of "
                                f"{len(str(abs(value)))} digits") from None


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
    return target_from_message(decode_json(payload), image_sizes, default_id)


def target_from_message(message: dict[str, Any], image_sizes: Sequence[tuple[int, int]],
                        default_id: str) -> TargetRequest:
    """A target from its parsed JSON object, checked as `decode_target` checks it."""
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
    return encode(target_to_message(request))


def target_to_message(request: TargetRequest) -> dict[str, Any]:
    """The `{ns}/target` JSON object of a target (`angle_deg` only when it has one)."""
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
    return message


@dataclass(frozen=True)
class TargetReply:
    """The `{ns}/target` queryable's answer to a target sent as a `get`: accepted (with the
    id the service gave it and the queue behind the active target) or refused (`reason`)."""

    accepted: bool
    id: str | None = None
    queue: tuple[str, ...] = ()
    reason: str | None = None

    def encode(self) -> bytes:
        if self.accepted:
            return encode({"accepted": True, "id": self.id, "queue": list(self.queue)})
        return encode({"accepted": False, "reason": self.reason})

    @classmethod
    def decode(cls, payload: bytes) -> TargetReply:
        message = decode_json(payload)
        accepted = message.get("accepted")
        if not isinstance(accepted, bool):
            raise InvalidInputError(f"a target reply needs accepted: true|false, got {message!r:.80}")
        if not accepted:
            return cls(False, reason=_optional_string(message, "reason") or "refused")
        target_id = message.get("id")
        if not isinstance(target_id, str):
            raise InvalidInputError(f"an accepted target reply needs its id, got {message!r:.80}")
        return cls(True, target_id, _string_list(message, "queue", MAX_QUEUE_IDS))


@dataclass(frozen=True)
class QueueReply:
    """The `{ns}/queue` reply: the service's own view of its targets. `active` is the target
    the status's `target_id` names (servoed, or the last one reached while holding or
    grasping), `queue` those behind it in order."""

    active: TargetRequest | None
    queue: tuple[TargetRequest, ...]

    def encode(self) -> bytes:
        """`{"active": TARGET|null, "queue": [TARGET, ...]}`, each TARGET as `encode_target`."""
        return encode({"active": target_to_message(self.active) if self.active is not None else None,
                       "queue": [target_to_message(t) for t in self.queue]})

    @classmethod
    def decode(cls, payload: bytes, image_sizes: Sequence[tuple[int, int]] | None = None) -> QueueReply:
        """Parse and check a reply, each target as the service checks one (`decode_target`
        against the (width, height) of the left and right images; default: any size)."""
        sizes = image_sizes or [(MAX_IMAGE_SIDE_PX, MAX_IMAGE_SIDE_PX)] * 2
        message = decode_json(payload)
        active, queue = message.get("active"), message.get("queue")
        if not (active is None or isinstance(active, dict)) or not isinstance(queue, list):
            raise InvalidInputError('a queue reply must be {"active": TARGET|null, "queue": [TARGET, ...]}, '
                                    f"got {message!r:.80}")
        targets = [*queue, *([] if active is None else [active])]
        if not all(isinstance(t, dict) and isinstance(t.get("id"), str) for t in targets):
            raise InvalidInputError("every target of a queue reply must be an object with an id")

        def target(t: dict[str, Any]) -> TargetRequest:
            return target_from_message(t, sizes, default_id=t["id"])

        return cls(target(active) if active is not None else None, tuple(target(t) for t in queue))

    def by_id(self) -> dict[str, TargetRequest]:
        return {t.id: t for t in (self.active, *self.queue) if t is not None}


def decode_gripper(payload: bytes) -> str:
    """`{ns}/gripper` and `{ns}/command/gripper`: `{"action": "open"|"close"}`."""
    action = choice(decode_json(payload), "action", GRIPPER_ACTIONS, None)
    assert action is not None
    return action


def decode_trigger(payload: bytes) -> None:
    """`{ns}/stop`, `{ns}/resume`: an empty payload or any JSON object."""
    decode_json(payload)


def encode_trigger(stamp: float) -> bytes:
    """`{ns}/stop`, `{ns}/resume` as a client sends them."""
    return encode({"stamp": stamp})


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


# ------------------------------------------------------------------ service -> clients: status
SERVICE_STATES = ("idle", "servoing", "converged", "grasping", "halted", "fault")
"""The `state` values of `{ns}/status` (INTERFACE.md section 2; `mission.State` has the same)."""
MAX_QUEUE_IDS = 4096


PixelPair = tuple[tuple[float, float], tuple[float, float]]
"""Two pixels (u, v) [px]: a target's in the left and right image, or two fingertips."""


@dataclass(frozen=True)
class QPStatus:
    """The `qp` field of a status: the solver, its time this frame [us], the active limits."""

    solver: str
    solve_us: float = 0.0
    active: tuple[str, ...] = ()


@dataclass(frozen=True)
class ServiceStatus:
    """One `{ns}/status` message, as the service publishes it and every client reads it.

    Clocks: `stamp` is wall time [s since the epoch] when the status was made;
    `frame_stamp` is the robot's clock (the frame's stamp, sim time in the sim) of the
    frame `frame_seq` whose error is reported. `error` is the stacked image error
    `s - s*` of that frame: 4 entries [px], or 6 with the angles in DEGREES
    (`u, v, theta_deg` per camera); empty when there is none. `queue_ids` are the ids of
    the queued targets, in order, behind `target_id` (the wire also carries their count
    as `queue`). `target_px` is the target's pixel in each image this frame (the click,
    or where the service followed it). `stages_ms` splits `latency_ms` (the frame's
    arrival to its command being published). `fingertips_px` are the fingertip marker
    pixels the service found in each image of that frame (`[[u, v], [u, v]]`, or None
    where the gripper was not found), reported whether or not a target is active.
    """

    stamp: float
    state: str
    reason: str | None = None
    target_id: str | None = None
    queue_ids: tuple[str, ...] = ()
    error: tuple[float, ...] = ()
    error_norm_px: float = 0.0
    initial_error_norm_px: float = 0.0
    frame_seq: int | None = None
    frame_stamp: float | None = None
    latency_ms: float | None = None
    stages_ms: dict[str, float] = field(default_factory=dict)
    target_px: PixelPair | None = None
    fingertips_px: tuple[PixelPair | None, PixelPair | None] | None = None
    qp: QPStatus = QPStatus("")

    @property
    def queue(self) -> int:
        """How many targets wait behind the active one."""
        return len(self.queue_ids)

    def to_dict(self) -> dict[str, Any]:
        """The wire form (INTERFACE.md section 2, plus `queue_ids`, `frame_stamp`,
        `latency_ms`, `stages_ms`, `target_px` and `fingertips_px`)."""
        return {
            "stamp": self.stamp,
            "state": self.state,
            "reason": self.reason,
            "target_id": self.target_id,
            "queue": self.queue,
            "queue_ids": list(self.queue_ids),
            "error": list(self.error),
            "error_norm_px": self.error_norm_px,
            "initial_error_norm_px": self.initial_error_norm_px,
            "frame_seq": self.frame_seq,
            "frame_stamp": self.frame_stamp,
            "latency_ms": self.latency_ms,
            "stages_ms": dict(self.stages_ms),
            "target_px": _pixel_pair_wire(self.target_px),
            "fingertips_px": ({"left": _pixel_pair_wire(self.fingertips_px[0]),
                               "right": _pixel_pair_wire(self.fingertips_px[1])}
                              if self.fingertips_px is not None else None),
            "qp": {"solver": self.qp.solver, "solve_us": self.qp.solve_us, "active": list(self.qp.active)},
        }

    def encode(self) -> bytes:
        return encode(self.to_dict())

    @classmethod
    def decode(cls, payload: bytes) -> ServiceStatus:
        """Parse and validate a `{ns}/status` payload (raises `InvalidInputError`)."""
        return cls.from_dict(decode_json(payload))

    @classmethod
    def from_dict(cls, message: dict[str, Any]) -> ServiceStatus:
        state = choice(message, "state", SERVICE_STATES, None)
        assert state is not None
        queue_ids = _string_list(message, "queue_ids", MAX_QUEUE_IDS)
        error = message.get("error", [])
        if not isinstance(error, list) or len(error) not in (0, 4, 6):
            raise InvalidInputError(f"error must be a list of 0, 4 or 6 numbers, got {error!r:.60}")
        stages = message.get("stages_ms") or {}
        if not isinstance(stages, dict) or not all(isinstance(k, str) for k in stages):
            raise InvalidInputError("stages_ms must be an object of stage name -> milliseconds")
        qp = message.get("qp") or {}
        if not isinstance(qp, dict):
            raise InvalidInputError(f"qp must be an object, got {type(qp).__name__}")
        tips = message.get("fingertips_px")
        if tips is not None and (not isinstance(tips, dict) or set(tips) != {"left", "right"}):
            raise InvalidInputError("fingertips_px must be {left: [[u, v], [u, v]] | null, right: ...}")
        return cls(
            stamp=number(message, "stamp"),
            state=state,
            reason=_optional_string(message, "reason"),
            target_id=_optional_string(message, "target_id"),
            queue_ids=queue_ids,
            error=tuple(number_list(message, "error", len(error)).tolist()),
            error_norm_px=_optional_number(message, "error_norm_px") or 0.0,
            initial_error_norm_px=_optional_number(message, "initial_error_norm_px") or 0.0,
            frame_seq=integer(message, "frame_seq") if message.get("frame_seq") is not None else None,
            frame_stamp=_optional_number(message, "frame_stamp"),
            latency_ms=_optional_number(message, "latency_ms"),
            stages_ms={k: number(stages, k) for k in stages if stages[k] is not None},
            target_px=_pixel_pair(message, "target_px"),
            fingertips_px=(_pixel_pair(tips, "left"), _pixel_pair(tips, "right")) if tips is not None else None,
            qp=QPStatus(
                solver=_optional_string(qp, "solver") or "",
                solve_us=_optional_number(qp, "solve_us") or 0.0,
                active=_string_list(qp, "active", MAX_QUEUE_IDS),
            ),
        )


def _pixel_pair(message: dict[str, Any], key: str) -> PixelPair | None:
    """`message[key]` as `[[u, v], [u, v]]` (None when absent or null)."""
    pair = message.get(key)
    if pair is None:
        return None
    if not isinstance(pair, list) or len(pair) != 2:
        raise InvalidInputError(f"{key} must be [[u, v], [u, v]], got {pair!r:.60}")
    first, second = (number_list({key: p}, key, 2) for p in pair)
    return (float(first[0]), float(first[1])), (float(second[0]), float(second[1]))


def _pixel_pair_wire(pair: PixelPair | None) -> list[list[float]] | None:
    return [list(p) for p in pair] if pair is not None else None


def _optional_number(message: dict[str, Any], key: str) -> float | None:
    return number(message, key) if message.get(key) is not None else None


def _optional_string(message: dict[str, Any], key: str) -> str | None:
    value = message.get(key)
    if value is not None and not isinstance(value, str):
        raise InvalidInputError(f"{key} must be a string or null, got {type(value).__name__}")
    return value


def _string_list(message: dict[str, Any], key: str, max_items: int) -> tuple[str, ...]:
    value = message.get(key, [])
    if not isinstance(value, list) or len(value) > max_items or not all(isinstance(v, str) for v in value):
        raise InvalidInputError(f"{key} must be a list of at most {max_items} strings")
    return tuple(value)


# ================================================================== the sim's side of the wire
# What the sim reads (the service's commands) and the messages only the sim publishes
# (`camera/*/info`, `sim/truth`, the `sim/reset` reply); its images and joint states use
# `image_attachment` and `encode_joint_state` above.
JOINT_COMMAND_FIELDS = ("velocity", "acceleration")
TRUTH_FIELDS = ("stamp", "q", "tcp_world", "tcp_px", "objects")
"""The fields every `{ns}/sim/truth` carries besides `seq` (INTERFACE.md section 2)."""


@dataclass(frozen=True)
class JointCommand:
    """A joint velocity [rad/s] or acceleration [rad/s^2] command for named joints."""

    stamp: float
    frame_seq: int | None
    names: tuple[str, ...]
    values: tuple[float, ...]


def decode_joint_command(payload: bytes, field: str, allowed_joints: Sequence[str]) -> JointCommand:
    """`{ns}/command/joint_velocity` (`field` `velocity`) or `.../joint_acceleration`
    (`acceleration`), as `encode_joint_command` writes it: `name` a non-repeating subset of
    `allowed_joints`, one finite number per name in `field`, `frame_seq` an integer or null."""
    if field not in JOINT_COMMAND_FIELDS:
        raise InvalidInputError(f"a joint command carries one of {list(JOINT_COMMAND_FIELDS)}, not {field!r}")
    message = decode_json(payload)
    for key in ("name", field):
        if key not in message:
            raise InvalidInputError(f"missing field {key!r}")
    names, values = message["name"], message[field]
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise InvalidInputError("name must be a list of joint names (strings)")
    if not isinstance(values, list):
        raise InvalidInputError(f"{field} must be a list of numbers, got {type(values).__name__}")
    if len(names) != len(values):
        raise InvalidInputError(f"{len(names)} names but {len(values)} {field} values")
    unknown = [n for n in names if n not in allowed_joints]
    if unknown:
        raise InvalidInputError(f"unknown joints {unknown[:5]}; expected some of {list(allowed_joints)}")
    if len(set(names)) != len(names):
        raise InvalidInputError(f"repeated joint names in {names}")
    numbers = tuple(number({f"{field} of {name}": value}, f"{field} of {name}")
                    for name, value in zip(names, values, strict=True))
    frame_seq = integer(message, "frame_seq") if message.get("frame_seq") is not None else None
    return JointCommand(stamp_of(message), frame_seq, tuple(names), numbers)


def encode_camera_info(camera: PinholeCamera) -> bytes:
    """`{ns}/camera/*/info`: the inverse of `decode_camera_info`."""
    return encode(camera.to_info())


def encode_truth(seq: int, truth: dict[str, Any]) -> bytes:
    """`{ns}/sim/truth` of frame `seq`: `truth` has `TRUTH_FIELDS` (and any extensions);
    non-finite numbers become null (the wire is NaN-free)."""
    missing = [key for key in TRUTH_FIELDS if key not in truth]
    if missing:
        raise InvalidInputError(f"sim/truth lacks {missing}: it needs {list(TRUTH_FIELDS)}")
    return encode({**truth, "seq": seq})


def encode_reset_reply(stamp: float, seq: int, scene: str) -> bytes:
    """The `{ns}/sim/reset` reply: the sim time and frame counter after the reset, the scene."""
    return encode({"stamp": stamp, "seq": seq, "scene": scene})
