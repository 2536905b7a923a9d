"""The role table at work: real `qpservo router --secure`, sim and service processes on
loopback, each role's session opened with its own certificate (INTERFACE.md section 4).

What the router refuses must never arrive: the robot's true joint positions (sim truth,
read as the `eval` role) do not move under a second of rogue velocity commands from any
role but `service`, and the service never takes a target from the viewer.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import psutil
import pytest
import zenoh

from qpservo.messages import TargetRequest, encode_joint_command, encode_target
from qpservo.robot import RobotSpec
from qpservo.security.certificates import Validity
from qpservo.security.init import write_credentials
from qpservo.transport import open_client
from qpservo_clients.cli import main
from qpservo_clients.client import ServoClient, ServoTimeoutError
from qpservo_clients.launch import Stack
from qpservo_clients.scenarios import Step
from qpservo_clients.scripted import click_pixels, query_cameras

pytestmark = pytest.mark.slow
NS = "qpservo/panda"
ROGUE_SPEED_RAD_S = 0.5


class Truth:
    """The latest sim truth, on an `eval` session."""

    def __init__(self, session: zenoh.Session) -> None:
        self.lock = threading.Lock()
        self.latest: dict[str, Any] = {}
        self._sub = session.declare_subscriber(f"{NS}/sim/truth", self._on)

    def _on(self, sample: zenoh.Sample) -> None:
        with self.lock:
            self.latest = json.loads(sample.payload.to_bytes())

    def q(self) -> np.ndarray:
        with self.lock:
            return np.asarray(self.latest.get("q", []), dtype=float)

    def wait(self, timeout_s: float = 30.0) -> dict[str, Any]:
        deadline = time.monotonic() + timeout_s
        while "objects" not in self.latest:
            assert time.monotonic() < deadline, "no sim truth"
            time.sleep(0.02)
        return self.latest


@pytest.fixture(scope="module")
def stack(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Stack]:
    secure = write_credentials(tmp_path_factory.mktemp("creds"), [], Validity.days_from_now(1))
    with Stack(secure=secure, log_dir=tmp_path_factory.mktemp("logs")) as running:
        running.start("sim", ["sim", "panda", "--scene", "ball-1"])  # real time
        running.start("serve", ["serve", "--robot", "panda"])
        yield running


@pytest.fixture(scope="module")
def operator(stack: Stack) -> Iterator[ServoClient]:
    with ServoClient(connect=[stack.endpoint], identity=stack.identity("operator")) as client:
        client.wait_until(lambda s: s.state == "idle", 60)
        yield client


@pytest.fixture(scope="module")
def truth(stack: Stack) -> Iterator[Truth]:
    session = open_client([stack.endpoint], identity=stack.identity("eval"))
    try:
        seen = Truth(session)
        seen.wait()
        yield seen
    finally:
        session.close()


def _rogue_motion(session: zenoh.Session, truth: Truth, duration_s: float = 1.0) -> float:
    """Publish `duration_s` of 100 Hz velocity commands on the arm; the largest true joint
    motion meanwhile (and 0.2 s after) [rad]."""
    joints = RobotSpec.load("panda").controlled_joints
    velocity = np.full(len(joints), ROGUE_SPEED_RAD_S)
    q0, moved = truth.q(), 0.0
    started = time.monotonic()
    while time.monotonic() - started < duration_s + 0.2:
        if time.monotonic() - started < duration_s:
            payload = encode_joint_command(time.time(), None, joints, velocity, "velocity")
            session.put(f"{NS}/command/joint_velocity", payload)
        moved = max(moved, float(np.max(np.abs(truth.q() - q0))))
        time.sleep(0.01)
    return moved


@pytest.mark.parametrize("role", ["viewer", "sim", "operator", "eval"])
def test_no_role_but_the_service_moves_the_robot(stack: Stack, operator: ServoClient, truth: Truth,
                                                  role: str) -> None:
    session = open_client([stack.endpoint], identity=stack.identity(role))
    try:
        moved = _rogue_motion(session, truth)
    finally:
        session.close()
    print(f"{role}: a second of rogue velocity commands moved the robot {moved:.2e} rad")
    assert moved < 1e-3, f"the {role} role's velocity commands moved the robot {moved:.4f} rad"


def test_the_same_commands_from_the_service_role_do_move_it(stack: Stack, operator: ServoClient,
                                                            truth: Truth) -> None:
    """The control of the test above: delivered, these commands move the robot."""
    session = open_client([stack.endpoint], identity=stack.identity("service"))
    try:
        moved = _rogue_motion(session, truth)
    finally:
        session.close()
    print(f"service: the same commands moved the robot {moved:.3f} rad")
    assert moved > 0.05


def test_the_viewer_cannot_send_a_target(stack: Stack, operator: ServoClient) -> None:
    with ServoClient(connect=[stack.endpoint], identity=stack.identity("viewer")) as viewer:
        with pytest.raises(ServoTimeoutError):  # its query is dropped: nobody answers
            viewer.send_target((320, 240), (320, 240), target_id="rogue-get", timeout_s=1.0)
        request = TargetRequest("rogue-put", (320.0, 240.0), (320.0, 240.0), None, "replace", None, 2.0)
        for _ in range(20):
            viewer.session.put(f"{NS}/target", encode_target(request))
            time.sleep(0.05)
        viewer.wait_until(lambda s: True, 5.0)  # a viewer may read the status
    time.sleep(0.5)
    assert not operator.rejected_statuses()
    assert operator.status is not None and operator.status.target_id not in ("rogue-get", "rogue-put")
    assert operator.queue().by_id().keys().isdisjoint({"rogue-get", "rogue-put"})
    assert not [e for e in operator.errors() if "rogue" in json.dumps(e)]  # not even seen, so not refused


def _click_above_ball(operator: ServoClient, truth: Truth, lift_m: float) -> tuple[tuple[float, float], ...]:
    query_cameras(operator.session, NS, 10.0)  # the service's camera model is up
    left, right = click_pixels(truth.wait(), Step("ball", lift_m=lift_m), np.random.default_rng(0))
    return (left[0], left[1]), (right[0], right[1])


def test_the_operators_target_converges_and_the_service_moves_the_robot(
        stack: Stack, operator: ServoClient, truth: Truth) -> None:
    left, right = _click_above_ball(operator, truth, 0.2)
    q0 = truth.q()
    target_id = operator.send_target(left, right, target_id="operator-1")
    final = operator.wait_until(lambda s: s.target_id == target_id and s.state in ("converged", "halted"), 60)
    assert final.state == "converged", final
    assert float(np.max(np.abs(truth.q() - q0))) > 0.05  # the control of the rogue tests: real motion shows


def test_a_flood_of_targets_stays_bounded(stack: Stack, operator: ServoClient, truth: Truth) -> None:
    """10,000 queued targets put within a second: the queue never exceeds max_queue, the
    excess is refused with queue_full, the status keeps its rate and the service its memory;
    then acknowledged targets are answered within 50 ms (p50)."""
    max_queue = int(operator.config()["service"]["max_queue"])
    service = psutil.Process(stack.processes["serve"].pid)
    left, right = _click_above_ball(operator, truth, 0.25)
    operator.send_target(left, right, target_id="flood-base")  # replace: an active target to queue behind
    published: list[tuple[float, int]] = []  # by the service's own stamps [s, wall]: its rate, not our reading's
    operator.subscribe(lambda s: published.append((s.stamp, s.queue)))
    rss: list[int] = [service.memory_info().rss]
    sampling = threading.Event()

    def sample_rss() -> None:
        while not sampling.wait(0.05):
            rss.append(service.memory_info().rss)

    sampler = threading.Thread(target=sample_rss)
    sampler.start()
    errors_before = len(operator.errors())
    started, started_wall = time.monotonic(), time.time()
    for k in range(10_000):
        request = TargetRequest(f"flood-{k}", left, right, None, "queue", None, 2.0)
        operator.session.put(f"{NS}/target", encode_target(request))
        if k % 100 == 99:  # evenly over the second
            time.sleep(max(0.0, started + (k + 1) / 10_000 - time.monotonic()))
    flood_s = time.monotonic() - started
    time.sleep(2.0)
    sampling.set()
    sampler.join()
    window = [(t, q) for t, q in published if started_wall <= t <= started_wall + flood_s + 2.0]
    refused = [e for e in operator.errors()[errors_before:] if str(e.get("reason", "")).startswith("queue_full")]
    assert flood_s < 1.5
    assert max(q for _, q in window) <= max_queue
    assert len(refused) > 0
    stamps = np.array([t for t, _ in window])
    for edge in np.arange(started_wall, started_wall + flood_s + 1.5, 0.5):  # every half second: >= 5 statuses
        in_window = np.count_nonzero((stamps >= edge) & (stamps < edge + 0.5))
        assert in_window >= 5, f"status under 10 Hz at {edge - started_wall:.1f} s: {np.diff(stamps).max():.3f} s gap"
    assert (max(rss) - rss[0]) / 2**20 <= 50.0
    latencies = []
    for k in range(40):
        t0 = time.monotonic()
        operator.send_target(left, right, mode="replace", target_id=f"ack-{k}")
        latencies.append(time.monotonic() - t0)
    print(f"flood: {len(refused)} queue_full, max queue {max(q for _, q in window)}, max status gap "
          f"{np.max(np.diff(stamps)) * 1e3:.0f} ms, RSS +{(max(rss) - rss[0]) / 2**20:.1f} MB, "
          f"ack p50 {np.median(latencies) * 1e3:.1f} ms p90 {np.percentile(latencies, 90) * 1e3:.1f} ms")
    assert float(np.median(latencies)) <= 0.050


def test_the_demo_converges_secure(tmp_path: Path) -> None:
    """`qpservo demo panda-ball --secure`: fresh credentials, every process as its role."""
    assert main(["demo", "panda-ball", "--secure", "--out", str(tmp_path / "demo")]) == 0
    assert "mutual TLS as router" in (tmp_path / "demo" / "logs" / "router.log").read_text()
