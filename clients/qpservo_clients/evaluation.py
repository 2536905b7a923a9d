"""The paper's Panda experiments (section IV B-D) as repeatable trials, measured from the truth.

One trial = one `run_scenario` (router + lockstep sim + service over Zenoh, scripted clicks)
with one click-noise seed, written as a `report.write_report` folder, then extended with what
only the evaluation side can know from `sim/truth`:

    tcp_error_mm        |p_tcp(t_arrival) - p_goal| [mm], p_goal = the marker (+ lift) clicked for
    joint_margin_rad    min over the target's frames and joints of min(q - q_min, q_max - q) [rad]
    grasp               held: lifted object rose >= the scenario's check; carried object rose
                        >= 5 cm while carried, and where it was put down (xy offset [m])

`check_trial` applies the issue's thresholds (<= 2 px per image, <= 2 deg, grasp held).
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from qpservo.messages import ServiceStatus
from qpservo_clients.report import REACHED_STATES, write_report
from qpservo_clients.scenarios import SCENARIOS, Scenario
from qpservo_clients.scripted import RunRecord, run_scenario

PAPER_SCENARIOS: tuple[str, ...] = (
    "panda-ball", "panda-ball-2", "panda-ball-3", "panda-pitcher-1", "panda-pitcher-2", "panda-keyboard-box",
)
"""Tables I (three ball depths), II (two pitcher positions), III and IV (keyboard box)."""

MAX_SSE_PX = 2.0
MAX_SSE_DEG = 2.0
CARRIED_RISE_M = 0.05
"""An object counts as carried when it rose this much [m] while the gripper held it."""


class TruthLog:
    """Every `sim/truth` sample of a run, reduced to what the metrics need (thread-safe)."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.stamps: list[float] = []
        self.q: list[list[float]] = []
        self.tcp: list[list[float]] = []
        self.objects: list[dict[str, list[float]]] = []

    def __call__(self, truth: dict[str, Any]) -> None:
        with self.lock:
            self.stamps.append(float(truth["stamp"]))
            self.q.append(truth["q"])
            self.tcp.append(truth["tcp_world"])
            self.objects.append({name: o["pos"] for name, o in truth["objects"].items()})

    def window(self, t0: float, t1: float) -> np.ndarray:
        """Indices of samples with stamp in [t0, t1]."""
        with self.lock:
            stamps = np.array(self.stamps)
        return np.flatnonzero((stamps >= t0) & (stamps <= t1))

    def at(self, t: float) -> int:
        """Index of the last sample at or before sim time `t` (the first one if none)."""
        with self.lock:
            stamps = np.array(self.stamps)
        before = np.flatnonzero(stamps <= t + 1e-9)
        return int(before[-1]) if before.size else 0


@dataclass(frozen=True)
class JointLimits:
    """The arm's joint ranges [rad] (from the sim's model: evaluation side)."""

    names: tuple[str, ...]
    q_min: np.ndarray
    q_max: np.ndarray

    @staticmethod
    def of_scene(scene: str) -> JointLimits:
        from qpservo_sim.world import World

        world = World(scene)
        try:
            return JointLimits(world.arm_joints, world.q_min.copy(), world.q_max.copy())
        finally:
            world.close()

    def margins(self, q: np.ndarray) -> np.ndarray:
        """(N, n_arm) distance of each arm joint to its nearer limit [rad]."""
        arm = np.asarray(q, dtype=float)[:, : len(self.names)]
        return np.minimum(arm - self.q_min, self.q_max - arm)


def _target_window(record: RunRecord, target_id: str) -> tuple[float, float, float | None] | None:
    """(first, last, arrival) sim time of the statuses about `target_id` [s]."""
    stamped = [(s.frame_stamp, s) for s in record.statuses if s.target_id == target_id and s.frame_stamp is not None]
    stamps = [t for t, s in stamped if s.error]
    if not stamps:
        return None
    arrived = [t for t, s in stamped if s.state in REACHED_STATES]
    return min(stamps), max(stamps), (min(arrived) if arrived else None)


def _margin_summary(limits: JointLimits, q: np.ndarray) -> dict[str, Any]:
    if len(q) == 0:
        return {"joint_margin_rad": None, "joint_margin_joint": None, "joint_margin_frac": None}
    m = limits.margins(q)
    k, j = np.unravel_index(int(np.argmin(m)), m.shape)
    return {"joint_margin_rad": float(m[k, j]), "joint_margin_joint": limits.names[j],
            "joint_margin_frac": float(m[k, j] / (limits.q_max[j] - limits.q_min[j]))}


def truth_metrics(record: RunRecord, log: TruthLog, limits: JointLimits, summary: dict[str, Any]) -> None:
    """Add the truth-side metrics to `summary` (a `report.results` dictionary) in place."""
    q_all = np.array(log.q) if log.q else np.zeros((0, len(limits.names)))
    start_objects = record.truth_start["objects"]
    for target, metrics in zip(record.targets, summary["targets"], strict=True):
        lift = np.array([0.0, 0.0, target.step.lift_m])
        goal = np.asarray(start_objects[target.step.target]["marker_world"]) + lift
        metrics["goal_world"] = goal.tolist()
        window = _target_window(record, target.id)
        if window is None:
            metrics.update(tcp_error_mm=None, **_margin_summary(limits, np.zeros((0, len(limits.names)))))
            continue
        t0, t1, arrival = window
        metrics.update(_margin_summary(limits, q_all[log.window(t0, t1)]))
        if arrival is None or not log.tcp:
            metrics["tcp_error_mm"] = None
        else:
            metrics["tcp_error_mm"] = float(np.linalg.norm(np.asarray(log.tcp[log.at(arrival)]) - goal) * 1e3)
    summary.update(_margin_summary(limits, q_all))
    summary["tcp_end_world"] = record.truth_end["tcp_world"]
    summary["grasp"] = grasp_outcome(record, log, summary)


def grasp_outcome(record: RunRecord, log: TruthLog, summary: dict[str, Any]) -> dict[str, Any] | None:
    """Did the grasp hold? Lift scenarios: `report.lifted`. Pick and place: the object rose
    >= `CARRIED_RISE_M` while carried, and its final xy offset from the place spot [m]."""
    if summary.get("lift") is not None:
        return dict(summary["lift"])
    steps = record.scenario.steps
    picks = [s for s in steps if s.on_arrival == "close"]
    places = [s for s in steps if s.on_arrival == "open"]
    if not picks or not log.objects:
        return None
    name = picks[0].target
    z0 = record.truth_start["objects"][name]["pos"][2]
    rise = max(o[name][2] for o in log.objects) - z0
    outcome: dict[str, Any] = {"object": name, "rise_m": float(rise), "held": bool(rise >= CARRIED_RISE_M)}
    if places:
        spot = np.asarray(record.truth_start["objects"][places[0].target]["pos"][:2])
        final = np.asarray(record.truth_end["objects"][name]["pos"])
        outcome.update(placed_xy_offset_m=float(np.linalg.norm(final[:2] - spot)), final_z_m=float(final[2]))
        placed_reached = any(t["reached"] for t in summary["targets"] if t["label"] == places[0].label)
        outcome["placed"] = bool(placed_reached)
        outcome["held"] = outcome["held"] and outcome["placed"]
    return outcome


def check_trial(summary: dict[str, Any]) -> list[str]:
    """The issue's thresholds; returns what failed (empty: the trial passes)."""
    failures = [] if summary["finished"] else [f"did not finish: {summary['failure']}"]
    for t in summary["targets"]:
        if not t["reached"]:
            failures.append(f"{t['id']}: not reached")
            continue
        if max(t["final_error_px"]) > MAX_SSE_PX:
            failures.append(f"{t['id']}: SSE {max(t['final_error_px']):.2f} px > {MAX_SSE_PX}")
        angles = [abs(a) for a in t["final_angle_error_deg"] if a is not None]
        if angles and max(angles) > MAX_SSE_DEG:
            failures.append(f"{t['id']}: angle SSE {max(angles):.2f} deg > {MAX_SSE_DEG}")
    grasp = summary.get("grasp")
    if grasp is not None and not grasp["held"]:
        failures.append(f"grasp of {grasp['object']} did not hold (rose {grasp['rise_m'] * 100:.1f} cm)")
    return failures


def run_trial(scenario: Scenario, seed: int, out_dir: Path, limits: JointLimits,
              progress: Callable[[ServiceStatus], None] | None = None, timeout_s: float = 240.0,
              sim_args: tuple[str, ...] = (), serve_args: tuple[str, ...] = ()) -> dict[str, Any]:
    """One trial end to end; writes `out_dir` (report folder) and returns its summary."""
    log = TruthLog()
    started = time.monotonic()
    record = run_scenario(scenario, seed=seed, timeout_s=timeout_s, sim_args=sim_args, serve_args=serve_args,
                          log_dir=out_dir / "logs", progress=progress, on_truth=log)
    wall_s = time.monotonic() - started
    summary = write_report(record, out_dir)
    truth_metrics(record, log, limits, summary)
    summary.update(seed=seed, wall_s=wall_s, folder=str(out_dir))
    summary["failures"] = check_trial(summary)
    summary["passed"] = not summary["failures"]
    (out_dir / "results.json").write_text(json.dumps(summary, indent=2))
    return summary


def paper_trials(out_dir: Path, seeds: list[int], scenarios: tuple[str, ...] = PAPER_SCENARIOS,
                 on_status: Callable[[str, ServiceStatus], None] | None = None,
                 on_done: Callable[[dict[str, Any]], None] | None = None,
                 serve_args: tuple[str, ...] = ()) -> list[dict[str, Any]]:
    """Every scenario of `scenarios` once per seed; trial folders `out_dir/trials/NAME-sSEED`;
    `serve_args` are handed to `qpservo serve` (e.g. `--config FILE`)."""
    limits: dict[str, JointLimits] = {}
    results = []
    for name in scenarios:
        scenario = SCENARIOS[name]
        if scenario.scene not in limits:
            limits[scenario.scene] = JointLimits.of_scene(scenario.scene)
        for seed in seeds:
            label = f"{name} s{seed}"
            progress = (lambda s, label=label: on_status(label, s)) if on_status is not None else None
            summary = run_trial(scenario, seed, out_dir / "trials" / f"{name}-s{seed}", limits[scenario.scene],
                                progress=progress, serve_args=serve_args)
            results.append(summary)
            if on_done is not None:
                on_done(summary)
    return results
