"""The servo service on Zenoh (`qpservo serve`): declare, keep the latest, tick, publish.

Zenoh's callbacks only decode and validate what is cheap to validate (JSON, sizes,
joint names; images stay zero-copy views of the payload) and store it in the `Inbox`
(every rejected message gets its own `{ns}/errors` entry); one worker thread takes it
all, calls `ServoCore.tick`, and publishes what the core says: the joint command of
the newest frame pair, gripper commands, rejections and the status.

Keys (INTERFACE.md section 2) under `{ns}`: subscribed `camera/{left,right}/image`,
`camera/{left,right}/info` (also asked for at start), `joint_state`, `target`,
`gripper`, `stop`, `resume`; published `command/joint_velocity` and/or
`command/joint_acceleration` (`[service] command_output`), `command/gripper`,
`status`, `errors`; queryables `config` (the active configuration), `target` (a target sent
as a `get`, answered `{"accepted": true, "id", "queue": [ids]}` or `{"accepted": false,
"reason"}` once the worker has taken it: INTERFACE v2) and `queue`:

    {ns}/queue -> {"active": TARGET | null, "queue": [TARGET, ...]}

the service's own view of its targets: `active` is the target the status's
`target_id` names (being servoed, or the last one reached while holding or grasping),
`queue` those waiting behind it, in order; each TARGET is the `{ns}/target` JSON
(`messages.encode_target`, with the id the service gave it). It is answered from a
snapshot the worker refreshes whenever the targets change.
"""

from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Callable, Mapping
from typing import Any

import zenoh

from qpservo.camera import SIDES, PinholeCamera
from qpservo.config import Config
from qpservo.errors import InvalidInputError
from qpservo.messages import (
    QueueReply,
    TargetReply,
    decode_camera_info,
    decode_image,
    decode_joint_state,
    encode,
    encode_error,
    encode_gripper,
    encode_joint_command,
)
from qpservo.perception.gripper import detector_params
from qpservo.robot import RobotModel, RobotSpec
from qpservo.service.core import ServoCore
from qpservo.service.events import CONTROL_KEYS, Control, JointCommand, Outputs
from qpservo.service.inbox import INBOX_FULL, Inbox
from qpservo.transport import JSON, namespace

Callback = Callable[[zenoh.Sample], None]


class ServoNode:
    """One robot's servo service on an open Zenoh session (see the module docstring)."""

    def __init__(self, session: zenoh.Session, spec: RobotSpec, config: Config, name: str,
                 camera_infos: Mapping[str, PinholeCamera] | None = None) -> None:
        """`camera_infos`: the cameras to use (`qpservo serve --camera-info`) instead of the
        published `camera/*/info`, which is then neither subscribed to nor asked for."""
        self.session, self.spec, self.config = session, spec, config
        self.ns = ns = namespace(name)
        robot = RobotModel(spec)
        self._known_joints = robot.scalar_joints
        self.core = ServoCore(robot, config, detector_params(spec.extra.get("perception")), time.monotonic)
        self.inbox = Inbox()
        self._replies_lock = threading.Lock()
        self._queue_reply = QueueReply(None, ()).encode()
        self._pending: dict[int, zenoh.Query] = {}
        """Targets sent as queries, by ticket, until the worker answers them."""
        self._tickets = itertools.count()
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
        subscriptions: dict[str, Callback] = {
            **{f"camera/{side}/image": self._on_image(side) for side in SIDES},
            **({} if camera_infos else {f"camera/{side}/info": self._on_info(side) for side in SIDES}),
            "joint_state": self._on_joint_state,
            **{key: self._on_control(key) for key in CONTROL_KEYS},
        }
        self._subscribers = [session.declare_subscriber(f"{ns}/{key}", cb) for key, cb in subscriptions.items()]
        self._queryables = [session.declare_queryable(f"{ns}/config", self._answer_config),
                            session.declare_queryable(f"{ns}/queue", self._answer_queue),
                            session.declare_queryable(f"{ns}/target", self._on_target_query)]
        if camera_infos:
            for side in SIDES:
                self.inbox.put_info(side, camera_infos[side])
        else:
            self._request_camera_info()

    # ----------------------------------------------------------------- callbacks
    def _on_image(self, side: str) -> Callback:
        def callback(sample: zenoh.Sample) -> None:
            arrival_mono_s = time.monotonic()
            attachment = sample.attachment.to_bytes() if sample.attachment is not None else None
            try:
                image = decode_image(sample.payload.to_bytes(), attachment)
            except InvalidInputError as exc:
                self.inbox.reject(f"camera/{side}/image", str(exc))
                return
            self.inbox.put_image(side, image, arrival_mono_s)

        return callback

    def _on_info(self, side: str) -> Callback:
        return lambda sample: self._store_info(side, sample.payload.to_bytes())

    def _store_info(self, side: str, payload: bytes) -> None:
        try:
            self.inbox.put_info(side, decode_camera_info(payload))
        except InvalidInputError as exc:
            self.inbox.reject(f"camera/{side}/info", str(exc))

    def _on_joint_state(self, sample: zenoh.Sample) -> None:
        arrival_mono_s = time.monotonic()
        try:
            state = decode_joint_state(sample.payload.to_bytes(), self.spec.controlled_joints, self._known_joints)
        except InvalidInputError as exc:
            self.inbox.reject("joint_state", str(exc))
            return
        self.inbox.put_joint_state(state, arrival_mono_s)

    def _on_control(self, key: str) -> Callback:
        def callback(sample: zenoh.Sample) -> None:
            self.inbox.put_control(Control(key, sample.payload.to_bytes()))  # when full, the inbox rejects it

        return callback

    def _on_target_query(self, query: zenoh.Query) -> None:
        """A target sent as a `get`: queued like a put, answered by the worker once the core
        accepted or refused it (the query is kept until then, and finalised with `drop`)."""
        ticket = next(self._tickets)
        with self._replies_lock:
            self._pending[ticket] = query
        payload = query.payload.to_bytes() if query.payload is not None else b""
        if not self.inbox.put_control(Control("target", payload, ticket)):
            with self._replies_lock:
                self._pending.pop(ticket, None)
            query.reply(f"{self.ns}/target", TargetReply(False, reason=INBOX_FULL).encode(), encoding=JSON)
            query.drop()

    def _answer_config(self, query: zenoh.Query) -> None:
        query.reply(f"{self.ns}/config", encode({"robot": self.spec.name, **self.config.to_dict()}), encoding=JSON)

    def _answer_queue(self, query: zenoh.Query) -> None:
        with self._replies_lock:
            reply = self._queue_reply
        query.reply(f"{self.ns}/queue", reply, encoding=JSON)

    def _request_camera_info(self) -> None:
        for side in SIDES:
            for reply in self.session.get(f"{self.ns}/camera/{side}/info", timeout=1.0):
                if reply.ok is not None:
                    self._store_info(side, reply.ok.payload.to_bytes())

    # -------------------------------------------------------------------- worker
    def run(self, stop: threading.Event) -> None:
        """Serve until `stop` is set; then brake to a stop and publish it."""
        stale_timeout_s = self.config.service.stale_timeout_s
        while not stop.is_set():
            self.inbox.wake.wait(timeout=0.01)
            self.inbox.wake.clear()
            inputs, rejections = self.inbox.take(time.monotonic(), time.time(), stale_timeout_s)
            for key, reason in rejections:
                self._publish_error(key, reason)
            self._publish(self.core.tick(inputs))
            status = self.core.published(time.monotonic(), time.time())
            if status is not None:
                self._status_pub.put(status.encode())
        self._publish_command(JointCommand(self.core.brake(), None))

    def _publish(self, out: Outputs) -> None:
        for key, reason in out.rejections:
            self._publish_error(key, reason)
        for action in out.grippers:
            self._gripper_pub.put(encode_gripper(time.monotonic(), action))
        for status in out.statuses:
            self._status_pub.put(status.encode())
        if out.command is not None:
            self._publish_command(out.command)
        for ticket, answer in out.replies:
            with self._replies_lock:
                query = self._pending.pop(ticket, None)
            if query is not None:
                query.reply(f"{self.ns}/target", answer.encode(), encoding=JSON)
                query.drop()
        if out.targets is not None:
            listing = QueueReply(out.targets.active, tuple(out.targets.queue)).encode()
            with self._replies_lock:
                self._queue_reply = listing

    def _publish_command(self, joint_command: JointCommand) -> None:
        """Put the command on every configured key, stamped now [s, monotonic]."""
        command, mono_s = joint_command.command, time.monotonic()
        values = {"velocity": command.velocity_rad_s, "acceleration": command.acceleration_rad_s2}
        for field_name, publisher in self._command_pubs.items():
            publisher.put(encode_joint_command(mono_s, joint_command.frame_seq, command.joint_names,
                                               values[field_name], field_name))

    def _publish_error(self, key: str, reason: str) -> None:
        self._error_pub.put(encode_error(time.time(), f"{self.ns}/{key}", reason))

    def close(self) -> None:
        """Undeclare every subscriber, queryable and publisher (before the session closes);
        targets sent as queries and not yet answered are finalised unanswered."""
        with self._replies_lock:
            pending, self._pending = list(self._pending.values()), {}
        for query in pending:
            query.drop()
        entities: list[Any] = [*self._subscribers, *self._queryables, *self._command_pubs.values(),
                               self._gripper_pub, self._status_pub, self._error_pub]
        for entity in entities:
            entity.undeclare()
