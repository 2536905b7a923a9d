"""What the service is doing: the active target, the queue, and the state clients see.

Pure state (no I/O, no clock of its own: the service passes times in). States
(INTERFACE.md section 3): `idle` (no target), `servoing`, `converged` (holding at the
last target), `grasping` (a gripper action after arrival), `halted` (with a reason:
`stopped`, `stale_images`, `stale_joint_state`, `feature_lost`, `unreachable`,
`qp_failed`, ...), `fault` (the service cannot run: no camera info, bad model).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from enum import Enum

from qpservo.messages import TargetRequest


class State(Enum):
    IDLE = "idle"
    SERVOING = "servoing"
    CONVERGED = "converged"
    GRASPING = "grasping"
    HALTED = "halted"
    FAULT = "fault"


@dataclass(frozen=True)
class ServiceState:
    """The one state the service is in, and why (the reason of a halt or a fault; while
    servoing, what is not servoed: `angle_dropped`)."""

    state: State
    reason: str | None = None


@dataclass
class Grasp:
    """A gripper action in progress after arrival: done when the fingers have been still
    for `settle_s`, or after `timeout_s`."""

    action: str
    started_s: float
    still_since_s: float | None = None


@dataclass
class Mission:
    """The active target, the queue behind it, and the gripper action in progress."""

    active: TargetRequest | None = None
    queue: deque[TargetRequest] = field(default_factory=deque)
    grasp: Grasp | None = None
    stopped: bool = False
    reached: TargetRequest | None = None

    def takes_over(self, target: TargetRequest) -> bool:
        """Whether `submit(target)` would make it the active target (replace, or queue while idle)."""
        return target.mode == "replace" or (self.active is None and self.grasp is None)

    def submit(self, target: TargetRequest) -> bool:
        """Add a target; True when the active target changed (`takes_over`)."""
        if not self.takes_over(target):
            self.queue.append(target)
            return False
        if target.mode == "replace":
            self.queue.clear()
        self.active, self.grasp, self.reached = target, None, None
        return True

    def arrive(self, now_s: float) -> str | None:
        """The active target was reached: start its `on_arrival` action (returned) or move on."""
        assert self.active is not None
        self.reached, action = self.active, self.active.on_arrival
        self.active = None
        if action is not None:
            self.grasp = Grasp(action, now_s)
            return action
        self._next()
        return None

    def update_grasp(self, now_s: float, fingers_still: bool, settle_s: float, timeout_s: float) -> bool:
        """Advance a gripper action; True when it just finished (and the next target started).
        Times are the robot's (frame stamps): if they jump back (the sim was reset), the
        action's timing starts over."""
        if self.grasp is None:
            return False
        if now_s < self.grasp.started_s:
            self.grasp.started_s, self.grasp.still_since_s = now_s, None
        if not fingers_still:
            self.grasp.still_since_s = None
        elif self.grasp.still_since_s is None:
            self.grasp.still_since_s = now_s
        settled = self.grasp.still_since_s is not None and now_s - self.grasp.still_since_s >= settle_s
        if settled or now_s - self.grasp.started_s >= timeout_s:
            self.grasp = None
            self._next()
            return True
        return False

    def abandon(self) -> TargetRequest:
        """Drop the active target (the controller refused it) and start the next one."""
        assert self.active is not None
        dropped, self.active = self.active, None
        self._next()
        return dropped

    def _next(self) -> None:
        self.active = self.queue.popleft() if self.queue else None

    @property
    def target_id(self) -> str | None:
        if self.active is not None:
            return self.active.id
        return self.reached.id if self.reached is not None else None
