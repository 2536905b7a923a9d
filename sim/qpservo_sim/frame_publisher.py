"""One simulated robot's frame on Zenoh: its joint state, its stereo images, its ground truth.

Frame `seq` of a `World`, every message stamped with the sim time `sim_time_s`:

    {ns}/joint_state            `encode_joint_state` (through the joint-state noise, if any)
    {ns}/camera/{side}/image    the raw pixels (`qpservo.camera_publishing.StereoImagePublisher`)
    {ns}/sim/truth              `encode_truth` (evaluation only; `truth=False` leaves it out)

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
from qpservo.messages import encode_joint_state, encode_truth
from qpservo.transport import JSON
from qpservo_sim.noise import JointStateNoise
from qpservo_sim.recorder import StereoRecorder
from qpservo_sim.world import World


class FramePublisher:
    """Publishes `world`'s frames under namespace `ns` on `session` (the caller closes it).

    Args:
        joint_noise: noise added to the published joint state (None: the true state).
        truth: also publish `sim/truth`.
        recorder: also write each published frame to files (`qpservo sim --record`).
    """

    def __init__(self, session: zenoh.Session, ns: str, world: World,
                 joint_noise: JointStateNoise | None = None, truth: bool = True,
                 recorder: StereoRecorder | None = None) -> None:
        self.world = world
        self._recorder = recorder
        self._joint_noise = joint_noise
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

    def publish(self, seq: int, on_images: Callable[[int], None] | None = None) -> None:
        """Render and publish frame `seq` at the world's current state.

        `on_images(seq)` runs just before the images are handed to Zenoh (where a latency
        benchmark starts its clock)."""
        sim_time_s = self.world.time_s
        images = self.world.stereo.images(out=self._images)
        state = self.world.joint_state()
        if self._joint_noise is not None:
            state = self._joint_noise.apply(state)
        self._state_pub.put(encode_joint_state(sim_time_s, seq, state["name"], state["position"], state["velocity"]))
        if on_images is not None:
            on_images(seq)
        self._image_pub.put(seq, sim_time_s, images, self._payloads)
        if self._truth_pub is None and self._recorder is None:
            return
        truth = self.world.truth()
        if self._truth_pub is not None:
            self._truth_pub.put(encode_truth(seq, truth))
        if self._recorder is not None:
            self._recorder.write(seq, sim_time_s, images, truth)

    def close(self) -> None:
        """Undeclare the publishers."""
        self._image_pub.close()
        entities: list[Any] = [self._state_pub]
        if self._truth_pub is not None:
            entities.append(self._truth_pub)
        for entity in entities:
            entity.undeclare()
