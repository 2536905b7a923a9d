"""The servo service: Zenoh in, `Controller.step`, Zenoh out (`qpservo serve`).

Threads: Zenoh's callbacks only validate and store into `Inbox` (latest few images
per camera as zero-copy views, latest joint state, control messages in order,
rejections) and wake the worker; one worker thread pairs the newest left/right
images with equal `seq`, runs perception and the controller, and publishes. Older frames are dropped, never
queued: the service always answers the newest pair, so it never builds a backlog.

Each frame pair gets one joint command (zeros while idle, holding or halted, so a
sim in lockstep never waits). Without fresh images or joint state for
`stale_timeout_s` the service halts (`stale_images` / `stale_joint_state`), brakes
at the acceleration limit, and resumes by itself when input returns.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import zenoh

from qpservo.camera import PinholeCamera
from qpservo.config import Config
from qpservo.controller import Command, Controller, ControllerStatus, Observation, StereoTarget
from qpservo.errors import InvalidInputError, QPServoError
from qpservo.joint_filter import rolling_average
from qpservo.messages import (
    Image,
    JointState,
    QPStatus,
    ServiceStatus,
    TargetRequest,
    decode_camera_info,
    decode_gripper,
    decode_image,
    decode_joint_state,
    decode_target,
    decode_trigger,
    encode,
    encode_error,
    encode_gripper,
    encode_joint_command,
    encode_target,
)
from qpservo.mission import Mission, State
from qpservo.perception.gripper import GripperDetection, detector_params
from qpservo.perception.tracker import GripperTracker
from qpservo.robot import RobotModel, RobotSpec
from qpservo.status import StatusCode
from qpservo.target_follower import TargetFollower
from qpservo.transport import namespace

JSON = zenoh.Encoding.APPLICATION_JSON
SIDES = ("left", "right")
IMAGES_KEPT = 4
CONTROLS_KEPT = 4096
FINGER_STILL_M_S = 0.005
"""Finger speed below which a gripper action counts as settled [m/s or rad/s]."""

_HALT_REASONS = {
    StatusCode.UNREACHABLE: "unreachable",
    StatusCode.FEATURE_LOST: "feature_lost",
    StatusCode.QP_FAILED: "qp_failed",
}


@dataclass
class Inbox:
    """What the callbacks hand the worker (guarded by `lock`). Callbacks validate what is
    cheap to validate (JSON, sizes; images are zero-copy views), so every rejected
    message gets its own entry in `errors`."""

    lock: threading.Lock = field(default_factory=threading.Lock)
    wake: threading.Event = field(default_factory=threading.Event)
    images: dict[str, dict[int, tuple[Image, float]]] = field(default_factory=lambda: {s: {} for s in SIDES})
    joint_state: tuple[JointState, float] | None = None
    infos: dict[str, PinholeCamera] = field(default_factory=dict)
    controls: deque[tuple[str, bytes]] = field(default_factory=lambda: deque(maxlen=CONTROLS_KEPT))
    errors: deque[tuple[str, str]] = field(default_factory=lambda: deque(maxlen=CONTROLS_KEPT))

    def reject(self, key: str, reason: str) -> None:
        with self.lock:
            self.errors.append((key, reason))
        self.wake.set()


TRACK_CLEAN_SCORE = 0.88
"""A tracked target moves only on a clean match (NCC >= this; unoccluded ~0.98 on Atlas): the
gripper reaching it covers the patch and would drag a looser match along (TargetTracker)."""


class ServoService:
    """One robot's servo service on an open Zenoh session."""

    def __init__(self, session: zenoh.Session, spec: RobotSpec, config: Config, name: str) -> None:
        self.session, self.spec, self.config = session, spec, config
        self.ns = ns = namespace(name)
        self.robot = RobotModel(spec)
        self.inbox = Inbox()
        self.mission = Mission()
        self.controller: Controller | None = None
        self.cameras: dict[str, PinholeCamera] = {}
        detector = detector_params(spec.extra.get("perception"))  # robot TOML [perception]
        self.trackers = {s: GripperTracker(detector) for s in SIDES}
        self.followers: dict[str, TargetFollower | None] = {}
        """With `track_target`: one per target not yet done (active, queued, or the reached one
        still tracked), by id, each following its click from the frame it was made on (None:
        the click has no texture to follow and stays fixed)."""
        self._last_pixels: tuple[np.ndarray, np.ndarray] | None = None
        self.state: State = State.FAULT
        self.reason: str | None = "no_camera_info"
        self.last_status: ControllerStatus | None = None
        self.target_px: list[list[float]] | None = None
        """The target's current pixel in each image (the click, or where it was followed to)."""
        self.frame_seq: int | None = None
        self.frame_stamp: float | None = None
        self.latency_ms = math.nan
        self.stages_ms: dict[str, float] = {}
        """Where the last servoed frame's latency went [ms]: `wait` (arrival of the pair to the
        worker taking it), `perception` (gripper and target), `control` (the QP step),
        `publish` (the commands onto Zenoh)."""
        self._filter: deque[JointState] = deque(maxlen=config.service.joint_filter_frames)
        self._joint_state: JointState | None = None
        self._joint_state_s = -math.inf
        self._frame_s = time.monotonic()
        self._next_status_s = 0.0
        self._last_published: tuple[Any, ...] = ()
        self._last_stale_command_s = -math.inf
        out = config.service.command_output
        self._command_pubs = {
            field_name: session.declare_publisher(f"{ns}/command/joint_{field_name}", encoding=JSON,
                                                  congestion_control=zenoh.CongestionControl.BLOCK)
            for field_name in ("velocity", "acceleration")
            if out in (field_name, "both")
        }
        self._gripper_pub = session.declare_publisher(f"{ns}/command/gripper", encoding=JSON)
        self._status_pub = session.declare_publisher(f"{ns}/status", encoding=JSON)
        self._error_pub = session.declare_publisher(
            f"{ns}/errors", encoding=JSON, congestion_control=zenoh.CongestionControl.BLOCK
        )
        subscriptions = {
            f"{ns}/camera/left/image": self._on_image("left"),
            f"{ns}/camera/right/image": self._on_image("right"),
            f"{ns}/camera/left/info": self._on_info("left"),
            f"{ns}/camera/right/info": self._on_info("right"),
            f"{ns}/joint_state": self._on_joint_state,
            **{f"{ns}/{key}": self._on_control(f"{ns}/{key}") for key in ("target", "gripper", "stop", "resume")},
        }
        self._subscribers = [session.declare_subscriber(k, cb) for k, cb in subscriptions.items()]
        self._config_queryable = session.declare_queryable(f"{ns}/config", self._answer_config)
        self._queue_reply = b'{"active": null, "queue": []}'
        self._queue_queryable = session.declare_queryable(f"{ns}/queue", self._answer_queue)
        self._request_camera_info()

    # ----------------------------------------------------------------- callbacks
    def _on_image(self, side: str) -> Any:
        key = f"{self.ns}/camera/{side}/image"

        def callback(sample: zenoh.Sample) -> None:
            arrival = time.monotonic()
            attachment = sample.attachment.to_bytes() if sample.attachment is not None else None
            try:
                image = decode_image(sample.payload.to_bytes(), attachment)
            except InvalidInputError as exc:
                self.inbox.reject(key, str(exc))
                return
            with self.inbox.lock:
                images = self.inbox.images[side]
                images[image.seq] = (image, arrival)
                while len(images) > IMAGES_KEPT:
                    del images[min(images)]
            self.inbox.wake.set()

        return callback

    def _on_info(self, side: str) -> Any:
        key = f"{self.ns}/camera/{side}/info"

        def callback(sample: zenoh.Sample) -> None:
            self._store_info(side, key, sample.payload.to_bytes())

        return callback

    def _store_info(self, side: str, key: str, payload: bytes) -> None:
        try:
            camera = decode_camera_info(payload)
        except InvalidInputError as exc:
            self.inbox.reject(key, str(exc))
            return
        with self.inbox.lock:
            self.inbox.infos[side] = camera
        self.inbox.wake.set()

    def _on_joint_state(self, sample: zenoh.Sample) -> None:
        arrival = time.monotonic()
        try:
            state = decode_joint_state(sample.payload.to_bytes(), self.spec.controlled_joints, self.robot.scalar_joints)
        except InvalidInputError as exc:
            self.inbox.reject(f"{self.ns}/joint_state", str(exc))
            return
        with self.inbox.lock:
            self.inbox.joint_state = (state, arrival)
        self.inbox.wake.set()

    def _on_control(self, key: str) -> Any:
        def callback(sample: zenoh.Sample) -> None:
            with self.inbox.lock:
                self.inbox.controls.append((key, sample.payload.to_bytes()))
            self.inbox.wake.set()

        return callback

    def _answer_config(self, query: zenoh.Query) -> None:
        query.reply(f"{self.ns}/config", encode({"robot": self.spec.name, **self.config.to_dict()}), encoding=JSON)

    def _request_camera_info(self) -> None:
        for side in SIDES:
            key = f"{self.ns}/camera/{side}/info"
            for reply in self.session.get(key, timeout=1.0):
                if reply.ok is not None:
                    self._store_info(side, key, reply.ok.payload.to_bytes())

    # -------------------------------------------------------------------- worker
    def run(self, stop: threading.Event) -> None:
        """Serve until `stop` is set; then brake to a stop and publish it."""
        started_s = time.monotonic()
        while not stop.is_set():
            self.inbox.wake.wait(timeout=0.01)
            self.inbox.wake.clear()
            now = time.monotonic()
            self._publish_rejections()
            self._take_infos(now - started_s)
            self._take_joint_state()
            self._take_controls(now)
            frame = self._take_pair()
            if frame is not None:
                try:
                    self._on_frame(*frame)
                except QPServoError as exc:  # bad input that got this far: report, hold, go on
                    self._publish_error(f"{self.ns}/camera", f"frame {frame[0].seq}: {exc}")
                    self._publish_command(self._stop_command(), frame[0].seq)
            self._check_stale(time.monotonic())
            self._publish_status(time.monotonic())
        self._publish_command(self._stop_command(), None)

    def _publish_rejections(self) -> None:
        with self.inbox.lock:
            errors = list(self.inbox.errors)
            self.inbox.errors.clear()
        for key, reason in errors:
            self._publish_error(key, reason)

    def _take_infos(self, waited_s: float) -> None:
        with self.inbox.lock:
            infos, self.inbox.infos = self.inbox.infos, {}
        for side, camera in infos.items():
            if side not in self.cameras or camera.to_info() != self.cameras[side].to_info():
                self.cameras[side] = camera
                self.controller = None
        if self.controller is None and len(self.cameras) == 2:
            try:
                self.controller = Controller(self.robot, (self.cameras["left"], self.cameras["right"]),
                                             self.config.controller)
            except QPServoError as exc:
                self.state, self.reason = State.FAULT, f"controller: {exc}"
                return
            self.state, self.reason = State.IDLE, None
            if self.mission.active is not None:
                self._activate(self.mission.active)
        elif self.controller is None and waited_s > self.config.service.camera_info_timeout_s:
            self.reason = "no_camera_info"

    def _take_joint_state(self) -> None:
        with self.inbox.lock:
            item, self.inbox.joint_state = self.inbox.joint_state, None
        if item is not None:
            self._filter.append(item[0])
            self._joint_state, self._joint_state_s = rolling_average(self._filter), item[1]

    def _take_controls(self, now: float) -> None:
        with self.inbox.lock:
            controls = list(self.inbox.controls)
            self.inbox.controls.clear()
        for key, payload in controls:
            try:
                self._handle_control(key, payload, now)
            except InvalidInputError as exc:
                self._publish_error(key, str(exc))

    def _handle_control(self, key: str, payload: bytes, now: float) -> None:
        verb = key.rsplit("/", 1)[1]
        if verb == "gripper":
            self._gripper_pub.put(encode_gripper(now, decode_gripper(payload)))
        elif verb == "stop":
            decode_trigger(payload)
            self.mission.stopped = True
        elif verb == "resume":
            decode_trigger(payload)
            self.mission.stopped = False
            if self.mission.active is not None:  # retry a target that stalled
                self._activate(self.mission.active)
        else:
            self._submit_target(payload)
        self._next_status_s = 0.0  # publish on every change

    def _submit_target(self, payload: bytes) -> None:
        if len(self.cameras) < 2:
            raise InvalidInputError("target refused: the camera info of both cameras has not arrived yet")
        sizes = [(self.cameras[s].width, self.cameras[s].height) for s in SIDES]
        default_id = f"target-{time.time_ns()}"
        request = decode_target(payload, sizes, default_id)
        _stereo_target(request)  # validate before anything changes
        if self.mission.submit(request):
            self._activate(request)
        self._start_following(request)

    def _start_following(self, request: TargetRequest) -> None:
        """Follow a new target from the newest frame (the one the user clicked on), so a
        queued target is where the click meant when its turn comes, however the cameras moved."""
        self.followers.pop(request.id, None)
        if not self.config.service.track_target or self._last_pixels is None or self.controller is None:
            return  # no frame yet: started on the first one
        try:
            follower = TargetFollower(self.robot, self.controller.cameras, self._last_pixels,
                                      [request.left_px, request.right_px], TRACK_CLEAN_SCORE)
        except InvalidInputError:
            follower = None  # too close to the border or no texture to track: the click stays fixed
        self.followers[request.id] = follower

    def _activate(self, request: TargetRequest) -> None:
        """Make `request` the controller's target."""
        self.last_status = None  # no error is reported for it before its first frame
        self.target_px = [list(request.left_px), list(request.right_px)]
        if self.controller is not None:
            self.controller.set_target(_stereo_target(request))

    def _take_pair(self) -> tuple[Image, Image, float] | None:
        """The newest left/right images with equal `seq`; older ones are dropped, newer
        unpaired ones wait for their partner. A sim numbers its joint states like its
        frames: while the latest joint state is the previous frame's, the pair waits for
        its own (up to the stale timeout)."""
        with self.inbox.lock:
            left, right = self.inbox.images["left"], self.inbox.images["right"]
            common = set(left) & set(right)
            if not common:
                return None
            seq = max(common)
            (image_l, t_l), (image_r, t_r) = left[seq], right[seq]
            arrival = max(t_l, t_r)
            state_seq = self._joint_state.seq if self._joint_state is not None else None
            behind = state_seq == seq - 1 and self.inbox.joint_state is None
            if behind and time.monotonic() - arrival < self.config.service.stale_timeout_s:
                return None
            for images in (left, right):
                for old in [k for k in images if k <= seq]:
                    del images[old]
        return image_l, image_r, arrival

    # --------------------------------------------------------------------- frames
    def _on_frame(self, left: Image, right: Image, arrival_s: float) -> None:
        now = time.monotonic()
        self.frame_seq, self.frame_stamp, self._frame_s = left.seq, left.stamp, now
        joint_state = self._joint_state
        if self.controller is None:
            self._publish_command(self._zero_command(), left.seq, arrival_s)
            return
        same_frame = joint_state is not None and joint_state.seq == left.seq
        if joint_state is None or (not same_frame and now - self._joint_state_s > self.config.service.stale_timeout_s):
            self.state, self.reason = State.HALTED, "stale_joint_state"
            self._publish_command(self.controller.brake(), left.seq, arrival_s)
            return
        detections = {s: self.trackers[s].update(img.pixels) for s, img in zip(SIDES, (left, right), strict=True)}
        self._follow_targets((left, right), list(detections.values()), joint_state)
        observation = Observation(
            joint_state.names, joint_state.position, joint_state.velocity,
            tuple(d.fingertips_px if d.found else None for d in detections.values()),  # type: ignore[arg-type]
        )
        perceived = time.monotonic()
        command = self._decide(observation, now, left.stamp)
        decided = time.monotonic()
        published = self._publish_command(command, left.seq, arrival_s)
        self.stages_ms = {"wait": (now - arrival_s) * 1e3, "perception": (perceived - now) * 1e3,
                          "control": (decided - perceived) * 1e3, "publish": (published - decided) * 1e3}

    def _follow_targets(self, images: tuple[Image, Image], detections: list[GripperDetection],
                        joint_state: JointState) -> None:
        """With `track_target`, move every pending target with its clicked patch
        (`TargetFollower`: matched while the gripper is away, anchored when it covers it),
        and the controller's with the active one (or the reached one it keeps tracking)."""
        self._last_pixels = (images[0].pixels, images[1].pixels)
        if not self.config.service.track_target or self.controller is None:
            return
        mission = self.mission
        current = mission.active
        if current is None and self.config.controller.after_convergence == "track":
            current = mission.reached
        pending = {r.id: r for r in (*mission.queue, current) if r is not None}
        for done in set(self.followers) - set(pending):
            del self.followers[done]
        for request in [r for r in pending.values() if r.id not in self.followers]:
            self._start_following(request)  # submitted before any frame
        self.robot.set_joint_positions(joint_state.names, joint_state.position)
        for target_id, follower in self.followers.items():
            tracked = follower.update(self._last_pixels, detections) if follower is not None else None
            if tracked is not None and current is not None and target_id == current.id \
                    and self.controller.target is not None:
                self.target_px = [[float(p[0]), float(p[1])] for p in tracked]
                self.controller.retarget((float(tracked[0][0]), float(tracked[0][1])),
                                         (float(tracked[1][0]), float(tracked[1][1])))

    def _decide(self, observation: Observation, now: float, stamp_s: float) -> Command:
        """Run the controller and turn its status into the service state. Gripper actions
        are timed on the frame's stamp `stamp_s` (the robot's clock), not the service's
        `now`: the fingers settle in robot time, however fast a lockstep sim runs."""
        assert self.controller is not None
        mission = self.mission
        if mission.grasp is not None:
            fingers_still = self._fingers_still(observation)
            s = self.config.service
            if mission.update_grasp(stamp_s, fingers_still, s.grasp_settle_s, s.grasp_timeout_s) and mission.active:
                self._activate(mission.active)
        if mission.stopped:
            self.state, self.reason = State.HALTED, "stopped"
            return self.controller.brake()
        if mission.grasp is not None:
            self.state, self.reason = State.GRASPING, None
            return self.controller.brake()
        if mission.active is None:
            tracking = mission.reached is not None and self.config.controller.after_convergence == "track"
            if self.controller.target is not None and not tracking:
                self.controller.set_target(None)
            command, status = self.controller.step(observation)
            if tracking:  # still servoing the reached target's error: report it
                self.last_status = status
            self.state = State.CONVERGED if mission.reached is not None else State.IDLE
            self.reason = None
            return command
        command, status = self.controller.step(observation)
        self.last_status = status
        if status.code is StatusCode.CONVERGED:
            self.state, self.reason = State.CONVERGED, None
            self._publish_status(now, force=True)  # every client sees each arrival
            action = mission.arrive(stamp_s)
            if action is not None:
                self._gripper_pub.put(encode_gripper(now, action))
                self.state, self.reason = State.GRASPING, None
            elif mission.active is not None:
                self._activate(mission.active)
                self.state, self.reason = State.SERVOING, None
            else:
                self.state, self.reason = State.CONVERGED, None
            self._next_status_s = 0.0
        elif status.code in _HALT_REASONS:
            self.state, self.reason = State.HALTED, _HALT_REASONS[status.code]
        else:
            self.state, self.reason = State.SERVOING, None
        return command

    def _fingers_still(self, observation: Observation) -> bool:
        index = {n: i for i, n in enumerate(observation.joint_names)}
        speeds = [abs(observation.qdot[index[j]]) for j in self.spec.gripper_joints if j in index]
        return all(v < FINGER_STILL_M_S for v in speeds)

    def _check_stale(self, now: float) -> None:
        if self.controller is None or now - self._frame_s <= self.config.service.stale_timeout_s:
            return
        self.state, self.reason = State.HALTED, "stale_images"
        if now - self._last_stale_command_s >= self.controller.dt_s:
            self._last_stale_command_s = now
            self._publish_command(self.controller.brake(), None)

    def _stop_command(self) -> Command:
        return self.controller.brake() if self.controller is not None else self._zero_command()

    def _zero_command(self) -> Command:
        n = len(self.spec.controlled_joints)
        return Command(self.spec.controlled_joints, np.zeros(n), np.zeros(n))

    # ----------------------------------------------------------------- publishing
    def _publish_command(self, command: Command, frame_seq: int | None, arrival_s: float | None = None) -> float:
        """Put the command on every configured key; returns when it was done [s, monotonic]."""
        now = time.monotonic()
        values = {"velocity": command.velocity_rad_s, "acceleration": command.acceleration_rad_s2}
        for field_name, publisher in self._command_pubs.items():
            publisher.put(encode_joint_command(now, frame_seq, command.joint_names, values[field_name], field_name))
        done = time.monotonic()
        if arrival_s is not None:
            self.latency_ms = (done - arrival_s) * 1e3
        return done

    def _publish_error(self, key: str, reason: str) -> None:
        self._error_pub.put(encode_error(time.time(), key, reason))

    def status_message(self) -> ServiceStatus:
        status = self.last_status if self.state is not State.IDLE else None
        target_px = None
        if status is not None and self.target_px is not None:
            (u_l, v_l), (u_r, v_r) = self.target_px
            target_px = ((u_l, v_l), (u_r, v_r))
        return ServiceStatus(
            stamp=time.time(),
            state=self.state.value,
            reason=self.reason,
            target_id=self.mission.target_id,
            queue_ids=tuple(r.id for r in self.mission.queue),
            error=status_error(status.error) if status is not None else (),
            error_norm_px=status.error_norm_px if status else 0.0,
            initial_error_norm_px=status.initial_error_norm_px if status else 0.0,
            frame_seq=self.frame_seq,
            frame_stamp=self.frame_stamp,
            latency_ms=self.latency_ms if math.isfinite(self.latency_ms) else None,
            stages_ms=dict(self.stages_ms),
            target_px=target_px,
            qp=QPStatus(status.solver, status.solve_us, status.active_limits) if status
            else QPStatus(self.config.controller.solver),
        )

    def _publish_status(self, now: float, force: bool = False) -> None:
        queue_ids = tuple(r.id for r in self.mission.queue)
        key = (self.state, self.reason, self.mission.target_id, queue_ids)
        if not force and now < self._next_status_s and key == self._last_published:
            return
        self._last_published = key
        self._next_status_s = now + 1.0 / self.config.service.status_rate_hz
        self._queue_reply = self._queue_message()
        self._status_pub.put(self.status_message().encode())

    def _queue_message(self) -> bytes:
        """`{ns}/queue`'s reply: `{"active": TARGET|null, "queue": [TARGET, ...]}`, where
        `active` is the target the status's `target_id` names (the reached one once there)."""
        current = self.mission.active or self.mission.reached
        active = encode_target(current) if current is not None else b"null"
        return b'{"active": %s, "queue": [%s]}' % (active, b", ".join(map(encode_target, self.mission.queue)))

    def _answer_queue(self, query: zenoh.Query) -> None:
        """From Zenoh's thread: the reply the worker made at its last status."""
        query.reply(f"{self.ns}/queue", self._queue_reply, encoding=JSON)

    def close(self) -> None:
        """Undeclare every subscriber, queryable and publisher (before the session closes)."""
        entities: list[Any] = [*self._subscribers, self._config_queryable, self._queue_queryable,
                               *self._command_pubs.values(),
                               self._gripper_pub, self._status_pub, self._error_pub]
        for entity in entities:
            entity.undeclare()


def status_error(error: np.ndarray) -> tuple[float, ...]:
    """The status's stacked image error: 4 entries [px], or 6 `(u, v, theta)` per camera
    with theta converted from the controller's radians to DEGREES (whatever the target)."""
    if len(error) == 6:
        return tuple(math.degrees(e) if i % 3 == 2 else float(e) for i, e in enumerate(error))
    return tuple(map(float, error))


def _stereo_target(request: TargetRequest) -> StereoTarget:
    angle = math.radians(request.angle_deg) if request.angle_deg is not None else None
    return StereoTarget(request.left_px, request.right_px, angle, request.tolerance_px)
