"""Decoding and validating the commands the sim accepts (INTERFACE.md section 2).

Every check raises `InvalidInputError` with a reason fit for `{ns}/errors`:
oversized payloads, malformed JSON, wrong types, NaN/inf, unknown or repeated
joints, and name/value count mismatches.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from qpservo.errors import InvalidInputError
from qpservo.messages import GRIPPER_ACTIONS, MAX_JSON_BYTES, choice, decode_json, stamp_of

MAX_COMMAND_BYTES = MAX_JSON_BYTES
"""Largest command payload accepted [bytes] (the one limit of `qpservo.messages`)."""


@dataclass(frozen=True)
class JointCommand:
    """A joint velocity [rad/s] or acceleration [rad/s^2] command for named joints."""

    stamp: float
    frame_seq: int | None
    names: tuple[str, ...]
    values: tuple[float, ...]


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
    return JointCommand(stamp_of(message), frame_seq, tuple(names), tuple(numbers))


def decode_gripper_command(payload: bytes) -> str:
    """`{"stamp", "action": "open" | "close"}` -> the action."""
    message = decode_json(payload)
    action = choice(message, "action", GRIPPER_ACTIONS, None)
    stamp_of(message)
    return str(action)
