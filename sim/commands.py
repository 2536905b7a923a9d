"""Decoding and validating the commands the sim accepts (INTERFACE.md section 2).

Every check raises `InvalidInputError` with a reason fit for `{ns}/errors`:
oversized payloads, malformed JSON, wrong types, NaN/inf, unknown or repeated
joints, and name/value count mismatches.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from qpservo.errors import InvalidInputError

MAX_COMMAND_BYTES = 65536
"""Largest command payload accepted [bytes]."""

GRIPPER_ACTIONS = ("open", "close")


@dataclass(frozen=True)
class JointCommand:
    """A joint velocity [rad/s] or acceleration [rad/s^2] command for named joints."""

    stamp: float
    frame_seq: int | None
    names: tuple[str, ...]
    values: tuple[float, ...]


def decode_json(payload: bytes) -> dict[str, Any]:
    """Parse a JSON object of at most `MAX_COMMAND_BYTES`."""
    if len(payload) > MAX_COMMAND_BYTES:
        raise InvalidInputError(
            f"payload of {len(payload)} bytes exceeds the {MAX_COMMAND_BYTES}-byte limit"
        )
    try:
        message = json.loads(payload)
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InvalidInputError(f"malformed JSON: {exc}") from exc
    if not isinstance(message, dict):
        raise InvalidInputError(f"expected a JSON object, got {type(message).__name__}")
    return message


def _number(message: dict[str, Any], key: str) -> float:
    value = message[key]
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InvalidInputError(f"{key} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise InvalidInputError(f"{key} must be finite, got {value}")
    return float(value)


def _stamp(message: dict[str, Any]) -> float:
    return _number(message, "stamp") if "stamp" in message else 0.0


def decode_joint_command(
    payload: bytes, field: str, allowed_joints: Sequence[str]
) -> JointCommand:
    """`{"stamp", "frame_seq", "name": [...], field: [...]}` with `field` `velocity` or
    `acceleration`; `name` a non-repeating subset of `allowed_joints`."""
    message = decode_json(payload)
    for key in ("name", field):
        if key not in message:
            raise InvalidInputError(f"missing field {key!r}")
    names, values = message["name"], message[field]
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise InvalidInputError("name must be a list of joint names (strings)")
    if not isinstance(values, list):
        raise InvalidInputError(f"{field} must be a list of numbers")
    if len(names) != len(values):
        raise InvalidInputError(f"{len(names)} names but {len(values)} {field} values")
    unknown = [n for n in names if n not in allowed_joints]
    if unknown:
        raise InvalidInputError(
            f"unknown joints {unknown}; expected some of {list(allowed_joints)}"
        )
    if len(set(names)) != len(names):
        raise InvalidInputError(f"repeated joint names in {names}")
    numbers = []
    for name, value in zip(names, values, strict=True):
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InvalidInputError(f"{field} of {name} must be a number, got {value!r}")
        if not math.isfinite(value):
            raise InvalidInputError(f"{field} of {name} must be finite, got {value}")
        numbers.append(float(value))
    frame_seq = message.get("frame_seq")
    if frame_seq is not None and (isinstance(frame_seq, bool) or not isinstance(frame_seq, int)):
        raise InvalidInputError(f"frame_seq must be an integer, got {frame_seq!r}")
    return JointCommand(_stamp(message), frame_seq, tuple(names), tuple(numbers))


def decode_gripper_command(payload: bytes) -> str:
    """`{"stamp", "action": "open" | "close"}` -> the action."""
    message = decode_json(payload)
    action = message.get("action")
    if action not in GRIPPER_ACTIONS:
        raise InvalidInputError(f"action must be one of {list(GRIPPER_ACTIONS)}, got {action!r}")
    _stamp(message)
    return str(action)
