"""What goes into one `ServoCore.tick` and what comes out, as plain data.

Clocks, each named for what it is: `mono_s` is the service's monotonic clock [s] (input
arrivals, staleness, latency, command stamps); `wall_s` is wall time [s since the epoch]
(the status `stamp`); the frames' `stamp` is the robot's clock (sim time in the sim),
which times gripper actions. Keys are relative to the namespace (`target`, `camera`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from qpservo.camera import PinholeCamera
from qpservo.control.controller import Command
from qpservo.messages import Image, JointState, ServiceStatus, TargetReply, TargetRequest

CONTROL_KEYS = ("target", "gripper", "stop", "resume")


@dataclass(frozen=True)
class FramePair:
    """A synchronised stereo pair (equal `seq`) and when its later half arrived [s, monotonic]."""

    left: Image
    right: Image
    arrival_mono_s: float


@dataclass(frozen=True)
class Control:
    """A control message as it arrived: `key` one of `CONTROL_KEYS`, the raw payload, and
    for a target sent as a query the node's `ticket` for the reply."""

    key: str
    payload: bytes
    ticket: int | None = None


@dataclass(frozen=True)
class Inputs:
    """Everything that arrived since the last tick, and the clocks now.

    Attributes:
        mono_s, wall_s: now on the monotonic and the wall clock [s].
        infos: new camera info per side (`left`, `right`).
        joint_state: the newest joint state, if one arrived, and its arrival [s, monotonic].
        controls: control messages in arrival order.
        frame: the stereo pair to answer, if one is ready.
    """

    mono_s: float
    wall_s: float
    infos: Mapping[str, PinholeCamera] = field(default_factory=dict)
    joint_state: JointState | None = None
    joint_state_mono_s: float = float("nan")
    controls: Sequence[Control] = ()
    frame: FramePair | None = None


@dataclass(frozen=True)
class JointCommand:
    """A joint command to publish; `frame_seq` is the pair it answers (None: none, e.g. stale)."""

    command: Command
    frame_seq: int | None


@dataclass(frozen=True)
class Targets:
    """The service's targets: the one `target_id` names (active, or the last reached) and the queue."""

    active: TargetRequest | None
    queue: tuple[TargetRequest, ...]


@dataclass
class Outputs:
    """What one tick asks the node to publish, in this order.

    Attributes:
        rejections: (key, reason) per rejected input, for `{ns}/errors`.
        grippers: gripper actions (`open`, `close`) for `{ns}/command/gripper`.
        statuses: statuses that must go out before the command (each arrival).
        command: at most one joint command (one per frame pair).
        targets: the targets, when they changed this tick (`{ns}/queue`).
        replies: per target sent as a query, its ticket and the answer.
    """

    rejections: list[tuple[str, str]] = field(default_factory=list)
    grippers: list[str] = field(default_factory=list)
    statuses: list[ServiceStatus] = field(default_factory=list)
    command: JointCommand | None = None
    targets: Targets | None = None
    replies: list[tuple[int, TargetReply]] = field(default_factory=list)
