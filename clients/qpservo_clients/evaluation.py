"""The paper's Panda experiments (section IV B-D) as repeatable trials, measured from the truth.

One trial = one `run_scenario` (router + lockstep sim + service over Zenoh, scripted clicks)
with one click-noise seed, written as a `report.write_report` folder, then extended with what
only the evaluation side can know from `sim/truth`:

    tcp_error_mm        |p_tcp(t_arrival) - p_goal| [mm], p_goal = the marker (+ lift) clicked for
    joint_margin_rad    min over the target's frames and joints of min(q - q_min, q_max - q) [rad]
                        (TRUE q), against `required_margin_rad`: the service's configured
                        `position_margin_rad` less the largest encoder zero error of a perturbed
                        world (the controller keeps the margin in the joint angles it is told)
    grasp               held: lifted object rose >= the scenario's check; carried object rose
                        >= 5 cm while carried, and where it was put down (xy offset [m])

`check_trial` applies the issue's thresholds to the TRUE error over the hold after arrival
(`true_error_px` mean <= 2 px per image, true finger-line angle mean <= 2 deg), grasp held,
and the joint margin.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from qpservo.config import load_config
from qpservo.messages import ServiceStatus
from qpservo.robot import RobotSpec
from qpservo_clients.report import write_report
from qpservo_clients.scenarios import SCENARIOS, Scenario
from qpservo_clients.scripted import RunRecord, run_scenario
from qpservo_clients.truth_frames import REACHED_STATES, TruthFrames

PAPER_SCENARIOS: tuple[str, ...] = (
    "panda-ball", "panda-ball-2", "panda-ball-3", "panda-pitcher-1", "panda-pitcher-2", "panda-keyboard-box",
)
"""Tables I (three ball depths), II (two pitcher positions), III and IV (keyboard box)."""

MAX_SSE_PX = 2.0
MAX_SSE_DEG = 2.0
CARRIED_RISE_M = 0.05
"""An object counts as carried when it rose this much [m] while the gripper held it."""
MARGIN_TOLERANCE_RAD = 0.005
"""How far inside its configured margin a joint may come (discrete frames, braking) [rad]."""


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


def required_margin_rad(robot: str, truth: dict[str, Any]) -> float:
    """The joint margin a trial must keep [rad]: the robot's configured `position_margin_rad`
    less the largest encoder zero error (`sim/truth` `joint_offsets_rad`) and a tolerance."""
    margin = load_config(RobotSpec.load(robot).default_config_path).controller.position_margin_rad
    offsets = [abs(v) for v in truth.get("joint_offsets_rad", {}).values()]
    return margin - max(offsets, default=0.0) - MARGIN_TOLERANCE_RAD


def truth_metrics(record: RunRecord, limits: JointLimits, summary: dict[str, Any]) -> None:
    """Add the truth-side metrics to `summary` (a `report.results` dictionary) in place."""
    log = record.truth
    frames = log.all()
    q_all = np.array([f.q for f in frames]) if frames else np.zeros((0, len(limits.names)))
    stamps = np.array([f.stamp for f in frames])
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
        metrics.update(_margin_summary(limits, q_all[(stamps >= t0 - 1e-9) & (stamps <= t1 + 1e-9)]))
        at = log.at(arrival) if arrival is not None else None
        metrics["tcp_error_mm"] = None if at is None else float(np.linalg.norm(np.asarray(at.tcp_world) - goal) * 1e3)
    summary.update(_margin_summary(limits, q_all))
    summary["required_margin_rad"] = required_margin_rad(record.scenario.robot, record.truth_start)
    summary["tcp_end_world"] = record.truth_end["tcp_world"]
    summary["grasp"] = grasp_outcome(record, log, summary)


def grasp_outcome(record: RunRecord, log: TruthFrames, summary: dict[str, Any]) -> dict[str, Any] | None:
    """Did the grasp hold? Lift scenarios: `report.lifted`. Pick and place: the object rose
    >= `CARRIED_RISE_M` while carried, and its final xy offset from the place spot [m]."""
    if summary.get("lift") is not None:
        return dict(summary["lift"])
    steps = record.scenario.steps
    picks = [s for s in steps if s.on_arrival == "close"]
    places = [s for s in steps if s.on_arrival == "open"]
    frames = log.all()
    if not picks or not frames:
        return None
    name = picks[0].target
    z0 = record.truth_start["objects"][name]["pos"][2]
    rise = max(f.object_pos[name][2] for f in frames) - z0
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
    """The issue's thresholds on the TRUE error over the hold; returns what failed (empty: passes)."""
    failures = [] if summary["finished"] else [f"did not finish: {summary['failure']}"]
    for t in summary["targets"]:
        if not t["reached"]:
            failures.append(f"{t['id']}: not reached")
            continue
        true = t.get("true_error_px")
        if true is None:
            failures.append(f"{t['id']}: no true error over the hold (tips out of view?)")
        elif max(true["mean"]) > MAX_SSE_PX:
            failures.append(f"{t['id']}: true error {max(true['mean']):.2f} px > {MAX_SSE_PX} (mean over the hold)")
        angle = t.get("true_angle_error_deg")
        if angle is not None and max(angle["mean"]) > MAX_SSE_DEG:
            failures.append(f"{t['id']}: true angle error {max(angle['mean']):.2f} deg > {MAX_SSE_DEG}")
    margin, required = summary.get("joint_margin_rad"), summary.get("required_margin_rad")
    if margin is not None and required is not None and margin < required:
        failures.append(f"joint margin {margin:.3f} rad ({summary['joint_margin_joint']}) < {required:.3f} required")
    grasp = summary.get("grasp")
    if grasp is not None and not grasp["held"]:
        failures.append(f"grasp of {grasp['object']} did not hold (rose {grasp['rise_m'] * 100:.1f} cm)")
    return failures


def run_trial(scenario: Scenario, seed: int, out_dir: Path, limits: JointLimits,
              progress: Callable[[ServiceStatus], None] | None = None, timeout_s: float = 240.0,
              sim_args: tuple[str, ...] = (), serve_args: tuple[str, ...] = (),
              lockstep: bool = True) -> dict[str, Any]:
    """One trial end to end; writes `out_dir` (report folder) and returns its summary."""
    started = time.monotonic()
    record = run_scenario(scenario, seed=seed, timeout_s=timeout_s, lockstep=lockstep, sim_args=sim_args,
                          serve_args=serve_args, log_dir=out_dir / "logs", progress=progress)
    wall_s = time.monotonic() - started
    summary = write_report(record, out_dir)
    truth_metrics(record, limits, summary)
    summary.update(seed=seed, wall_s=wall_s, folder=str(out_dir))
    summary["failures"] = check_trial(summary)
    summary["passed"] = not summary["failures"]
    (out_dir / "results.json").write_text(json.dumps(summary, indent=2))
    return summary


def paper_trials(out_dir: Path, seeds: list[int], scenarios: tuple[str, ...] = PAPER_SCENARIOS,
                 on_status: Callable[[str, ServiceStatus], None] | None = None,
                 on_done: Callable[[dict[str, Any]], None] | None = None, serve_args: tuple[str, ...] = (),
                 sim_args: tuple[str, ...] = (), lockstep: bool = True) -> list[dict[str, Any]]:
    """Every scenario of `scenarios` once per seed; trial folders `out_dir/trials/NAME-sSEED`;
    `serve_args` go to `qpservo serve` (e.g. `--config FILE`), `sim_args` to the sim (e.g.
    `--perturb FILE`), and every trial runs in lockstep or real time."""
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
                                progress=progress, serve_args=serve_args, sim_args=sim_args, lockstep=lockstep)
            results.append(summary)
            if on_done is not None:
                on_done(summary)
    return results
