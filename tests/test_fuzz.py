"""Fuzzing every decoder on the wire (and the configuration loader) with hypothesis:
random bytes, random JSON, and valid messages with fields replaced, removed or added
(huge integers, NaN, infinities, wrong types, nesting). Over 10^5 inputs in all.

Each input is either accepted or refused with an `InvalidInputError` /
`InvalidConfigError` (both `QPServoError`) whose message says what was expected;
anything else (a `TypeError`, an `OverflowError`, an assertion) fails the test. Every
generated payload is decoded whole and cut short at three places hypothesis picks (a
message cut by a lossy link or a hostile sender): four inputs per example.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from qpservo.camera import PinholeCamera, look_at
from qpservo.config import ControllerConfig, ServiceConfig, load_config
from qpservo.errors import QPServoError
from qpservo.messages import (
    QueueReply,
    ServiceStatus,
    TargetReply,
    decode_camera_info,
    decode_gripper,
    decode_image,
    decode_joint_command,
    decode_joint_state,
    decode_target,
    decode_trigger,
)

pytestmark = pytest.mark.slow
EXAMPLES = 3_000
"""Examples per decoder, four inputs each: 9 decoders, 1.08 x 10^5 inputs in all."""
CUTS = 3
JOINTS = [f"joint{i}" for i in range(1, 8)]
SIZES = [(640, 480), (640, 480)]
DELETE = object()

scalars = (st.none() | st.booleans() | st.integers() | st.integers(min_value=10**300, max_value=10**320)
           | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=12))
json_values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=6)
                           | st.dictionaries(st.text(max_size=8), inner, max_size=4), max_leaves=12)


def mutations(valid: dict[str, Any]) -> st.SearchStrategy[bytes]:
    """`valid` with up to three fields replaced by random JSON, removed, or added; as JSON
    (NaN and Infinity allowed, as a sloppy client would write them)."""
    keys = [*valid, "extra", ""]
    edits = st.lists(st.tuples(st.sampled_from(keys), st.just(DELETE) | json_values), max_size=3)

    def apply(changes: list[tuple[str, Any]]) -> bytes:
        message = dict(valid)
        for key, value in changes:
            if value is DELETE:
                message.pop(key, None)
            else:
                message[key] = value
        return json.dumps(message, allow_nan=True).encode()

    return st.builds(apply, edits)


def with_cuts(whole: st.SearchStrategy[bytes]) -> st.SearchStrategy[list[bytes]]:
    """Each payload whole, then cut after `CUTS` byte counts hypothesis picks."""
    cuts = st.lists(st.integers(0, 600), min_size=CUTS, max_size=CUTS)
    return st.builds(lambda payload, at: [payload, *(payload[:n] for n in at)], whole, cuts)


def payloads(valid: dict[str, Any]) -> st.SearchStrategy[list[bytes]]:
    return with_cuts(mutations(valid) | st.binary(max_size=300)
                     | json_values.map(lambda v: json.dumps(v, allow_nan=True).encode()))


def fuzz(strategy: st.SearchStrategy[list[Any]], decode: Callable[[Any], object], examples: int = EXAMPLES) -> None:
    """Run `decode` on every input of `examples` generated lists; each must pass or raise a
    clear `QPServoError`."""
    seen = {"inputs": 0, "refused": 0}

    @settings(max_examples=examples, deadline=None, database=None, derandomize=True,
              suppress_health_check=list(HealthCheck))
    @given(strategy)
    def run(inputs: list[Any]) -> None:
        for value in inputs:
            seen["inputs"] += 1
            try:
                decode(value)
            except QPServoError as exc:
                seen["refused"] += 1
                assert len(str(exc)) >= 10, f"an unclear refusal: {exc!r}"

    run()
    assert seen["inputs"] >= examples * (1 + CUTS)
    assert 0 < seen["refused"] < seen["inputs"], seen  # some inputs are fine, some are not


def _camera_info() -> dict[str, Any]:
    K = np.array([[500.0, 0.0, 319.5], [0.0, 500.0, 239.5], [0.0, 0.0, 1.0]])
    return PinholeCamera(640, 480, K, T_parent_cam=look_at(np.array([1.5, 0.3, 0.8]), np.zeros(3))).to_info()


def test_targets() -> None:
    valid = {"id": "t1", "left": [320.0, 240.0], "right": [300.0, 241.0], "angle_deg": 10.0, "mode": "queue",
             "on_arrival": "close", "tolerance_px": 2.0}
    fuzz(payloads(valid), lambda p: decode_target(p, SIZES, default_id="x"))


def test_gripper_and_triggers() -> None:
    fuzz(payloads({"stamp": 1.0, "action": "open"}), decode_gripper, EXAMPLES // 2)
    fuzz(payloads({"stamp": 1.0}), decode_trigger, EXAMPLES // 2)


def test_joint_states() -> None:
    valid = {"stamp": 1.0, "seq": 3, "name": [*JOINTS, "finger1"], "position": [0.1] * 8, "velocity": [0.0] * 8}
    fuzz(payloads(valid), lambda p: decode_joint_state(p, JOINTS, [*JOINTS, "finger1", "finger2"]))


def test_image_attachments() -> None:
    valid = {"seq": 1, "stamp": 0.5, "width": 4, "height": 3, "encoding": "rgb8"}
    pixels = st.sampled_from([b"", bytes(12), bytes(36), bytes(37)]) | st.binary(max_size=64)
    attachments = payloads(valid) | st.just([None] * (1 + CUTS))
    fuzz(st.builds(lambda p, atts: [(p, a) for a in atts], pixels, attachments), lambda pa: decode_image(*pa))


def test_camera_infos() -> None:
    fuzz(payloads(_camera_info()), decode_camera_info)


def test_joint_commands_on_the_sim_side() -> None:
    valid = {"stamp": 1.0, "frame_seq": 4, "name": JOINTS, "velocity": [0.1] * 7}
    fields = st.sampled_from(["velocity", "acceleration"])
    fuzz(st.builds(lambda ps, f: [(p, f) for p in ps], payloads(valid), fields),
         lambda pf: decode_joint_command(pf[0], pf[1], JOINTS))


def test_what_clients_decode() -> None:
    """Status, target and queue replies (what the service's clients read)."""
    status = ServiceStatus(stamp=1.0, state="servoing", target_id="a", queue_ids=("b",), error=(1.0, 2.0, 3.0, 4.0))
    target = {"id": "a", "left": [1.0, 2.0], "right": [3.0, 4.0], "mode": "replace", "tolerance_px": 2.0}

    def decode_any(payload_kind: tuple[bytes, int]) -> object:
        payload, kind = payload_kind
        return (ServiceStatus.decode, TargetReply.decode, QueueReply.decode)[kind](payload)

    valid = (json.loads(status.encode()), {"accepted": True, "id": "a", "queue": ["b"]},
             {"active": target, "queue": [target]})
    strategy = st.one_of(*(payloads(v).map(lambda ps, k=k: [(p, k) for p in ps]) for k, v in enumerate(valid)))
    fuzz(strategy, decode_any)


def _toml(value: Any) -> str:
    """A TOML value for `value` (strings quoted, lists bracketed; NaN/inf as TOML writes them)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value if v is not None) + "]"
    if value is None or isinstance(value, dict):
        return '""'
    return json.dumps(value)


def test_configuration_files(tmp_path: Path) -> None:
    """`load_config` on TOML files: known and unknown keys, wrong types, out of range, junk."""
    known = {"controller": [f.name for f in dataclasses.fields(ControllerConfig)],
             "service": [f.name for f in dataclasses.fields(ServiceConfig)]}
    path = tmp_path / "fuzz.toml"
    keys = [key for table in known.values() for key in table]
    entry = st.tuples(st.sampled_from(sorted(known)), st.sampled_from([*keys, "nonsense"]), json_values)

    def text(entries: list[tuple[str, str, Any]]) -> bytes:
        tables: dict[str, list[str]] = {}
        for table, key, value in entries:
            tables.setdefault(table, []).append(f"{key} = {_toml(value)}")
        return "".join(f"[{t}]\n" + "\n".join(dict.fromkeys(lines)) + "\n" for t, lines in tables.items()).encode()

    def write_and_load(content: bytes) -> object:
        path.write_bytes(content)
        return load_config(path)

    fuzz(with_cuts(st.lists(entry, max_size=4).map(text) | st.binary(max_size=80)), write_and_load)
