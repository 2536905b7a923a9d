"""`qpservo bench --only qp`: the controller's QP per robot and solver, and its peers, on
the same recorded states, side by side in one run.

Per robot (`panda`, `atlas`) a closed-loop kinematic servo run is recorded (the
observations a real run feeds the controller; restarted whenever it stops moving, so
every frame is a real solve). Each recorded frame is then replayed, in a shuffled order
of contestants per frame (interleaved, so load drifts hit them alike):

* per solver, a `Controller` of that solver, reset to the target, steps once:
  `step_us` (the whole `Controller.step`: joint state, kinematics, features, Jacobians,
  the QP built and solved, shaping), `build_us` (the QP's compilation) and `solve_us`
  (the solver alone);
* per peer (`bench.peers`), the same frame's QP solved by that library: `step_us`.

Figures are p50 and p99 over the frames; `ratio` is the fastest peer's step p50 over each
solver's step p50, `ratio_qp` over its build + solve p50 (what the peers' step does);
`agree_rad_s` the largest difference between a peer's command and that of a `daqp`
controller stepped on the frame first, whose `last_qp` the peers solve (the same QP: it
should be at solver tolerance); `load_average` the machine's 1-minute load average before
and after (the machine is shared).
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from qpservo.config import ControllerConfig
from qpservo.control.controller import Controller, Observation, StereoTarget
from qpservo.robot import RobotModel
from qpservo_clients.bench.peers import PEERS, make_peer
from qpservo_clients.bench.stats import summarize
from qpservo_sim.kinematic import KinematicWorld, atlas_world

ROBOTS = ("panda", "atlas")
SOLVERS = ("osqp", "daqp", "proxsuite")
PANDA_GOAL_Q = np.array([0.5, 0.25, 0.1, -1.8, 0.1, 2.1, 1.0])
ATLAS_GOAL_STEP_Q = np.array([0.15, -0.1, 0.1, 0.2, 0.1, 0.0, 0.0])
"""Atlas's goal: its right arm moved this far from `reach` [rad]."""


@dataclass(frozen=True)
class Recording:
    """A robot's recorded servo run: the world it ran in, its observations and target."""

    world: KinematicWorld
    observations: list[Observation]
    target: StereoTarget


def _world(robot: str) -> KinematicWorld:
    return KinematicWorld() if robot == "panda" else atlas_world()


def _goal(robot: str, start: KinematicWorld) -> KinematicWorld:
    if robot == "panda":
        return KinematicWorld(PANDA_GOAL_Q, start.cameras)
    return atlas_world(start.q[: len(ATLAS_GOAL_STEP_Q)] + ATLAS_GOAL_STEP_Q)


def record_servo_run(robot: str, frames: int) -> Recording:
    """A closed-loop kinematic servo run of `frames` frames toward the robot's goal."""
    world = _world(robot)
    centre = [px.mean(axis=0) for px in _goal(robot, world).observe().fingertips_px if px is not None]
    target = StereoTarget(tuple(centre[0]), tuple(centre[1]))
    controller = Controller(RobotModel(world.spec), world.cameras)
    controller.set_target(target)
    observations = []
    for _ in range(frames):
        obs = world.observe()
        observations.append(obs)
        command, status = controller.step(obs)
        world.apply(command, controller.dt_s)
        if not status.code.is_moving_to_target:  # restart so every frame is a real solve
            world = _world(robot)
            controller.reset()
            controller.set_target(target)
    return Recording(world, observations, target)


def bench_robot(recording: Recording, seed: int = 0) -> dict[str, Any]:
    """Every solver's and peer's figures on one robot's recorded frames (module docstring)."""
    spec, cameras, config = recording.world.spec, recording.world.cameras, ControllerConfig()
    controllers = {s: Controller(RobotModel(spec), cameras, ControllerConfig(solver=s)) for s in SOLVERS}
    peer_robot = RobotModel(spec)
    peers = {name: make_peer(name, peer_robot, config) for name in PEERS}
    times: dict[str, dict[str, list[float]]] = {s: {"build_us": [], "solve_us": [], "step_us": []} for s in SOLVERS}
    peer_s: dict[str, list[float]] = {p: [] for p in PEERS}
    disagree: dict[str, float] = dict.fromkeys(PEERS, 0.0)
    reference = Controller(RobotModel(spec), cameras, ControllerConfig(solver="daqp"))
    rng = np.random.default_rng(seed)
    for obs in recording.observations:
        reference.reset()
        reference.set_target(recording.target)
        v_reference = reference.step(obs)[0].velocity_rad_s
        record = reference.last_qp
        for name in map(str, rng.permutation([*SOLVERS, *PEERS])):
            if name in controllers:
                controller = controllers[name]
                controller.reset()
                controller.set_target(recording.target)
                t0 = time.perf_counter()
                _, status = controller.step(obs)
                times[name]["step_us"].append(time.perf_counter() - t0)
                times[name]["build_us"].append(status.build_us * 1e-6)
                times[name]["solve_us"].append(status.solve_us * 1e-6)
            elif record is not None:
                seconds, v = peers[name](record)
                peer_s[name].append(seconds)
                if v is not None:
                    disagree[name] = max(disagree[name], float(np.max(np.abs(v - v_reference))))
    figures: dict[str, Any] = {s: {k: summarize(v, 1e6) for k, v in times[s].items()} for s in SOLVERS}
    figures["peers"] = {p: {"step_us": summarize(peer_s[p], 1e6), "agree_rad_s": disagree[p]} for p in PEERS}
    fastest = min(figures["peers"][p]["step_us"]["p50"] for p in PEERS)
    figures["ratio"] = {s: fastest / figures[s]["step_us"]["p50"] for s in SOLVERS}
    figures["ratio_qp"] = {s: fastest / (figures[s]["build_us"]["p50"] + figures[s]["solve_us"]["p50"])
                           for s in SOLVERS}
    figures["frames"] = len(recording.observations)
    return figures


def bench_qp(frames: int) -> dict[str, Any]:
    """`bench_robot` for every robot, with the load average around each."""
    results: dict[str, Any] = {}
    for robot in ROBOTS:
        before = os.getloadavg()[0]
        results[robot] = bench_robot(record_servo_run(robot, frames))
        results[robot]["load_average"] = [before, os.getloadavg()[0]]
    return results
