"""`Inbox`: what the node's Zenoh callbacks hand its worker, behind one lock.

Callbacks store the latest samples (the newest few images per camera as zero-copy
views, the newest joint state and camera info) and every control message and rejection
in order, then wake the worker; the worker `take`s it all at once as `Inputs`, with the
frame pair `pick_pair` chooses, but at most `CONTROLS_PER_TAKE` control messages: a flood
of them is worked off over several ticks, each still publishing its command and status.
Beyond `CONTROLS_KEPT` unread control messages a new one is refused (`INBOX_FULL`), never
an older one (a stop behind a flood of targets) dropped.
"""

from __future__ import annotations

import threading
from collections import deque

from qpservo.camera import SIDES, PinholeCamera
from qpservo.messages import Image, JointState
from qpservo.service.events import Control, FramePair, Inputs
from qpservo.service.pairing import pick_pair

IMAGES_KEPT = 4
CONTROLS_KEPT = 4096
CONTROLS_PER_TAKE = 64
INBOX_FULL = f"queue_full: the service has {CONTROLS_KEPT} unread control messages; this one was dropped"


class Inbox:
    """Thread-safe hand-over from the callbacks to the worker. Keys are relative to the
    namespace (`camera/left/image`, `target`, ...)."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.wake = threading.Event()
        self._images: dict[str, dict[int, Image]] = {s: {} for s in SIDES}
        self._arrivals: dict[str, dict[int, float]] = {s: {} for s in SIDES}
        self._joint_state: tuple[JointState, float] | None = None
        self._joint_state_seq: int | None = None
        """The seq of the newest joint state taken (the one the worker holds)."""
        self._infos: dict[str, PinholeCamera] = {}
        self._controls: deque[Control] = deque()
        self._rejections: deque[tuple[str, str]] = deque(maxlen=CONTROLS_KEPT)

    def put_image(self, side: str, image: Image, arrival_mono_s: float) -> None:
        with self.lock:
            images, arrivals = self._images[side], self._arrivals[side]
            images[image.seq], arrivals[image.seq] = image, arrival_mono_s
            while len(images) > IMAGES_KEPT:
                oldest = min(images)
                del images[oldest], arrivals[oldest]
        self.wake.set()

    def put_joint_state(self, state: JointState, arrival_mono_s: float) -> None:
        with self.lock:
            self._joint_state = (state, arrival_mono_s)
        self.wake.set()

    def put_info(self, side: str, camera: PinholeCamera) -> None:
        with self.lock:
            self._infos[side] = camera
        self.wake.set()

    def put_control(self, control: Control) -> bool:
        """Keep `control` for the worker; False (and a rejection) when `CONTROLS_KEPT` wait."""
        with self.lock:
            kept = len(self._controls) < CONTROLS_KEPT
            if kept:
                self._controls.append(control)
            else:
                self._rejections.append((control.key, INBOX_FULL))
        self.wake.set()
        return kept

    def reject(self, key: str, reason: str) -> None:
        with self.lock:
            self._rejections.append((key, reason))
        self.wake.set()

    def take(self, mono_s: float, wall_s: float, stale_timeout_s: float) -> tuple[Inputs, list[tuple[str, str]]]:
        """Everything that arrived (as the core's `Inputs`, with the newest ready pair, whose
        older frames are dropped; the oldest `CONTROLS_PER_TAKE` control messages) and the
        rejections, in order."""
        with self.lock:
            infos, self._infos = self._infos, {}
            joint_state, self._joint_state = self._joint_state, None
            if joint_state is not None:
                self._joint_state_seq = joint_state[0].seq
            controls = tuple(self._controls.popleft() for _ in range(min(len(self._controls), CONTROLS_PER_TAKE)))
            if self._controls:
                self.wake.set()  # the rest on the next tick
            rejections = list(self._rejections)
            self._rejections.clear()
            pairing = pick_pair(self._arrivals["left"], self._arrivals["right"], self._joint_state_seq, mono_s,
                                stale_timeout_s)
            frame = None
            if pairing.seq is not None:
                frame = FramePair(self._images["left"][pairing.seq], self._images["right"][pairing.seq],
                                  pairing.arrival_mono_s)
                for side, dropped in zip(SIDES, (pairing.drop_left, pairing.drop_right), strict=True):
                    for seq in dropped:
                        del self._images[side][seq], self._arrivals[side][seq]
        state, state_mono_s = joint_state if joint_state is not None else (None, float("nan"))
        return Inputs(mono_s, wall_s, infos, state, state_mono_s, controls, frame), rejections
