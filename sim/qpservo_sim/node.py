"""The sim's Zenoh node: publishes what the World renders and measures, applies commands.

Per frame `k` (period `1 / rate_hz`): publish `joint_state`, the stereo images and
`sim/truth` stamped with sim time and `seq = k` (`FramePublisher`), then advance the
physics one period. Real-time mode paces physics against the monotonic clock in ~10 ms
chunks and applies the latest command, holding still once none arrived for
`hold_timeout_s`. Lockstep mode waits (at most `lockstep_wait_s` of wall time) for a motion command
with `frame_seq == k`, applies it (or holds) for exactly one period, and goes on,
so runs repeat exactly. Gripper commands apply at the next physics chunk; in
lockstep, one sent before frame k's motion command applies with it.

A perturbed world (`World.perturbation`, `--perturb`; `calib_error_*` add to its
`[cameras]`) publishes camera info off from the true cameras (`calibration`), a joint
state through the sensor's offsets, noise and delay (`noise`), and drops and delays
image pairs (`FramePublisher`). In lockstep the awaited command is the one answering the
images that went out this frame (a delayed frame's, `round(image_delay_s rate)` frames
back); a frame that sent none (dropped, or the delay line still filling) waits for
nothing and keeps the last command, as a robot's controller would.

Zenoh callbacks only decode into `_Inbox` and set an event; the loop thread owns
the World. Camera info is published at 1 Hz and answered (`CameraInfoPublisher`); resets
are queued by the `sim/reset` queryable and done between frames.

Two clocks: `sim_time_s` (the World's physics time) stamps everything published, as a
robot's own clock would; `mono_s` (`time.monotonic()`) paces real time and times the
hold and lockstep timeouts. Every wire message is encoded or decoded by `qpservo.messages`.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import zenoh

from qpservo.camera import SIDES, PinholeCamera
from qpservo.camera_publishing import CameraInfoPublisher
from qpservo.errors import InvalidInputError
from qpservo.messages import (
    JointCommand,
    decode_gripper,
    decode_joint_command,
    encode_error,
    encode_reset_reply,
)
from qpservo.transport import JSON, namespace
from qpservo_sim.calibration import published_cameras
from qpservo_sim.frame_publisher import FramePublisher
from qpservo_sim.noise import JointStateSensor
from qpservo_sim.recorder import StereoRecorder
from qpservo_sim.world import World

MAX_LAG_S = 0.25
"""Real time: a sim this far behind the monotonic clock stops trying to catch up [s]."""


@dataclass(frozen=True)
class NodeConfig:
    """Timing and namespacing of the sim node [s, Hz, mm, deg]."""

    name: str = "panda"
    rate_hz: float = 30.0
    lockstep: bool = False
    hold_timeout_s: float = 0.1
    lockstep_wait_s: float = 1.0
    info_period_s: float = 1.0
    chunk_s: float = 0.01
    calib_error_mm: float = 0.0
    calib_error_deg: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        if not 0.0 < self.rate_hz <= 1000.0:
            raise InvalidInputError(f"--rate must be in (0, 1000] Hz, got {self.rate_hz}")
        if self.calib_error_mm < 0.0 or self.calib_error_deg < 0.0:
            raise InvalidInputError("calibration errors must be >= 0")


@dataclass(frozen=True)
class _Motion:
    kind: str  # "velocity" | "acceleration"
    command: JointCommand
    received_mono_s: float


class _Inbox:
    """What the callbacks hand to the loop thread: the latest motion command, pending
    gripper actions and rejected inputs. Every method is O(1) under one lock."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.wake = threading.Event()
        self._motion: _Motion | None = None
        self._gripper: deque[str] = deque(maxlen=16)
        self._errors: deque[tuple[str, str]] = deque(maxlen=256)

    def put_motion(self, motion: _Motion) -> None:
        with self._lock:
            self._motion = motion
        self.wake.set()

    def put_gripper(self, action: str) -> None:
        with self._lock:
            self._gripper.append(action)
        self.wake.set()

    def put_error(self, key: str, reason: str) -> None:
        with self._lock:
            self._errors.append((key, reason))
        self.wake.set()

    def motion(self) -> _Motion | None:
        with self._lock:
            return self._motion

    def take_gripper(self) -> list[str]:
        with self._lock:
            actions = list(self._gripper)
            self._gripper.clear()
        return actions

    def take_errors(self) -> list[tuple[str, str]]:
        with self._lock:
            errors = list(self._errors)
            self._errors.clear()
        return errors


class SimNode:
    """Publishers, subscribers and queryables of one simulated robot on a Zenoh session.

    Args:
        session: an open Zenoh session (the caller closes it after `close()`).
        world: the World to run; the node owns it from the thread that calls `run`.
        config: rates, timeouts, namespace, calibration error (added to the world's
            perturbation), the seed of the draws (unless the perturbation gives one).
        record: where to write the published frames as files (`qpservo sim --record DIR`).
    """

    def __init__(self, session: zenoh.Session, world: World, config: NodeConfig, record: Path | None = None) -> None:
        self.session = session  # held: entities die with a collected session
        self.world = world
        self.config = config
        self.ns = namespace(config.name)
        self.seq = 0
        self._inbox = _Inbox()
        perturbation = world.perturbation.with_calibration_error(config.calib_error_mm, config.calib_error_deg)
        seed = perturbation.seed_or(config.seed)
        self.published_cameras: dict[str, PinholeCamera] = dict(
            zip(SIDES, published_cameras(world.camera_models(), perturbation.cameras, seed), strict=True))
        ns, block = self.ns, zenoh.CongestionControl.BLOCK
        sensor = JointStateSensor(world.scene.joint_noise, seed, perturbation.joint_state.noise_std_rad,
                                  world.joint_offsets_rad, perturbation.joint_state.delay_s)
        delay_s = perturbation.transport.image_delay_s
        self._recorder = StereoRecorder(record, self.published_cameras, config.rate_hz) if record else None
        self._frames = FramePublisher(session, ns, world, sensor, frame_drop=perturbation.transport.frame_drop,
                                      image_delay=round(delay_s * config.rate_hz) if config.lockstep else delay_s,
                                      seed=seed, recorder=self._recorder)
        self._info = CameraInfoPublisher(session, ns, self.published_cameras, config.info_period_s)
        self._error_pub = session.declare_publisher(f"{ns}/errors", encoding=JSON,
                                                    congestion_control=block)
        # One subscriber for every command key: Zenoh then runs its callbacks in arrival
        # order, so a gripper command sent before a frame's velocity command applies
        # with it (separate subscribers may run on different threads, reordered).
        self._handlers: dict[str, Callable[[bytes], None]] = {
            f"{ns}/command/joint_velocity": self._on_motion("velocity"),
            f"{ns}/command/joint_acceleration": self._on_motion("acceleration"),
            f"{ns}/command/gripper": self._on_gripper,
        }
        self._subscriber = session.declare_subscriber(f"{ns}/command/**", self._on_command)
        self._reset_queryable = session.declare_queryable(f"{ns}/sim/reset")
        self._frame_mono_s = time.monotonic()
        self._applied: _Motion | None = None

    # -- Zenoh callbacks: decode, store, return ----------------------------------------
    def _on_command(self, sample: zenoh.Sample) -> None:
        key = str(sample.key_expr)
        handler = self._handlers.get(key)
        if handler is None:
            return  # not a command the sim knows (another node's key)
        try:
            handler(sample.payload.to_bytes())
        except InvalidInputError as exc:
            self._inbox.put_error(key, str(exc))

    def _on_motion(self, kind: str) -> Callable[[bytes], None]:
        def handle(payload: bytes) -> None:
            cmd = decode_joint_command(payload, kind, self.world.arm_joints)
            self._inbox.put_motion(_Motion(kind, cmd, received_mono_s=time.monotonic()))

        return handle

    def _on_gripper(self, payload: bytes) -> None:
        self._inbox.put_gripper(decode_gripper(payload))

    # -- the loop ------------------------------------------------------------------------
    def run(self, stop: threading.Event, max_frames: int | None = None) -> None:
        """Publish and step frames until `stop` is set (or `max_frames` were published).

        Frame `f` lasts `round((f + 1) S) - round(f S)` physics steps, `S = 1 / (rate dt)`,
        so frames average exactly `1 / rate_hz` (16 or 17 steps of 2 ms at 30 Hz).
        """
        steps_per_frame = 1.0 / (self.config.rate_hz * self.world.timestep_s)
        self._frame_mono_s = time.monotonic()
        published = 0
        while not stop.is_set() and (max_frames is None or published < max_frames):
            self._serve_resets()
            self._info.tick(time.monotonic())
            sent = self._frames.publish(self.seq, now=self.seq if self.config.lockstep else time.monotonic())
            self._publish_errors()
            steps = max(1, round((published + 1) * steps_per_frame)
                        - round(published * steps_per_frame))
            published += 1
            if self.config.lockstep:
                self._advance_lockstep(steps, stop, sent[-1] if sent else None)
            else:
                self._advance_realtime(steps, stop)
            self.seq += 1

    def _publish_errors(self) -> None:
        for key, reason in self._inbox.take_errors():
            self._error_pub.put(encode_error(self.world.time_s, key, reason))

    def _serve_resets(self) -> None:
        while (query := self._reset_queryable.try_recv()) is not None:
            self.world.reset()
            if self._frames.delayed is not None:
                self._frames.delayed.clear()  # images of the world before the reset
            reply = encode_reset_reply(self.world.time_s, self.seq, self.world.scene.name)
            query.reply(f"{self.ns}/sim/reset", reply, encoding=JSON)

    def _apply(self, motion: _Motion | None) -> None:
        for action in self._inbox.take_gripper():
            try:
                self.world.set_gripper(action)
            except InvalidInputError as exc:
                self._inbox.put_error(f"{self.ns}/command/gripper", str(exc))
        if motion is None:
            self.world.hold()
        elif motion.kind == "velocity":
            self.world.apply_velocity(motion.command.names, motion.command.values)
        elif motion is not self._applied:  # each acceleration command acts for one period
            self.world.apply_acceleration(motion.command.names, motion.command.values,
                                          duration_s=1.0 / self.config.rate_hz)
        self._applied = motion

    def _advance_lockstep(self, steps: int, stop: threading.Event, awaited_seq: int | None) -> None:
        """Wait for the command of frame `awaited_seq` (None: none, keep the last one), apply
        it for `steps` physics steps."""
        if awaited_seq is None:
            self._apply(self._applied)
            self.world.step_frame(steps * self.world.timestep_s)
            return
        deadline_mono_s = time.monotonic() + self.config.lockstep_wait_s
        while not stop.is_set():
            motion = self._inbox.motion()
            if motion is not None and motion.command.frame_seq == awaited_seq:
                break
            if time.monotonic() >= deadline_mono_s:
                motion = None
                break
            self._inbox.wake.wait(timeout=0.01)
            self._inbox.wake.clear()
            self._publish_errors()
        else:
            return
        self._apply(motion)
        self.world.step_frame(steps * self.world.timestep_s)

    def _advance_realtime(self, steps: int, stop: threading.Event) -> None:
        dt_s = self.world.timestep_s
        chunk = max(1, round(self.config.chunk_s / dt_s))
        done = 0
        while done < steps and not stop.is_set():
            motion = self._inbox.motion()
            fresh = motion is not None and (
                time.monotonic() - motion.received_mono_s <= self.config.hold_timeout_s
            )
            self._apply(motion if fresh else None)
            n = min(chunk, steps - done)
            self.world.step_frame(n * dt_s)
            done += n
            self._wait_until(self._frame_mono_s + done * dt_s, stop)
        self._frame_mono_s += steps * dt_s
        if time.monotonic() - self._frame_mono_s > MAX_LAG_S:  # too slow: do not catch up
            self._frame_mono_s = time.monotonic()

    def _wait_until(self, mono_s: float, stop: threading.Event) -> None:
        """Sleep until `mono_s`, putting delayed images out when they are due."""
        while not stop.is_set():
            now = time.monotonic()
            self._frames.flush(now)
            due = self._frames.delayed.next_due if self._frames.delayed is not None else None
            wake = mono_s if due is None else min(mono_s, due)
            if wake - now <= 0.0:
                if mono_s - now <= 0.0:
                    return
                continue
            stop.wait(wake - now)

    def close(self) -> None:
        """Undeclare everything this node declared."""
        self._frames.close()
        if self._recorder is not None:
            self._recorder.close()
        self._info.close()
        entities: list[Any] = [self._error_pub, self._subscriber, self._reset_queryable]
        for entity in entities:
            entity.undeclare()
