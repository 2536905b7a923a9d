"""`image_to_command_ms`: from publishing a stereo pair to receiving its joint command,
through a real router and a real `qpservo serve` process.

The benchmark plays the sim itself (real MuJoCo renders of `ball-1` published by the
sim's own `FramePublisher`, commands applied to the physics) so it can stamp the moment
each pair leaves and match the command by `frame_seq`. Targets alternate between two
points above the ball so every frame is a real perception + QP solve. Reported side by side: the end-to-end figure, the
service's own arrival-to-publish latency (`latency_ms` in its status) and where that
went (`stages_ms`: wait for the worker, perception, control, publish).
"""

from __future__ import annotations

import json
import threading
import time
from typing import Any

import numpy as np
import zenoh

from qpservo.messages import ServiceStatus, encode_camera_info
from qpservo_clients.bench.stats import summarize
from qpservo_clients.launch import Stack

NS = "qpservo/bench"


def bench_image_to_command(frames: int = 300, rate_hz: float = 30.0) -> dict[str, Any]:
    """Median and p99 of image-to-command latency [ms] over `frames` servoing frames."""
    from qpservo_clients.client import ServoClient  # the benchmark drives it like a client
    from qpservo_clients.scenarios import Step
    from qpservo_clients.scripted import click_pixels
    from qpservo_sim.frame_publisher import FramePublisher
    from qpservo_sim.world import World

    world = World("ball-1")
    sent: dict[int, float] = {}
    latency_s: list[float] = []
    service_ms: list[float] = []
    stages_ms: dict[str, list[float]] = {}
    got_command = threading.Event()
    command: dict[str, Any] = {}

    def on_command(sample: zenoh.Sample) -> None:
        now = time.perf_counter()
        message = json.loads(sample.payload.to_bytes())
        seq = message.get("frame_seq")
        if seq in sent:
            latency_s.append(now - sent.pop(seq))
            command.update(message)
            got_command.set()

    try:
        with Stack() as stack:
            stack.start("serve", ["serve", "--robot", "panda", "--name", "bench"])
            with ServoClient(name="bench", connect=[stack.endpoint]) as client:
                session = client.session
                infos = [encode_camera_info(c) for c in world.camera_models()]
                queryables = [
                    session.declare_queryable(f"{NS}/camera/{side}/info", _replier(f"{NS}/camera/{side}/info", info))
                    for side, info in zip(("left", "right"), infos, strict=True)
                ]
                sub = session.declare_subscriber(f"{NS}/command/joint_velocity", on_command)
                publisher = FramePublisher(session, NS, world, truth=False)
                def on_status(status: ServiceStatus) -> None:
                    if status.state == "servoing" and status.latency_ms is not None:
                        service_ms.append(status.latency_ms)
                        for stage, ms in status.stages_ms.items():
                            stages_ms.setdefault(stage, []).append(ms)

                client.subscribe(on_status)
                seq = 0

                def stamp_sent(frame_seq: int) -> None:
                    sent[frame_seq] = time.perf_counter()

                def publish_frame() -> None:
                    nonlocal seq
                    publisher.publish(seq, on_images=stamp_sent)
                    seq += 1

                while not client.in_state("idle"):  # service up and camera info known
                    publish_frame()
                    time.sleep(0.05)
                truth = world.truth()
                cams = world.camera_models()
                goals = [click_pixels(truth, cams, Step("ball", lift_m=lift), np.random.default_rng(0))
                         for lift in (0.2, 0.08)]
                latency_s.clear()
                service_ms.clear()
                stages_ms.clear()
                goal = 0
                client.send_target(*(tuple(p) for p in goals[goal]))  # type: ignore[arg-type]
                period_s = 1.0 / rate_hz
                while len(latency_s) < frames:
                    t0 = time.perf_counter()
                    got_command.clear()
                    publish_frame()
                    got_command.wait(1.0)
                    if command:
                        world.apply_velocity(command["name"], command["velocity"])
                    world.step_frame(period_s)
                    if client.in_state("converged", "halted"):
                        goal = 1 - goal
                        client.send_target(*(tuple(p) for p in goals[goal]))  # type: ignore[arg-type]
                    time.sleep(max(0.0, period_s - (time.perf_counter() - t0)))
                publisher.close()
                entities: list[Any] = [*queryables, sub]
                for entity in entities:
                    entity.undeclare()
    finally:
        world.close()
    return {
        "image_to_command_ms": summarize(latency_s, 1e3),
        "service_arrival_to_publish_ms": summarize(service_ms, 1.0) if service_ms else None,
        "service_stages_ms": {stage: summarize(ms, 1.0) for stage, ms in stages_ms.items()},
        "goal_ms": {"p50": 5.0, "p99": 15.0},
    }


def _replier(key: str, payload: bytes) -> Any:
    return lambda query: query.reply(key, payload)
