"""`StereoRecorder` (`qpservo sim --record DIR`): what the sim publishes, as files.

    DIR/left.mkv, DIR/right.mkv   the published images, lossless (FFV1 in Matroska, at the
                                  sim's frame rate; ~2.7 MB/s per 640x480 rgb8 camera)
    DIR/cameras.json, .yaml       the published camera info (`qpservo.camera_info_file`)
    DIR/frames.jsonl              per video frame: `seq`, `stamp` and the truth `tcp_px`
                                  and `fingertips_px` (evaluation only)

so `qpservo camera --video DIR/left.mkv DIR/right.mkv --info DIR/cameras.yaml` replays a
run through the real-camera path, and a test knows where the gripper truly was.

Lossless because the replay should test the path, not a codec: through OpenCV's MPEG-4
writer (`mp4v` at its fixed default bitrate, ~0.3 Mbit/s here) the fully open Panda
gripper at 640x480 is no longer found in the left view (its markers shrink from 3.99 to
3.39 px radius, their separation exceeds the detector's 16 radii).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from qpservo.camera import SIDES, PinholeCamera
from qpservo.camera_info_file import save_camera_infos
from qpservo.errors import InvalidConfigError


class StereoRecorder:
    """Writes frames of `cameras`' size at `rate_hz` into `out_dir` (created if needed)."""

    def __init__(self, out_dir: Path, cameras: Mapping[str, PinholeCamera], rate_hz: float) -> None:
        try:
            out_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InvalidConfigError(f"--record: cannot create directory {out_dir}: {exc}") from exc
        save_camera_infos(out_dir / "cameras.json", cameras)
        save_camera_infos(out_dir / "cameras.yaml", cameras)
        fourcc = cv2.VideoWriter.fourcc(*"FFV1")
        self._writers = {}
        for side in SIDES:
            size = (cameras[side].width, cameras[side].height)
            writer = cv2.VideoWriter(str(out_dir / f"{side}.mkv"), fourcc, rate_hz, size)
            if not writer.isOpened():
                raise InvalidConfigError(f"--record: OpenCV cannot write {out_dir / f'{side}.mkv'}")
            self._writers[side] = writer
        self._frames = (out_dir / "frames.jsonl").open("w")

    def write(self, seq: int, stamp_s: float, images: Sequence[np.ndarray], truth: Mapping[str, Any]) -> None:
        """Append frame `seq` (rgb8 or mono8 `images`, left and right) and its truth."""
        for side, image in zip(SIDES, images, strict=True):
            code = cv2.COLOR_RGB2BGR if image.ndim == 3 else cv2.COLOR_GRAY2BGR
            self._writers[side].write(cv2.cvtColor(image, code))
        tips = {site: tip["px"] for site, tip in truth["fingertips"].items()}
        self._frames.write(json.dumps({"seq": seq, "stamp": stamp_s, "tcp_px": truth["tcp_px"],
                                       "fingertips_px": tips}) + "\n")

    def close(self) -> None:
        """Finish the files (a video is unreadable until its writer is released)."""
        for writer in self._writers.values():
            writer.release()
        self._frames.close()
