"""The real-camera path end to end, on files the test records itself.

`qpservo sim --record` writes a servoing run as two lossless videos, their camera info
and the true fingertip pixels per frame; `qpservo camera --video ... --info ...` then
replays them into a fresh service (with the recorded camera info given to it, no joint
states: a camera rig without its robot yet), whose status must report the gripper found
in both images on every frame where the sim had both fingertip markers in view.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest
from stack_helpers import click_above_ball

from qpservo.camera import SIDES, PinholeCamera
from qpservo.camera_info_file import load_camera_infos, save_camera_infos
from qpservo.errors import InvalidConfigError
from qpservo.messages import ServiceStatus
from qpservo_clients.client import ServoClient
from qpservo_clients.launch import Stack

RECORD_S = 3.0
REPLAY_HZ = 8.0
"""Below the status rate (10 Hz): every replayed frame gets a status of its own."""
MARGIN_PX = 6.0
"""A fingertip this close to the image border is not counted as in view (the marker's radius)."""


def _record(out: Path) -> None:
    """A servoing run: the gripper moves toward a point above the ball while both views are recorded."""
    with Stack() as stack:
        stack.start("sim", ["sim", "panda", "--scene", "ball-1", "--record", str(out)])
        stack.start("serve", ["serve", "--robot", "panda"])
        with ServoClient(connect=[stack.endpoint]) as client:
            client.wait_until(lambda s: s.state == "idle", 60)
            client.send_target(*click_above_ball(client, 0.2))
            client.wait_until(lambda s: s.state == "servoing", 10)
            time.sleep(RECORD_S)
        assert stack.stop("sim") == 0  # SIGTERM: the recorder finishes its files


@pytest.mark.slow
def test_recorded_run_replays_through_the_camera_path(tmp_path: Path) -> None:
    record = tmp_path / "run"
    _record(record)
    for side in SIDES:
        capture = cv2.VideoCapture(str(record / f"{side}.mkv"))
        assert capture.isOpened() and capture.get(cv2.CAP_PROP_FRAME_COUNT) > 30
        capture.release()
    truth = [json.loads(line) for line in (record / "frames.jsonl").read_text().splitlines()]
    cameras = load_camera_infos([record / "cameras.yaml"])
    assert {s: cameras[s].to_info() for s in SIDES} == json.loads((record / "cameras.json").read_text())

    statuses: dict[int, ServiceStatus] = {}
    with Stack() as stack:
        stack.start("serve", ["serve", "--robot", "panda", "--camera-info", str(record / "cameras.json")])
        with ServoClient(connect=[stack.endpoint]) as client:
            client.subscribe(lambda s: statuses.__setitem__(s.frame_seq, s) if s.frame_seq is not None else None)
            client.wait_until(lambda s: s.state in ("idle", "halted", "fault"), 60)
            replay = subprocess.run(
                [sys.executable, "-m", "qpservo_clients.cli", "camera", "--connect", stack.endpoint,
                 "--video", str(record / "left.mkv"), str(record / "right.mkv"),
                 "--info", str(record / "cameras.yaml"), "--rate", str(REPLAY_HZ)],
                capture_output=True, text=True, timeout=120)
            assert replay.returncode == 0, replay.stderr
            assert f"published {len(truth)} stereo pairs" in replay.stderr
            time.sleep(0.5)
    in_view = [k for k, frame in enumerate(truth) if _both_in_view(frame, cameras)]
    assert len(in_view) > 0.9 * len(truth)
    missing = [k for k in in_view if k not in statuses]
    assert len(missing) <= 2, f"no status for replayed frames {missing}"
    for k in in_view:
        if k in missing:
            continue
        status = statuses[k]
        assert status.fingertips_px is not None
        for side, found in zip(SIDES, status.fingertips_px, strict=True):
            assert found is not None, f"frame {k}: gripper not found in the {side} image ({status.state})"
            true_px = np.array([tip[side] for tip in truth[k]["fingertips_px"].values()])
            error_px = np.abs(np.sort(np.array(found), axis=0) - np.sort(true_px, axis=0)).max()
            assert error_px < 1.5, f"frame {k} {side}: fingertips {found} vs truth {true_px.tolist()}"


def _both_in_view(frame: dict, cameras: dict) -> bool:
    for side in SIDES:
        cam = cameras[side]
        for tip in frame["fingertips_px"].values():
            if side not in tip:
                return False
            u, v = tip[side]
            if not (MARGIN_PX <= u <= cam.width - MARGIN_PX and MARGIN_PX <= v <= cam.height - MARGIN_PX):
                return False
    return True


def _video(path: Path, fps: float, size: tuple[int, int]) -> Path:
    """Three black frames of `size` (width, height) at `fps`, lossless."""
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter.fourcc(*"FFV1"), fps, size)
    for _ in range(3):
        writer.write(np.zeros((size[1], size[0], 3), np.uint8))
    writer.release()
    return path


def _camera(*arguments: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "qpservo_clients.cli", "camera", *arguments],
                          capture_output=True, text=True, timeout=60)


def test_camera_says_what_was_expected_on_bad_input(tmp_path: Path) -> None:
    missing = _camera("--video", str(tmp_path / "l.mkv"), str(tmp_path / "r.mkv"), "--info", str(tmp_path / "c.yaml"))
    assert missing.returncode == 2 and "camera info file" in missing.stderr and "does not exist" in missing.stderr
    info = tmp_path / "cams.json"
    camera = PinholeCamera(64, 48, [[50.0, 0, 31.5], [0, 50.0, 23.5], [0, 0, 1]])
    save_camera_infos(info, {"left": camera, "right": camera})
    no_video = _camera("--video", str(tmp_path / "l.mkv"), str(tmp_path / "r.mkv"), "--info", str(info))
    assert no_video.returncode == 2 and "cannot open video file" in no_video.stderr
    not_video = tmp_path / "l.mkv"
    not_video.write_text("not a video")
    garbage = _camera("--video", str(not_video), str(not_video), "--info", str(info))
    assert garbage.returncode == 2 and "cannot open video file" in garbage.stderr
    # a real video of the wrong size
    video = _video(tmp_path / "small.mkv", 30, (32, 24))
    wrong_size = _camera("--video", str(video), str(video), "--info", str(info))
    assert wrong_size.returncode == 2 and "delivers 32x24 images but its camera info says 64x48" in wrong_size.stderr
    same_size, other_rate = _video(tmp_path / "a.mkv", 30, (64, 48)), _video(tmp_path / "b.mkv", 15, (64, 48))
    mismatched = _camera("--video", str(same_size), str(other_rate), "--info", str(info))
    assert mismatched.returncode == 2 and "differ in frame rate (30 vs 15 fps)" in mismatched.stderr
    bad_device = _camera("--device", "0", "x", "--info", str(info))
    assert bad_device.returncode == 2 and "--device takes two camera indices" in bad_device.stderr


def test_camera_info_files_round_trip_and_refuse_bad_shapes(tmp_path: Path) -> None:
    T = np.eye(4)
    T[:3, 3] = [0.1, -0.2, 1.5]
    left = PinholeCamera(640, 480, [[600.0, 0, 320.0], [0, 601.0, 240.0], [0, 0, 1]], [0.1, -0.02, 0.001, 0, 0],
                         "panda_link0", T)
    right = PinholeCamera(640, 480, [[610.0, 0, 319.0], [0, 611.0, 241.0], [0, 0, 1]], parent_frame="world")
    for name in ("cams.json", "cams.yaml"):
        save_camera_infos(tmp_path / name, {"left": left, "right": right})
        back = load_camera_infos([tmp_path / name])
        assert back["left"].to_info() == left.to_info() and back["right"].to_info() == right.to_info()
    ros = tmp_path / "left_ros.yaml"  # the form ROS camera_info_manager writes, plus the pose
    ros.write_text("image_width: 640\nimage_height: 480\ncamera_name: left\n"
                   "camera_matrix:\n  rows: 3\n  cols: 3\n"
                   "  data: [600.0, 0.0, 320.0, 0.0, 601.0, 240.0, 0.0, 0.0, 1.0]\n"
                   "distortion_model: plumb_bob\n"
                   "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0.1, -0.02, 0.001, 0.0, 0.0]\n"
                   "parent_frame: panda_link0\n"
                   "T_parent_camera:\n  rows: 4\n  cols: 4\n"
                   "  data: [1, 0, 0, 0.1, 0, 1, 0, -0.2, 0, 0, 1, 1.5, 0, 0, 0, 1]\n")
    (tmp_path / "right.json").write_text(json.dumps(right.to_info()))
    pair = load_camera_infos([ros, tmp_path / "right.json"])
    assert pair["left"].to_info() == left.to_info() and pair["right"].to_info() == right.to_info()
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text(ros.read_text().replace("data: [600.0, 0.0, 320.0, 0.0, 601.0, 240.0, 0.0, 0.0, 1.0]",
                                             "data: [600.0, 0.0, 320.0]"))
    with pytest.raises(InvalidConfigError, match="camera_matrix' must hold 3x3 numbers"):
        load_camera_infos([wrong, wrong])
    with pytest.raises(InvalidConfigError, match="sections 'left' and 'right'"):
        load_camera_infos([ros])
    no_pose = tmp_path / "no_pose.yaml"
    no_pose.write_text(ros.read_text().split("parent_frame")[0])
    with pytest.raises(InvalidConfigError, match=r"T_parent_camera. \(4x4\) is missing"):
        load_camera_infos([no_pose, no_pose])
    with pytest.raises(InvalidConfigError, match=r"expected \.json, \.yaml or \.yml"):
        (tmp_path / "c.txt").write_text("{}")
        load_camera_infos([tmp_path / "c.txt"])
