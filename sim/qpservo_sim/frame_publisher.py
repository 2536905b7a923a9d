"""One simulated robot's frame on Zenoh: its joint state, its stereo images, its ground truth.

Frame `seq` of a `World`, every message stamped with the sim time `sim_time_s`:

    {ns}/joint_state            `encode_joint_state` (through the joint-state sensor, if any)
    {ns}/camera/{side}/image    the raw pixels (`qpservo.camera_publishing.StereoImagePublisher`)
    {ns}/sim/truth              `encode_truth` (evaluation only; `truth=False` leaves it out)

A perturbed transport (`[transport]` of `--perturb`) never publishes a fraction
`frame_drop` of the pairs (one seeded draw per frame) and holds the images back for
`image_delay` on the caller's clock (`now`: monotonic seconds in real time, the frame
counter in lockstep) in a `DelayLine`; `flush(now)` puts those whose time has come.

The joint state goes first: a service that pairs the images with their frame's joint state
then has it when the pair completes. Publishers block rather than drop. The cameras
render straight into two reusable bytearrays that are put as they are, so no
`ndarray.tobytes()` copy of each image sits on the image-to-command path (0.9 MB and
~0.2 ms per 640x480 rgb8 image here).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import zenoh

from qpservo.camera_publishing import StereoImagePublisher
from qpservo.messages import encode_joint_state, encode_truth, image_attachment
from qpservo.transport import JSON
from qpservo_sim.delay_line import DelayLine
from qpservo_sim.noise import JointStateSensor
from qpservo_sim.recorder import StereoRecorder
from qpservo_sim.world import World


class FramePublisher:
    """Publishes `world`'s frames under namespace `ns` on `session` (the caller closes it).

    Args:
        sensor: turns the true joint state into the published one (None: the true state).
        truth: also publish `sim/truth`.
        frame_drop: fraction of the frame pairs never published (seeded by `seed`).
        image_delay: how long images are held back, on the clock of `publish`'s `now`.
        recorder: also write each rendered frame (dropped ones excepted) to files
            (`qpservo sim --record`).
    """

    def __init__(self, session: zenoh.Session, ns: str, world: World,
                 sensor: JointStateSensor | None = None, truth: bool = True, frame_drop: float = 0.0,
                 image_delay: float = 0.0, seed: int = 0, recorder: StereoRecorder | None = None) -> None:
        self.world = world
        self._recorder = recorder
        self._sensor = sensor
        block = zenoh.CongestionControl.BLOCK
        self._image_pub = StereoImagePublisher(session, ns)
        self._state_pub = session.declare_publisher(f"{ns}/joint_state", encoding=JSON, congestion_control=block)
        self._truth_pub = (session.declare_publisher(f"{ns}/sim/truth", encoding=JSON, congestion_control=block)
                           if truth else None)
        shape = world.stereo.image_shape
        self._payloads = (bytearray(math.prod(shape)), bytearray(math.prod(shape)))
        self._images = (np.frombuffer(self._payloads[0], np.uint8).reshape(shape),
                        np.frombuffer(self._payloads[1], np.uint8).reshape(shape))
        """Writable views of `_payloads`: the cameras render into them."""
        self._frame_drop = frame_drop
        self._drop_rng = np.random.default_rng([seed, 0xD409])
        self.delayed: DelayLine[tuple[int, list[tuple[bytes | bytearray, bytes]]]] | None = (
            DelayLine(image_delay) if image_delay > 0.0 else None)

    def publish(self, seq: int, on_images: Callable[[int], None] | None = None, now: float = 0.0) -> list[int]:
        """Render and publish frame `seq` at the world's current state; returns the seqs
        whose images went out (this frame's, none if dropped or delayed, and any delayed
        frame due at `now`).

        `on_images(seq)` runs just before a frame's images are handed to Zenoh (where a
        latency benchmark starts its clock)."""
        sim_time_s = self.world.time_s
        dropped = self._drop_rng.random() < self._frame_drop
        images = None if dropped else self.world.stereo.images(out=self._images)
        state = self.world.joint_state()
        if self._sensor is not None:
            state = self._sensor.apply(state)
        self._state_pub.put(encode_joint_state(state["stamp"], seq, state["name"], state["position"],
                                               state["velocity"]))
        sent = []
        if images is not None:
            attachments = [image_attachment(seq, sim_time_s, image) for image in images]
            if self.delayed is None:
                self._put_images(seq, list(zip(self._payloads, attachments, strict=True)), on_images)
                sent.append(seq)
            else:
                self.delayed.put(now, (seq, [(bytes(p), a) for p, a in zip(self._payloads, attachments,
                                                                            strict=True)]))
        sent += self.flush(now, on_images)
        if self._truth_pub is not None or (self._recorder is not None and images is not None):
            truth = self.world.truth()
            if self._truth_pub is not None:
                self._truth_pub.put(encode_truth(seq, truth))
            if self._recorder is not None and images is not None:
                self._recorder.write(seq, sim_time_s, images, truth)
        return sent

    def flush(self, now: float, on_images: Callable[[int], None] | None = None) -> list[int]:
        """Put the delayed images due at `now`; returns their seqs."""
        if self.delayed is None:
            return []
        due = self.delayed.take_due(now)
        for seq, entries in due:
            self._put_images(seq, entries, on_images)
        return [seq for seq, _ in due]

    def _put_images(self, seq: int, entries: list[tuple[bytes | bytearray, bytes]],
                    on_images: Callable[[int], None] | None) -> None:
        if on_images is not None:
            on_images(seq)
        self._image_pub.put_prepared([p for p, _ in entries], [a for _, a in entries])

    def close(self) -> None:
        """Undeclare the publishers."""
        self._image_pub.close()
        entities: list[Any] = [self._state_pub]
        if self._truth_pub is not None:
            entities.append(self._truth_pub)
        for entity in entities:
            entity.undeclare()
