"""The calibration run on a live robot: move through the planned poses, and at each one
collect the fingertip markers both cameras see with the joint state of the same frame.

It talks to the robot as the service does (INTERFACE.md section 2): joint states and
images in, one `command/joint_velocity` per joint state out (`frame_seq` its `seq`, so a
lockstep sim runs at full speed), and it stops the robot (zero velocity) when it ends or
fails. The service must not run at the same time (both would command the robot).
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
import zenoh

from qpservo.camera import SIDES, PinholeCamera
from qpservo.camera_calibration import MarkerView
from qpservo.errors import InvalidInputError, QPServoError
from qpservo.messages import (
    Image,
    JointState,
    decode_image,
    decode_joint_state,
    encode_joint_command,
)
from qpservo.perception.gripper import detector_params
from qpservo.perception.tracker import GripperTracker
from qpservo.robot import RobotModel, RobotSpec
from qpservo.transport import JSON
from qpservo_clients.calibrate.mover import JointMover
from qpservo_clients.calibrate.poses import fingertips_in

SETTLE_FRAMES = 3
"""Frames to wait at a pose before sampling it (the arm's servo settles)."""
SAMPLE_FRAMES = 5
"""Frames averaged per pose (both images must show both markers in each)."""
POSE_TIMEOUT_S = 30.0


class CalibrationTimeoutError(QPServoError, TimeoutError):
    """The robot did not report, or did not reach a pose, in time."""


@dataclass
class _Frame:
    joint_state: JointState
    images: dict[str, Image]


class CalibrationRun:
    """Moves `spec`'s robot under namespace `ns` and collects `MarkerView`s per camera."""

    def __init__(self, session: zenoh.Session, ns: str, spec: RobotSpec,
                 cameras: Mapping[str, PinholeCamera]) -> None:
        self.spec, self.cameras = spec, cameras
        self.robot = RobotModel(spec)
        self.mover = JointMover(spec)
        self._detector = detector_params(spec.extra.get("perception"))
        self._lock = threading.Lock()
        self._new_state = threading.Event()
        self._state: JointState | None = None
        self._images: dict[int, dict[str, Image]] = {}
        self._states: dict[int, JointState] = {}
        self._command = session.declare_publisher(f"{ns}/command/joint_velocity", encoding=JSON,
                                                  congestion_control=zenoh.CongestionControl.BLOCK)
        self._subscribers = [session.declare_subscriber(f"{ns}/joint_state", self._on_joint_state),
                             *(session.declare_subscriber(f"{ns}/camera/{side}/image", self._on_image(side))
                               for side in SIDES)]

    # -- callbacks ---------------------------------------------------------------------
    def _on_joint_state(self, sample: zenoh.Sample) -> None:
        try:
            state = decode_joint_state(sample.payload.to_bytes(), self.spec.controlled_joints,
                                       self.robot.scalar_joints)
        except InvalidInputError:
            return
        with self._lock:
            self._state = state
            if state.seq is not None:
                self._states[state.seq] = state
                for old in [k for k in self._states if k < state.seq - 60]:
                    del self._states[old]
        self._new_state.set()

    def _on_image(self, side: str) -> Callable[[zenoh.Sample], None]:
        def callback(sample: zenoh.Sample) -> None:
            attachment = sample.attachment.to_bytes() if sample.attachment is not None else None
            try:
                image = decode_image(sample.payload.to_bytes(), attachment)
            except InvalidInputError:
                return
            with self._lock:
                self._images.setdefault(image.seq, {})[side] = image
                for old in [k for k in self._images if k < image.seq - 60]:
                    del self._images[old]

        return callback

    # -- the run -----------------------------------------------------------------------
    def q_now(self, timeout_s: float = 10.0) -> np.ndarray:
        """The controlled joints' positions now [rad]; `robot` is set to the whole joint state."""
        return self._controlled_q(self._wait_state(timeout_s))

    def _controlled_q(self, state: JointState) -> np.ndarray:
        """`state`'s controlled joints [rad], after setting `robot` to all of `state`."""
        self.robot.set_joint_positions(state.names, state.position)
        index = {n: i for i, n in enumerate(state.names)}
        return np.array([state.position[index[j]] for j in self.spec.controlled_joints])

    def visit(self, q_goal: np.ndarray, on_step: Callable[[], None] | None = None) -> dict[str, MarkerView] | None:
        """Move to `q_goal`, then sample it: the marker view per camera that saw both
        markers in every sampled frame (None if neither did)."""
        self.mover.goal = q_goal
        self._drive(lambda q: self.mover.arrived(q), POSE_TIMEOUT_S, on_step)
        self._drive(_frames_passed(SETTLE_FRAMES), POSE_TIMEOUT_S, on_step)
        first = self._wait_state(1.0).seq or 0
        self._drive(_frames_passed(SAMPLE_FRAMES + 2), POSE_TIMEOUT_S, on_step)
        return self._views(self._frames_since(first)[:SAMPLE_FRAMES])

    def stop(self) -> None:
        """Brake to standstill (a few frames at the acceleration limit), then zeros."""
        self.mover.goal = None
        with contextlib.suppress(CalibrationTimeoutError):  # no joint states: the robot holds by itself
            self._drive(lambda q: bool(np.max(np.abs(self.mover.v_prev)) == 0.0), 5.0, None)
        self._send(np.zeros(len(self.spec.controlled_joints)), None)

    def close(self) -> None:
        self._command.undeclare()
        for subscriber in self._subscribers:
            subscriber.undeclare()

    # -- helpers -----------------------------------------------------------------------
    def _wait_state(self, timeout_s: float) -> JointState:
        deadline = time.monotonic() + timeout_s
        while True:
            with self._lock:
                state = self._state
            if state is not None:
                return state
            if time.monotonic() > deadline:
                raise CalibrationTimeoutError(f"no joint_state from the robot within {timeout_s} s")
            time.sleep(0.01)

    def _drive(self, done: Callable[[np.ndarray], bool], timeout_s: float, on_step: Callable[[], None] | None) -> None:
        """One command per new joint state until `done(q)` holds."""
        deadline = time.monotonic() + timeout_s
        last_stamp: float | None = None
        while True:
            if not self._new_state.wait(timeout=1.0):
                raise CalibrationTimeoutError("the robot stopped sending joint states")
            self._new_state.clear()
            state = self._wait_state(0.0)
            q = self._controlled_q(state)
            dt_s = 1.0 / 30.0 if last_stamp is None else min(max(state.stamp - last_stamp, 1e-3), 0.1)
            last_stamp = state.stamp
            self._send(self.mover.command(q, dt_s), state.seq)
            if on_step is not None:
                on_step()
            if done(q):
                return
            if time.monotonic() > deadline:
                error_rad = np.max(np.abs(self.mover.goal - q)) if self.mover.goal is not None else 0.0
                raise CalibrationTimeoutError(f"pose not reached in {timeout_s} s (joint error {error_rad:.4f} rad)")

    def _send(self, velocity: np.ndarray, frame_seq: int | None) -> None:
        self._command.put(encode_joint_command(time.time(), frame_seq, self.spec.controlled_joints, velocity,
                                               "velocity"))

    def _frames_since(self, first: int) -> list[_Frame]:
        with self._lock:
            return [_Frame(self._states[k], dict(self._images[k])) for k in sorted(self._images)
                    if k >= first and k in self._states and len(self._images[k]) == 2]

    def _views(self, frames: list[_Frame]) -> dict[str, MarkerView] | None:
        views: dict[str, MarkerView] = {}
        for side in SIDES:
            tracker = GripperTracker(self._detector)
            pixels, points = [], []
            for frame in frames:
                detection = tracker.update(frame.images[side].pixels)
                if detection.fingertips_px is None:
                    break
                self.robot.set_joint_positions(frame.joint_state.names, frame.joint_state.position)
                pixels.append(detection.fingertips_px)
                points.append(fingertips_in(self.robot, self.cameras[side].parent_frame))
            else:  # every frame showed both markers
                if frames:
                    views[side] = MarkerView(np.mean(points, axis=0), np.mean(pixels, axis=0))
        return views or None


def _frames_passed(count: int) -> Callable[[np.ndarray], bool]:
    seen = [0]

    def done(_q: np.ndarray) -> bool:
        seen[0] += 1
        return seen[0] >= count

    return done
