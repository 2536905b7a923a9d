"""A scripted user: starts router + sim + service, "clicks" a scenario's targets like a
person (the marker's projection plus about a pixel of click noise), and records the run.

Ground truth (`{ns}/sim/truth`) is read here, on the evaluation side, only to place the
clicks and to check the outcome; the service never sees it.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import zenoh

from qpservo.camera import PinholeCamera
from qpservo.messages import ServiceStatus, decode_camera_info, decode_image
from qpservo.transport import open_client
from qpservo_clients.client import ServoClient, ServoTimeoutError
from qpservo_clients.launch import Stack
from qpservo_clients.scenarios import Scenario, Step
from qpservo_clients.truth_frames import TruthFrames

CLICK_NOISE_PX = 0.7
"""Standard deviation of a person's click [px] (clipped to 1.5 px)."""

SELF_RESUMING_HALTS = ("stale_images", "stale_joint_state", "feature_lost", "qp_failed")
"""Halts the service leaves by itself when fresh input returns (INTERFACE.md section 3), or,
for `qp_failed`, when the next frame's QP is solvable again (it brakes meanwhile)."""

HALT_GIVE_UP_S = 1.0
"""A self-resuming halt that lasts this long [s of sim time] ends the target (a
transient one, e.g. a slow frame on a loaded machine in lockstep, does not)."""


@dataclass
class Snapshot:
    """A stereo pair the recorder kept, with the truth and the status at that moment."""

    left: np.ndarray
    right: np.ndarray
    seq: int


@dataclass
class TargetRecord:
    """One step of the scenario as it ran."""

    step: Step
    id: str
    left_px: list[float]
    right_px: list[float]
    start: Snapshot | None = None
    end: Snapshot | None = None


@dataclass
class RunRecord:
    """Everything a report needs about one scripted run."""

    scenario: Scenario
    targets: list[TargetRecord]
    statuses: list[ServiceStatus]
    truth_start: dict[str, Any]
    truth_end: dict[str, Any]
    rate_hz: float
    finished: bool
    failure: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    truth: TruthFrames = field(default_factory=TruthFrames)
    """Every `sim/truth` frame of the run."""


class _Latest:
    """Latest truth and stereo pair from the sim, kept by tiny Zenoh callbacks: the truth
    on the evaluation's session (role `eval`), the images on the user's (`operator`)."""

    def __init__(self, truth_session: zenoh.Session, image_session: zenoh.Session, ns: str,
                 on_truth: Callable[[dict[str, Any]], None] | None = None) -> None:
        self.lock = threading.Lock()
        self.on_truth = on_truth
        self.frames = TruthFrames()
        self.truth: dict[str, Any] | None = None
        self.images: dict[str, dict[int, tuple[bytes, bytes]]] = {"left": {}, "right": {}}
        self._subs = [truth_session.declare_subscriber(f"{ns}/sim/truth", self._on_truth)]
        for side in ("left", "right"):
            self._subs.append(image_session.declare_subscriber(f"{ns}/camera/{side}/image", self._on_image(side)))

    def _on_truth(self, sample: zenoh.Sample) -> None:
        truth = json.loads(sample.payload.to_bytes())
        with self.lock:
            self.truth = truth
        self.frames(truth)
        if self.on_truth is not None:
            self.on_truth(truth)

    def _on_image(self, side: str) -> Callable[[zenoh.Sample], None]:
        def callback(sample: zenoh.Sample) -> None:
            attachment = sample.attachment.to_bytes() if sample.attachment is not None else b"{}"
            seq = json.loads(attachment).get("seq", -1)
            with self.lock:
                kept = self.images[side]
                kept[seq] = (sample.payload.to_bytes(), attachment)
                for old in sorted(kept)[:-3]:
                    del kept[old]

        return callback

    def pair(self) -> Snapshot | None:
        with self.lock:
            common = set(self.images["left"]) & set(self.images["right"])
            if not common:
                return None
            seq = max(common)
            entries = [self.images[s][seq] for s in ("left", "right")]
        left, right = (decode_image(*e) for e in entries)
        return Snapshot(left.pixels.copy(), right.pixels.copy(), seq)

    def close(self) -> None:
        for sub in self._subs:
            sub.undeclare()


def truth_cameras(truth: dict[str, Any]) -> tuple[PinholeCamera, PinholeCamera]:
    """The TRUE (left, right) cameras of a `sim/truth`, as they are now: posed in the world
    (`cameras.*.T_world_camera`), their true `K` and lens `D` (whatever the sim publishes)."""
    left, right = (PinholeCamera(int(c["width"]), int(c["height"]), c["K"], c["D"], "world",
                                 np.asarray(c["T_world_camera"], dtype=float))
                   for c in (truth["cameras"][side] for side in ("left", "right")))
    return left, right


def click_pixels(truth: dict[str, Any], step: Step, rng: np.random.Generator) -> tuple[list[float], list[float]]:
    """Where a person would click for `step`: the marker (raised by `lift_m`) in each image,
    where the TRUE camera shows it now (lens included; `truth_cameras`), plus click noise."""
    marker = np.asarray(truth["objects"][step.target]["marker_world"], dtype=float)
    point = marker + np.array([0.0, 0.0, step.lift_m])
    clicks = []
    for camera in truth_cameras(truth):
        T = camera.T_parent_cam
        px = camera.distort_pixels(camera.project(T[:3, :3].T @ (point - T[:3, 3])))[0]
        noise = np.clip(rng.normal(0.0, CLICK_NOISE_PX, 2), -1.5, 1.5)
        clicks.append((px + noise).tolist())
    return clicks[0], clicks[1]


def query_cameras(session: zenoh.Session, ns: str, timeout_s: float) -> tuple[PinholeCamera, PinholeCamera]:
    """The left and right camera models the sim publishes (`{ns}/camera/*/info`)."""
    cameras = []
    deadline = time.monotonic() + timeout_s
    for side in ("left", "right"):
        while True:
            replies = [r.ok for r in session.get(f"{ns}/camera/{side}/info", timeout=1.0) if r.ok is not None]
            if replies:
                cameras.append(decode_camera_info(replies[0].payload.to_bytes()))
                break
            if time.monotonic() > deadline:
                raise ServoTimeoutError(f"no camera info on {ns}/camera/{side}/info within {timeout_s} s")
    return cameras[0], cameras[1]


def run_scenario(
    scenario: Scenario,
    seed: int = 0,
    timeout_s: float = 240.0,
    lockstep: bool = True,
    sim_args: Sequence[str] = (),
    serve_args: Sequence[str] = (),
    log_dir: Path | None = None,
    progress: Callable[[ServiceStatus], None] | None = None,
    on_truth: Callable[[dict[str, Any]], None] | None = None,
) -> RunRecord:
    """Run `scenario` end to end through real processes and return what happened.

    Clicks are made on the TRUE images (the true cameras of `sim/truth`), whatever camera
    model the sim publishes (`--perturb`, `--calib-error-*` in `sim_args`). `on_truth` sees
    every `sim/truth`; the record keeps them all (`RunRecord.truth`).
    """
    rng = np.random.default_rng(seed)
    name = scenario.robot
    ns = f"qpservo/{name}"
    with Stack(log_dir=log_dir) as stack:
        sim_cmd = ["sim", scenario.robot, "--scene", scenario.scene, "--seed", str(seed), *sim_args]
        stack.start("sim", [*sim_cmd, "--lockstep"] if lockstep else sim_cmd)
        stack.start("serve", ["serve", "--robot", scenario.robot, *serve_args])
        client = ServoClient(name=name, connect=[stack.endpoint], identity=stack.identity("operator"))
        evaluator = open_client([stack.endpoint], identity=stack.identity("eval"))
        latest = _Latest(evaluator, client.session, ns, on_truth)
        statuses: list[ServiceStatus] = []
        client.subscribe(statuses.append)
        if progress is not None:
            client.subscribe(progress)
        try:
            return _drive(scenario, stack, client, latest, statuses, rng, timeout_s, ns)
        finally:
            latest.close()
            evaluator.close()
            client.close()


def _wait(stack: Stack, predicate: Callable[[], bool], timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        stack.check_alive()
        if time.monotonic() > deadline:
            raise ServoTimeoutError(f"timed out after {timeout_s:.0f} s waiting for {what}")
        time.sleep(0.02)


def _drive(scenario: Scenario, stack: Stack, client: ServoClient, latest: _Latest,
           statuses: list[ServiceStatus], rng: np.random.Generator, timeout_s: float, ns: str) -> RunRecord:
    _wait(stack, lambda: latest.truth is not None and latest.pair() is not None, 60.0, "the sim's first frame")
    _wait(stack, partial(client.in_state, "idle"), 60.0, "the service")
    query_cameras(client.session, ns, 10.0)  # the service's model is up
    if scenario.wait_for_phase is not None:
        _wait_for_phase(stack, latest, scenario.wait_for_phase, scenario.settle_s, timeout_s)
    assert latest.truth is not None
    truth_start = latest.truth
    targets = []
    for k, step in enumerate(scenario.steps):
        left, right = click_pixels(truth_start, step, rng)  # a person clicks on what the images show
        mode = "replace" if k == 0 else "queue"
        target_id = client.send_target((left[0], left[1]), (right[0], right[1]), step.angle_deg, mode,
                                       step.on_arrival, target_id=f"{k}-{step.label or step.target}")
        targets.append(TargetRecord(step, target_id, left, right))
    failure = None
    deadline = time.monotonic() + timeout_s
    try:
        for record in targets:
            tid = record.id
            _wait(stack, partial(_started, client, tid), max(deadline - time.monotonic(), 1.0),
                  f"target {tid} to start")
            record.start = latest.pair()
            _wait(stack, partial(_done, client, tid, {}), max(deadline - time.monotonic(), 1.0),
                  f"target {tid} to be reached")
            record.end = latest.pair()
            status = client.status
            if status is not None and status.state == "halted":
                failure = f"target {record.id} halted: {status.reason}"
                break
        _wait(stack, partial(client.in_state, "converged", "halted", "idle"), 10.0, "the last gripper action")
        time.sleep(0.5)  # let a grasped object settle before reading the truth
        if scenario.hold_s > 0.0:
            _wait_sim_time(stack, latest, scenario.hold_s, 60.0 + 10.0 * scenario.hold_s)
    except ServoTimeoutError as exc:
        failure = str(exc)
    truth_end = latest.truth or truth_start
    return RunRecord(scenario, targets, list(statuses), truth_start, truth_end, 30.0, failure is None, failure,
                     truth=latest.frames)


def _sim_time(latest: _Latest) -> float:
    truth = latest.truth
    return float(truth["stamp"]) if truth is not None else -float("inf")


def _wait_sim_time(stack: Stack, latest: _Latest, duration_s: float, timeout_s: float) -> None:
    """Wait until `duration_s` of sim time have passed (truth stamps) [s]."""
    until = _sim_time(latest) + duration_s
    _wait(stack, lambda: _sim_time(latest) >= until, timeout_s, f"{duration_s:g} s of sim time")


def _wait_for_phase(stack: Stack, latest: _Latest, phase: str, settle_s: float, timeout_s: float) -> None:
    """Wait until the truth's `body.phase` is `phase`, then `settle_s` of sim time more."""
    def in_phase() -> bool:
        truth = latest.truth
        return truth is not None and (truth.get("body") or {}).get("phase") == phase

    _wait(stack, in_phase, timeout_s, f"sim/truth body phase {phase!r}")
    _wait_sim_time(stack, latest, settle_s, timeout_s)


def _started(client: ServoClient, target_id: str) -> bool:
    status = client.status
    return status is not None and status.target_id == target_id and status.state != "idle"


def true_cameras(scene: str) -> tuple[PinholeCamera, PinholeCamera]:
    """The scene's true (left, right) cameras (evaluation side: what the images show)."""
    from qpservo_sim.world import World  # the sim's model, compiled only (no renderer)

    world = World(scene)
    try:
        return world.camera_models()
    finally:
        world.close()


def _done(client: ServoClient, target_id: str, halt: dict[str, float]) -> bool:
    """The target was reached (converged or grasping after it), or the run halted on it:
    for good, or for `HALT_GIVE_UP_S` with a self-resuming reason (`halt` keeps its start)."""
    status = client.status
    if status is None:
        return False
    state, current = status.state, status.target_id
    if current != target_id:
        return current is not None and state == "servoing"  # the queue moved on past it
    if state != "halted":
        halt.clear()
        return state in ("converged", "grasping")
    if status.reason not in SELF_RESUMING_HALTS:
        return True
    stamp = status.frame_stamp
    if stamp is None:
        return False
    since = halt.setdefault(str(status.reason), stamp)
    return bool(stamp - since >= HALT_GIVE_UP_S)
