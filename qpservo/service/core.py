"""`ServoCore`: the servo service without transport, threads or a clock of its own.

One `tick(inputs) -> Outputs` per wake-up of the node's worker (whatever arrived, and
the clocks, in; what to publish out), then `published(mono_s, wall_s)` once that is
out (the frame's latency, and the status when one is due). Behaviour (INTERFACE.md
section 3): each frame pair gets one joint command (zeros while the controller is
not built, braking while halted, holding or grasping, so a sim in lockstep never
waits); no fresh pair or joint state for `stale_timeout_s` halts (`stale_images`,
`stale_joint_state`), braking at the acceleration limit, and the service resumes by
itself when input returns. The one service state is `state` (`ServiceState`).

Each frame pair's command is for the interval between its stamp and the previous answered
pair's (the robot's clock: a dropped pair, or cameras slower than `control_period_s`,
lengthen it), which the controller bounds (`qpservo.control.controller.bounded_period`).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from qpservo.camera import SIDES, PinholeCamera
from qpservo.config import Config
from qpservo.control.controller import Command, Controller, Observation, StereoTarget
from qpservo.control.status import StatusCode
from qpservo.errors import InvalidInputError, QPServoError
from qpservo.messages import (
    JointState,
    ServiceStatus,
    TargetReply,
    TargetRequest,
    decode_gripper,
    decode_target,
    decode_trigger,
)
from qpservo.perception.gripper import DetectorParams
from qpservo.robot import RobotModel
from qpservo.service.events import CONTROL_KEYS, Control, FramePair, Inputs, JointCommand, Outputs, Targets
from qpservo.service.following import Followers
from qpservo.service.joint_filter import rolling_average
from qpservo.service.mission import Mission, ServiceState, State
from qpservo.service.observing import FrameObserver
from qpservo.service.reporting import FrameReport, StatusPacer, fingertips_report, service_status
from qpservo.service.staleness import images_stale, joint_state_stale

FINGER_STILL_M_S = 0.005
"""Finger speed below which a gripper action counts as settled [m/s or rad/s]."""
HALT_REASONS = {StatusCode.UNREACHABLE: "unreachable", StatusCode.FEATURE_LOST: "feature_lost",
                StatusCode.QP_FAILED: "qp_failed"}
SERVING_NOTES = {StatusCode.ANGLE_DROPPED: "angle_dropped"}
"""The status `reason` while servoing with less than was asked (the points without the angle)."""


class ServoCore:
    """One robot's servo service (see the module docstring)."""

    def __init__(self, robot: RobotModel, config: Config, detector: DetectorParams,
                 stopwatch: Callable[[], float]) -> None:
        """`stopwatch`: the monotonic clock `mono_s` is read from [s]; read only to time a
        frame's stages (`stages_ms`), never to decide anything."""
        self.robot, self.config, self.stopwatch = robot, config, stopwatch
        self.mission = Mission()
        self.controller: Controller | None = None
        self.cameras: dict[str, PinholeCamera] = {}
        self.followers = Followers(robot, config.service.track_target, config.controller.after_convergence == "track")
        self.observer = FrameObserver(detector, self.followers)
        self.state = ServiceState(State.FAULT, "no_camera_info")
        self.frame = FrameReport()
        self.pacer = StatusPacer(config.service.status_rate_hz)
        self._joint_states: deque[JointState] = deque(maxlen=config.service.joint_filter_frames)
        self._refusals: list[tuple[str, str]] = []
        """Targets dropped when their turn came, for `{ns}/errors` (key, reason)."""
        self._joint_state: JointState | None = None
        self._joint_state_mono_s = -math.inf
        self._frame_mono_s: float | None = None
        self._answered_stamp_s: float | None = None
        """The stamp of the last frame pair answered (robot clock) [s]."""
        self._stale_command_mono_s = -math.inf
        self._answered: tuple[float, float | None, dict[str, float]] | None = None
        self._last_id_ns = 0

    # ---------------------------------------------------------------- the events
    def tick(self, inputs: Inputs) -> Outputs:
        """Take in everything that arrived; say what to publish."""
        out, targets = Outputs(), self.targets()
        self._take_infos(inputs.infos)
        if inputs.joint_state is not None:
            self._joint_states.append(inputs.joint_state)
            self._joint_state = rolling_average(self._joint_states, self.config.service.stale_timeout_s)
            self._joint_state_mono_s = inputs.joint_state_mono_s
        for control in inputs.controls:
            try:
                target_id = self._control(control, inputs.wall_s, out)
            except InvalidInputError as exc:
                out.rejections.append((control.key, str(exc)))
                if control.ticket is not None:
                    out.replies.append((control.ticket, TargetReply(False, reason=str(exc))))
                continue
            if control.ticket is not None:
                queue = tuple(r.id for r in self.mission.queue)
                out.replies.append((control.ticket, TargetReply(True, target_id, queue)))
        if self._frame_mono_s is None or inputs.frame is not None:
            self._frame_mono_s = inputs.mono_s
        if inputs.frame is not None:
            try:
                out.command = JointCommand(self._answer(inputs.frame, inputs, out), inputs.frame.left.seq)
            except QPServoError as exc:  # bad input that got this far: report, hold, go on
                out.rejections.append(("camera", f"frame {inputs.frame.left.seq}: {exc}"))
                out.command, self._answered = JointCommand(self.brake(), inputs.frame.left.seq), None
        elif self.controller is not None and images_stale(self._frame_mono_s, inputs.mono_s,
                                                          self.config.service.stale_timeout_s):
            self.state = ServiceState(State.HALTED, "stale_images")
            if inputs.mono_s - self._stale_command_mono_s >= self.controller.dt_s:
                self._stale_command_mono_s = inputs.mono_s
                out.command = JointCommand(self.controller.brake(), None)
        if self.targets() != targets:
            out.targets = self.targets()
        out.rejections.extend(self._refusals)
        self._refusals.clear()
        return out

    def published(self, mono_s: float, wall_s: float) -> ServiceStatus | None:
        """The tick's outputs are out at `mono_s`: record the answered frame's latency; the
        status to publish now, if one is due."""
        if self._answered is not None:
            (arrival_s, decided_s, stages_ms), self._answered = self._answered, None
            self.frame.latency_ms = (mono_s - arrival_s) * 1e3
            if decided_s is not None:
                self.frame.stages_ms = {**stages_ms, "publish": (mono_s - decided_s) * 1e3}
        if not self.pacer.due(mono_s, (self.state, self.mission.target_id, len(self.mission.queue))):
            return None
        return self.status(wall_s)

    def status(self, wall_s: float) -> ServiceStatus:
        return service_status(wall_s, self.state, self.mission, self.frame, self.config.controller.solver)

    def targets(self) -> Targets:
        return Targets(self.mission.active or self.mission.reached, tuple(self.mission.queue))

    def brake(self) -> Command:
        """A command toward standstill (zeros before the controller is built)."""
        return self.controller.brake() if self.controller else zero_command(self.robot.spec.controlled_joints)

    # ------------------------------------------------------------- inputs, controls
    def _take_infos(self, infos: Mapping[str, PinholeCamera]) -> None:
        for side, camera in infos.items():
            if side not in self.cameras or camera.to_info() != self.cameras[side].to_info():
                self.cameras[side], self.controller = camera, None
        if self.controller is None and len(self.cameras) == 2:
            try:
                self.controller = Controller(self.robot, (self.cameras["left"], self.cameras["right"]),
                                             self.config.controller)
            except QPServoError as exc:
                self.state = ServiceState(State.FAULT, f"controller: {exc}")
                return
            self.state = ServiceState(State.IDLE)
            self._start_active()

    def _control(self, control: Control, wall_s: float, out: Outputs) -> str | None:
        """Apply one control message; a target's id when it is one."""
        target_id = None
        if control.key == "gripper":
            out.grippers.append(decode_gripper(control.payload))
        elif control.key == "stop":
            decode_trigger(control.payload)
            self.mission.stopped = True
        elif control.key == "resume":
            decode_trigger(control.payload)
            self.mission.stopped = False
            self._start_active()  # retry a target that stalled
        elif control.key == "target":
            target_id = self._submit_target(control.payload, wall_s)
        else:
            raise InvalidInputError(f"unknown control key {control.key!r}: expected one of {list(CONTROL_KEYS)}")
        self.pacer.force()  # every change goes out at once
        return target_id

    def _submit_target(self, payload: bytes, wall_s: float) -> str:
        if len(self.cameras) < 2:
            raise InvalidInputError("target refused: the camera info of both cameras has not arrived yet")
        self._last_id_ns = max(round(wall_s * 1e9), self._last_id_ns + 1)
        sizes = [(self.cameras[s].width, self.cameras[s].height) for s in SIDES]
        request = decode_target(payload, sizes, f"target-{self._last_id_ns}")
        stereo_target(request)  # validate before anything changes
        max_queue = self.config.service.max_queue
        if not self.mission.takes_over(request) and len(self.mission.queue) >= max_queue:
            raise InvalidInputError(f"queue_full: the queue holds at most {max_queue} targets; target "
                                    f"{request.id} refused, the queue is unchanged")
        if self.mission.takes_over(request):
            self._activate(request)  # the controller may still refuse it: then nothing changed
        self.mission.submit(request)
        self.followers.start(request, self.controller.cameras if self.controller else None)
        return request.id

    def _start_active(self) -> bool:
        """Activate the mission's active target, now that its turn came (after an arrival,
        a gripper action, a resume or new camera info). One the controller refuses (its
        pixel undistorts outside the image under these cameras) is dropped, reported on
        `{ns}/errors` and the next one tried. True when a target is active."""
        while self.mission.active is not None:
            try:
                self._activate(self.mission.active)
                return True
            except InvalidInputError as exc:
                dropped = self.mission.abandon()
                self._refusals.append(("target", f"target {dropped.id} dropped when its turn came: {exc}"))
        return False

    def _activate(self, request: TargetRequest) -> None:
        """Make `request` the controller's target (it keeps its previous one if it refuses)."""
        if self.controller is not None:
            previous = self.controller.target
            try:
                self.controller.set_target(stereo_target(request))
            except InvalidInputError:
                self.controller.set_target(previous)
                raise
        self.frame.controller = None  # no error is reported for it before its first frame
        self.frame.target_px = (request.left_px, request.right_px)

    # --------------------------------------------------------------------- frames
    def _answer(self, frame: FramePair, inputs: Inputs, out: Outputs) -> Command:
        """The command for one frame pair; its latency is recorded by `published`."""
        start_s = self.stopwatch()
        left = frame.left
        self.frame.seq, self.frame.stamp_s = left.seq, left.stamp
        self._answered = (frame.arrival_mono_s, None, {})
        previous_s, self._answered_stamp_s = self._answered_stamp_s, left.stamp
        dt_s = None if previous_s is None else left.stamp - previous_s
        if self.controller is None:
            return self.brake()
        detections = self.observer.detect(frame)
        self.frame.fingertips_px = fingertips_report(detections)
        joint_state = self._joint_state
        if joint_state is None or joint_state_stale(joint_state, self._joint_state_mono_s, left.seq, inputs.mono_s,
                                                    self.config.service.stale_timeout_s):
            self.state = ServiceState(State.HALTED, "stale_joint_state")
            return self.controller.brake(dt_s)
        observation, followed = self.observer.observe(frame, detections, joint_state, self.mission,
                                                      self.controller.cameras)
        if followed is not None and self.controller.target is not None:
            left_px, right_px = ((float(p[0]), float(p[1])) for p in followed)
            self.frame.target_px = (left_px, right_px)
            self.controller.retarget(left_px, right_px)
        perceived_s = self.stopwatch()
        command = self._decide(observation, left.stamp, dt_s, inputs.wall_s, out)
        decided_s = self.stopwatch()
        self._answered = (frame.arrival_mono_s, decided_s, {
            "wait": (start_s - frame.arrival_mono_s) * 1e3, "perception": (perceived_s - start_s) * 1e3,
            "control": (decided_s - perceived_s) * 1e3})
        return command

    def _decide(self, observation: Observation, stamp_s: float, dt_s: float | None, wall_s: float,
                out: Outputs) -> Command:
        """Run the controller for the period `dt_s` since the last answered pair (None: the
        first) and turn its status into the service state. Gripper actions are timed on the
        frame's stamp `stamp_s` (the robot's clock), not the service's: the fingers settle in
        robot time, however fast a lockstep sim runs."""
        assert self.controller is not None
        mission, s = self.mission, self.config.service
        if mission.grasp is not None:
            still = fingers_still(observation, self.robot.spec.gripper_joints)
            if mission.update_grasp(stamp_s, still, s.grasp_settle_s, s.grasp_timeout_s):
                self._start_active()
        if mission.stopped or mission.grasp is not None:
            self.state = ServiceState(State.HALTED, "stopped") if mission.stopped else ServiceState(State.GRASPING)
            return self.controller.brake(dt_s)
        if mission.active is None:
            tracking = mission.reached is not None and self.followers.keep_reached
            if self.controller.target is not None and not tracking:
                self.controller.set_target(None)
            command, status = self.controller.step(observation, dt_s)
            if tracking:  # still servoing the reached target's error: report it
                self.frame.controller = status
            self.state = ServiceState(State.CONVERGED if mission.reached is not None else State.IDLE)
            return command
        command, status = self.controller.step(observation, dt_s)
        self.frame.controller = status
        if status.code is StatusCode.CONVERGED:
            self.state = ServiceState(State.CONVERGED)
            out.statuses.append(self.status(wall_s))  # every client sees each arrival
            self.pacer.force()
            action = mission.arrive(stamp_s)
            if action is not None:
                out.grippers.append(action)
                self.state = ServiceState(State.GRASPING)
            elif self._start_active():
                self.state = ServiceState(State.SERVOING)
        elif status.code in HALT_REASONS:
            self.state = ServiceState(State.HALTED, HALT_REASONS[status.code])
        else:
            self.state = ServiceState(State.SERVOING, SERVING_NOTES.get(status.code))
        return command


def zero_command(joint_names: tuple[str, ...]) -> Command:
    n = len(joint_names)
    return Command(joint_names, np.zeros(n), np.zeros(n))


def fingers_still(observation: Observation, gripper_joints: Sequence[str]) -> bool:
    """Every gripper joint the observation names moves slower than `FINGER_STILL_M_S`."""
    index = {n: i for i, n in enumerate(observation.joint_names)}
    return all(abs(observation.qdot[index[j]]) < FINGER_STILL_M_S for j in gripper_joints if j in index)


def stereo_target(request: TargetRequest) -> StereoTarget:
    """The controller's target for a request (the angle in radians); validates it."""
    angle = math.radians(request.angle_deg) if request.angle_deg is not None else None
    return StereoTarget(request.left_px, request.right_px, angle, request.tolerance_px)
