"""The sim's side of the wire in `qpservo.messages`: the joint-command decoder (what the sim
reads) and the encoders of what only the sim publishes, against their decoders and the
validation rules of INTERFACE.md section 3 (bad types, NaN/inf, wrong names or counts,
oversized payloads)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from qpservo.camera import PinholeCamera, look_at
from qpservo.errors import InvalidInputError
from qpservo.messages import (
    MAX_JSON_BYTES,
    TRUTH_FIELDS,
    decode_camera_info,
    decode_joint_command,
    encode_camera_info,
    encode_joint_command,
    encode_reset_reply,
    encode_truth,
)

ARM = [f"joint{i}" for i in range(1, 8)]


def command(**fields: object) -> bytes:
    return json.dumps({"stamp": 1.5, "frame_seq": 4, "name": ["joint1", "joint2"], "velocity": [0.1, -0.2],
                       **fields}).encode()


def test_a_joint_command_decodes_what_the_service_encodes() -> None:
    for field in ("velocity", "acceleration"):
        payload = encode_joint_command(2.0, 7, ["joint3", "joint1"], np.array([0.5, -1.0]), field)
        cmd = decode_joint_command(payload, field, ARM)
        assert (cmd.stamp, cmd.frame_seq, cmd.names, cmd.values) == (2.0, 7, ("joint3", "joint1"), (0.5, -1.0))
    idle = decode_joint_command(encode_joint_command(0.0, None, [], np.zeros(0), "velocity"), "velocity", ARM)
    assert (idle.frame_seq, idle.names, idle.values) == (None, (), ())
    assert decode_joint_command(b'{"name": ["joint7"], "velocity": [3]}', "velocity", ARM).stamp == 0.0


@pytest.mark.parametrize(
    ("payload", "reason"),
    [
        (command(velocity=[0.1, math.nan]), "velocity of joint2 must be finite"),
        (command(velocity=[math.inf, 0.0]), "velocity of joint1 must be finite"),
        (command(velocity=[0.1, "fast"]), "velocity of joint2 must be a number"),
        (command(velocity=[True, 0.0]), "velocity of joint1 must be a number"),
        (command(velocity=[[0.1], 0.0]), "must be a number"),
        (command(velocity={"joint1": 0.1}), "velocity must be a list"),
        (command(velocity=[0.1]), "2 names but 1 velocity values"),
        (command(name=["joint1"]), "1 names but 2 velocity values"),
        (command(name=["joint1", "joint9"]), "unknown joints ['joint9']"),
        (command(name=["finger_joint1", "joint1"]), "unknown joints ['finger_joint1']"),
        (command(name=["joint1", "joint1"]), "repeated joint names"),
        (command(name="joint1"), "name must be a list of joint names"),
        (command(name=["joint1", 2]), "name must be a list of joint names"),
        (command(frame_seq=1.5), "frame_seq must be an integer"),
        (command(frame_seq=-1), "frame_seq must be in"),
        (command(frame_seq=True), "frame_seq must be an integer"),
        (command(stamp="now"), "stamp must be a number"),
        (command(stamp=math.nan), "stamp must be finite"),
        (b'{"name": ["joint1"]}', "missing field 'velocity'"),
        (b'{"velocity": [0.1]}', "missing field 'name'"),
        (b"[1, 2]", "expected a JSON object"),
        (b"{not json", "malformed JSON"),
        (b"\xff\xfe", "malformed JSON"),
        (b"[" + b"0," * MAX_JSON_BYTES + b"0]", "exceeds"),
    ],
)
def test_bad_joint_commands_are_rejected_with_their_reason(payload: bytes, reason: str) -> None:
    with pytest.raises(InvalidInputError) as info:
        decode_joint_command(payload, "velocity", ARM)
    assert reason in str(info.value)


def test_a_joint_command_carries_the_field_its_key_names() -> None:
    with pytest.raises(InvalidInputError, match="missing field 'acceleration'"):
        decode_joint_command(command(), "acceleration", ARM)
    with pytest.raises(InvalidInputError, match="one of"):
        decode_joint_command(command(), "position", ARM)


def test_camera_info_round_trips() -> None:
    K = np.array([[600.0, 0.0, 319.5], [0.0, 600.0, 239.5], [0.0, 0.0, 1.0]])
    camera = PinholeCamera(640, 480, K, D=np.array([0.01, 0.0, 0.0, 0.0, 0.0]), parent_frame="head",
                           T_parent_cam=look_at(np.array([1.0, 0.2, 0.5]), np.zeros(3)))
    back = decode_camera_info(encode_camera_info(camera))
    assert back.to_info() == camera.to_info()


def test_truth_carries_seq_and_the_interface_fields_and_no_nan() -> None:
    truth = {"stamp": 0.5, "q": [0.0, 1.0], "tcp_world": [0.4, 0.0, 0.3], "tcp_px": {"left": [1.0, math.nan]},
             "objects": {}, "fingertips": {"a": {"world": [0.0, 0.0, 0.0]}}}
    message = json.loads(encode_truth(12, truth))
    assert message["seq"] == 12 and set(TRUTH_FIELDS) <= set(message) and "fingertips" in message
    assert message["tcp_px"]["left"] == [1.0, None]
    with pytest.raises(InvalidInputError, match="lacks \\['tcp_px', 'objects'\\]"):
        encode_truth(0, {"stamp": 0.0, "q": [], "tcp_world": [0.0, 0.0, 0.0]})


def test_reset_reply() -> None:
    assert json.loads(encode_reset_reply(0.0, 30, "ball-1")) == {"stamp": 0.0, "seq": 30, "scene": "ball-1"}
