"""Test harness for the sim over real Zenoh: a SimNode on its own thread and session,
and a client that collects what it publishes, frame by frame."""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import zenoh

from qpservo.camera import SIDES, PinholeCamera
from qpservo.transport import make_config
from qpservo_sim.node import NodeConfig, SimNode
from qpservo_sim.perturbation import Perturbation
from qpservo_sim.world import World

NAME = "simtest"
NS = f"qpservo/{NAME}"


@contextmanager
def running_sim(endpoint: str, scene: str = "ball-1", perturbation: Perturbation | None = None,
                **config: Any) -> Iterator[SimNode]:
    """A SimNode on `endpoint`, namespace `qpservo/simtest`, until the block exits (in a world
    perturbed by `perturbation`, seeded by the config's `seed`)."""
    session = zenoh.open(make_config("client", connect=[endpoint]))
    world = World(scene, seed=config.get("seed", 0), perturbation=perturbation)
    node = SimNode(session, world, NodeConfig(name=NAME, **config))
    stop = threading.Event()

    def loop() -> None:
        try:
            node.run(stop)
        finally:
            world.close()  # the GL context belongs to this thread

    thread = threading.Thread(target=loop, daemon=True)
    thread.start()
    try:
        yield node
    finally:
        stop.set()
        thread.join(timeout=10)
        node.close()
        session.close()


@dataclass
class Frame:
    """Everything published for one `seq`."""

    images: dict[str, np.ndarray] = field(default_factory=dict)
    attachments: dict[str, dict[str, Any]] = field(default_factory=dict)
    joint_state: dict[str, Any] | None = None
    truth: dict[str, Any] | None = None

    @property
    def complete(self) -> bool:
        return len(self.images) == 2 and self.joint_state is not None and self.truth is not None


class SimClient:
    """Subscribes to a sim's images, joint_state, truth and errors; sends commands."""

    def __init__(self, session: zenoh.Session) -> None:
        self.session = session
        self.frames: dict[int, Frame] = {}
        self.errors: list[dict[str, Any]] = []
        self._cond = threading.Condition()
        self._subs = [
            *(session.declare_subscriber(f"{NS}/camera/{s}/image", self._on_image(s))
              for s in SIDES),
            session.declare_subscriber(f"{NS}/joint_state", self._on_json("joint_state")),
            session.declare_subscriber(f"{NS}/sim/truth", self._on_json("truth")),
            session.declare_subscriber(f"{NS}/errors", self._on_error),
        ]

    def _frame(self, seq: int) -> Frame:
        return self.frames.setdefault(seq, Frame())

    def _on_image(self, side: str) -> Any:
        def callback(sample: zenoh.Sample) -> None:
            assert sample.attachment is not None
            att = json.loads(sample.attachment.to_bytes())
            image = np.frombuffer(sample.payload.to_bytes(), np.uint8)
            with self._cond:
                frame = self._frame(att["seq"])
                channels = 1 if att["encoding"] == "mono8" else 3
                frame.images[side] = image.reshape(att["height"], att["width"], channels)
                frame.attachments[side] = att
                self._cond.notify_all()
        return callback

    def _on_json(self, kind: str) -> Any:
        def callback(sample: zenoh.Sample) -> None:
            message = json.loads(sample.payload.to_bytes())
            with self._cond:
                setattr(self._frame(message["seq"]), kind, message)
                self._cond.notify_all()
        return callback

    def _on_error(self, sample: zenoh.Sample) -> None:
        with self._cond:
            self.errors.append(json.loads(sample.payload.to_bytes()))
            self._cond.notify_all()

    def wait_frame(self, seq: int | None = None, timeout_s: float = 10.0) -> tuple[int, Frame]:
        """The complete frame `seq` (or the first complete one after now)."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            after = max(self.frames, default=-1)
            while True:
                ready = [k for k, f in self.frames.items() if f.complete
                         and (k == seq if seq is not None else k > after)]
                if ready:
                    return min(ready), self.frames[min(ready)]
                left = deadline - time.monotonic()
                assert left > 0, f"no complete frame {seq} within {timeout_s} s"
                self._cond.wait(left)

    def wait_errors(self, count: int, timeout_s: float = 5.0) -> list[dict[str, Any]]:
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while len(self.errors) < count and time.monotonic() < deadline:
                self._cond.wait(deadline - time.monotonic())
            return list(self.errors)

    def camera(self, side: str) -> PinholeCamera:
        """The published camera model, by query (retried while the queryable is still
        unknown to the router)."""
        deadline = time.monotonic() + 10.0
        while True:
            replies = [r.ok for r in self.session.get(f"{NS}/camera/{side}/info", timeout=2.0)
                       if r.ok is not None]
            if replies:
                return PinholeCamera.from_info(json.loads(replies[0].payload.to_bytes()))
            assert time.monotonic() < deadline, f"no camera info for {side}"
            time.sleep(0.05)

    def send_velocity(self, names: list[str], qdot: list[float], frame_seq: int) -> None:
        self.put("command/joint_velocity",
                 {"stamp": 0.0, "frame_seq": frame_seq, "name": names, "velocity": qdot})

    def put(self, key: str, message: dict[str, Any] | bytes) -> None:
        payload = message if isinstance(message, bytes) else json.dumps(message).encode()
        self.session.put(f"{NS}/{key}", payload, congestion_control=zenoh.CongestionControl.BLOCK)

    def reset(self) -> dict[str, Any]:
        replies = [r.ok for r in self.session.get(f"{NS}/sim/reset", timeout=10.0)
                   if r.ok is not None]
        assert replies, "sim/reset did not answer"
        return dict(json.loads(replies[0].payload.to_bytes()))

    def close(self) -> None:
        for sub in self._subs:
            sub.undeclare()
