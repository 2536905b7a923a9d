"""`image_to_command_ms`: from publishing a stereo pair to receiving its joint command,
through a real router and a real `qpservo serve` process per robot.

The benchmark plays the sim itself (real MuJoCo renders of `ball-1`, commands applied
to the physics) so it can stamp the moment each pair leaves and match the command by
`frame_seq`. It publishes with the sim's own `FramePublisher` (the frame's joint state,
then the two images, put from the buffers they were rendered into); the stamp is taken
just before the first image put, the end when the command arrives. Targets
alternate between two points above the ball so every frame is a real perception + QP
solve. Reported side by side: the end-to-end figure, the service's own
arrival-to-publish latency (`latency_ms` in its status), where that went (`stages_ms`:
wait for the worker, perception, control, publish) and, frame by frame, the rest
(`transport_ms` = end-to-end - service latency: the image puts and both Zenoh legs).

Growth: `resolution` renders the scene's cameras at another size (same field of view,
the scene file untouched); `robots` > 1 runs that many services and simulated robots
on the one router, each robot in its own thread at `rate_hz`. The robots render, then
publish in phase (every camera pair leaves at the same moment: the worst case for the
shared cores) or, with `stagger`, 1 / (rate_hz robots) apart; no robot renders while
another's frame is on its way (rendering is the bench's, not the service's, cost).

`bench_tls_cost` runs the same twice in one run, plain and over mutual TLS with the
router's access control (every session as its role: the robot as `sim`, the targets as
`operator`), and reports the difference.
"""

from __future__ import annotations

import dataclasses
import json
import threading
import time
from typing import Any

import numpy as np
import zenoh

from qpservo.messages import ServiceStatus, encode_camera_info
from qpservo.security.credentials import SecureDir
from qpservo.transport import open_client
from qpservo_clients.bench.stats import summarize
from qpservo_clients.client import ServoClient
from qpservo_clients.launch import Stack
from qpservo_clients.scenarios import Step
from qpservo_clients.scripted import click_pixels
from qpservo_clients.secure_run import secure_environment, secure_variable
from qpservo_sim.frame_publisher import FramePublisher
from qpservo_sim.scene import Scene, load_scene
from qpservo_sim.world import World

SCENE = "ball-1"
GOAL_MS = {"p50": 5.0, "p99": 15.0}


def bench_scene(resolution: tuple[int, int] | None = None) -> Scene:
    """`ball-1`, its cameras rendered at `resolution` (width, height) [px] if given."""
    scene = load_scene(SCENE)
    if resolution is None:
        return scene
    width, height = resolution
    cameras = tuple(dataclasses.replace(c, width=width, height=height) for c in scene.cameras)
    return dataclasses.replace(scene, cameras=cameras)


class _FrameClock:
    """Lines the robots' frames up: all render, then each publishes `offset_s` after the last
    one finished rendering (so no robot renders while another's frame is on its way)."""

    def __init__(self, robots: int, offset_s: float) -> None:
        self._barrier = threading.Barrier(robots)
        self._offset_s = offset_s

    def wait_turn(self) -> None:
        turn = self._barrier.wait()
        time.sleep(turn * self._offset_s)

    def release(self) -> None:
        """Let the others go on without this robot (it finished or failed)."""
        self._barrier.abort()


class _Robot:
    """One simulated robot and what the benchmark measured on it (the thread that calls
    `run` owns its World)."""

    def __init__(self, scene: Scene, name: str, stack: Stack) -> None:
        self.world = World(scene)
        self.ns = f"qpservo/{name}"
        self.client = ServoClient(name=name, connect=[stack.endpoint], identity=stack.identity("operator"))
        self.session = open_client([stack.endpoint], identity=stack.identity("sim"))
        """The robot's own session (the sim's role under `--secure`); the client's is the user's."""
        self.sent_s: dict[int, float] = {}
        self.latency_s: dict[int, float] = {}
        self.service_ms: dict[int, float] = {}
        self.stages_ms: dict[str, list[float]] = {}
        self._got_command = threading.Event()
        self._command: dict[str, Any] = {}
        self._seq = 0
        self._measuring = False
        session, ns = self.session, self.ns
        infos = [encode_camera_info(c) for c in self.world.camera_models()]
        self._entities: list[Any] = [
            session.declare_queryable(f"{ns}/camera/{side}/info", _replier(f"{ns}/camera/{side}/info", info))
            for side, info in zip(("left", "right"), infos, strict=True)
        ]
        self._entities.append(session.declare_subscriber(f"{ns}/command/joint_velocity", self._on_command))
        self._publisher = FramePublisher(session, ns, self.world, truth=False)
        self._clock: _FrameClock | None = None
        self.client.subscribe(self._on_status)

    def _on_command(self, sample: zenoh.Sample) -> None:
        now = time.perf_counter()
        message = json.loads(sample.payload.to_bytes())
        seq = message.get("frame_seq")
        if seq in self.sent_s:
            self.latency_s[seq] = now - self.sent_s.pop(seq)
            self._command.update(message)
            self._got_command.set()

    def _on_status(self, status: ServiceStatus) -> None:
        if self._measuring and status.state == "servoing" and status.latency_ms is not None:
            self.service_ms[status.frame_seq if status.frame_seq is not None else -1] = status.latency_ms
            for stage, ms in status.stages_ms.items():
                self.stages_ms.setdefault(stage, []).append(ms)

    def _publish_frame(self, clock: _FrameClock | None = None) -> None:
        """Render and publish the next frame (its images after `clock`'s go when given)."""
        self._clock = clock
        self._publisher.publish(self._seq, on_images=self._images_go)
        self._seq += 1

    def _images_go(self, seq: int) -> None:
        if self._clock is not None:
            self._clock.wait_turn()
        self.sent_s[seq] = time.perf_counter()

    def run(self, frames: int, rate_hz: float, clock: _FrameClock) -> None:
        """Wait for the service, then servo `frames` frames at `rate_hz`, each published on
        `clock`'s go."""
        try:
            while not self.client.in_state("idle"):  # service up, camera info known
                self._publish_frame()
                time.sleep(0.05)
            truth = self.world.truth()
            goals = [click_pixels(truth, Step("ball", lift_m=lift), np.random.default_rng(0))
                     for lift in (0.2, 0.08)]
            goal = 0
            self.client.send_target(*(tuple(p) for p in goals[goal]))  # type: ignore[arg-type]
            clock.wait_turn()
            self.sent_s.clear()
            self.latency_s.clear()
            self._measuring = True
            period_s = 1.0 / rate_hz
            for _ in range(frames):  # the same count for every robot: they publish in step
                t0 = time.perf_counter()
                self._got_command.clear()
                self._publish_frame(clock)
                self._got_command.wait(1.0)
                if self._command:
                    self.world.apply_velocity(self._command["name"], self._command["velocity"])
                self.world.step_frame(period_s)
                if self.client.in_state("converged", "halted"):
                    goal = 1 - goal
                    self.client.send_target(*(tuple(p) for p in goals[goal]))  # type: ignore[arg-type]
                time.sleep(max(0.0, period_s - (time.perf_counter() - t0)))
            self._measuring = False
        finally:
            clock.release()
            self.world.close()

    def figures(self) -> dict[str, Any]:
        both = sorted(set(self.latency_s) & set(self.service_ms))
        return {
            "image_to_command_ms": summarize(list(self.latency_s.values()), 1e3),
            "service_arrival_to_publish_ms": summarize(list(self.service_ms.values()), 1.0),
            "service_stages_ms": {stage: summarize(ms, 1.0) for stage, ms in self.stages_ms.items()},
            "transport_ms": summarize([self.latency_s[s] * 1e3 - self.service_ms[s] for s in both], 1.0),
        }

    def close(self) -> None:
        self._publisher.close()
        for entity in self._entities:
            entity.undeclare()
        self.session.close()
        self.client.close()


def bench_tls_cost(frames: int = 300, rate_hz: float = 30.0, resolution: tuple[int, int] | None = None,
                   robots: int = 1, stagger: bool = False) -> dict[str, Any]:
    """`bench_image_to_command` on the plain path, then the same over mutual TLS with the
    router's access control (fresh credentials): the plain figures, the secure ones under
    `tls`, and `tls_cost_ms`, the difference of their p50 and p99 [ms]."""
    with secure_variable(None):  # the plain leg is plain whatever the shell says
        plain = bench_image_to_command(frames, rate_hz, resolution, robots, stagger)
    with secure_environment("") as secure:
        tls = bench_image_to_command(frames, rate_hz, resolution, robots, stagger, secure=secure)
    cost = {q: tls["image_to_command_ms"][q] - plain["image_to_command_ms"][q] for q in ("p50", "p99")}
    keep = ("image_to_command_ms", "service_arrival_to_publish_ms", "transport_ms")
    return {**plain, "tls": {k: tls[k] for k in keep}, "tls_cost_ms": cost}


def bench_image_to_command(frames: int = 300, rate_hz: float = 30.0, resolution: tuple[int, int] | None = None,
                           robots: int = 1, stagger: bool = False, secure: SecureDir | None = None) -> dict[str, Any]:
    """Median and p99 of image-to-command latency [ms] over `frames` servoing frames per robot
    (`n`: the commands that came within 1 s), the robots' frames in phase or, with
    `stagger`, spread evenly over the period; every session as its role over mutual TLS
    when `secure` is given."""
    scene = bench_scene(resolution)
    with Stack(secure=secure) as stack:
        names = [f"bench{i}" if robots > 1 else "bench" for i in range(robots)]
        for name in names:
            stack.start(f"serve-{name}", ["serve", "--robot", "panda", "--name", name])
        rigs = [_Robot(scene, name, stack) for name in names]
        try:
            clock = _FrameClock(robots, 1.0 / (rate_hz * robots) if stagger else 0.0)
            threads = [threading.Thread(target=rig.run, args=(frames, rate_hz, clock)) for rig in rigs]
            for thread in threads:
                thread.start()
            for thread in threads:
                thread.join()
            per_robot = [rig.figures() for rig in rigs]
            all_latency_s = [s for rig in rigs for s in rig.latency_s.values()]
        finally:
            for rig in rigs:
                rig.close()
    height, width = rigs[0].world.stereo.image_shape[:2]
    pooled = {"image_to_command_ms": summarize(all_latency_s, 1e3)} if robots > 1 else {}
    return {**per_robot[0], **pooled, **({"per_robot": per_robot} if robots > 1 else {}),
            "resolution": f"{width}x{height}", "robots": robots, "staggered": stagger, "goal_ms": GOAL_MS}


def _replier(key: str, payload: bytes) -> Any:
    return lambda query: query.reply(key, payload)
