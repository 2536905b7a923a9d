"""Atlas walk-then-reach trials (paper IV-E, Table V), measured from the sim's truth.

One trial = the `atlas-walk` scenario through the real stack (`scripted.run_scenario`:
lockstep sim, service, clicks on the ball's marker after the walk), optionally from a
random starting arm configuration (a scene copy, `random_start_scene`); the World seed
draws the walk's end point and the sway. Per image, over the frames after the click:

    feature_px   p*_true = midpoint of the TRUE fingertip projections (paper Eq. 9
                 without perception), marker_px = true projection of the ball's marker
    error_px     |p*_true - (marker_px + click offset)|: where the system put the gripper
                 against where the user clicked (the click offset, fixed at the click,
                 rides with the ball); `error_marker_px` leaves the click noise in
    error_tcp_px |tcp_px - marker_px|: the TCP site's projection (perspective: the
                 image midpoint of two tips at different depths is not the projection
                 of their 3-D midpoint, ~1.5 px here)
    SSE          over `hold_s` after arrival: mean, std and max per image; the service's
                 own (measured) error too, which is what the paper's Table V reports
    angle_error_deg  with an approach angle: |true in-image finger line - the angle
                 drawn| over the hold [deg] (reported; the issue's thresholds are pixels)
    in_view      both fingertips' true projections inside both images on every frame
    joint margin min over frames and arm joints of the distance to the joint range [rad]
                 (true q), and which joint; it must be at least `required_margin_rad`
                 (`evaluation.required_margin_rad`: the configured margin less the
                 encoder zero errors of a perturbed world)

`check_atlas` applies issue #7's thresholds: reached, TRUE SSE max <= 3 px per image, never
out of view or feature_lost, the configured joint margin kept.
"""

from __future__ import annotations

import dataclasses
import json
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from qpservo.camera import SIDES
from qpservo.messages import ServiceStatus
from qpservo_clients.evaluation import required_margin_rad
from qpservo_clients.report import hold_metrics, write_report
from qpservo_clients.scenarios import SCENARIOS, Scenario
from qpservo_clients.scripted import RunRecord, run_scenario
from qpservo_clients.truth_frames import TruthFrame, stats

MAX_SSE_PX = 3.0
START_SPREAD_RAD = np.array([0.3, 0.25, 0.3, 0.3, 0.4, 0.4, 0.4])
"""Half-widths of the uniform random starting arm configuration around the scene's [rad]."""
START_MARGIN_PX = 40.0
"""A random start must show both fingertips this far inside both images (at t = 0) [px]."""


def random_start_q(rng: np.random.Generator, start_q: np.ndarray, q_min: np.ndarray,
                   q_max: np.ndarray) -> np.ndarray:
    """Uniform in `start_q +/- START_SPREAD_RAD`, within the joint ranges less 0.1 rad [rad]."""
    q = start_q + rng.uniform(-1.0, 1.0, len(start_q)) * START_SPREAD_RAD
    return np.asarray(np.clip(q, q_min + 0.1, q_max - 0.1))


def random_start_scene(seed: int, out_dir: Path, base: str = "atlas-walk") -> tuple[Path, list[float]]:
    """A copy of scene `base` whose arm starts at a random configuration (seeded) in which the
    service's detector finds the gripper in both images; returns (scene path, arm q [rad])."""
    import cv2

    from qpservo.perception.gripper import detect_gripper, detector_params
    from qpservo.robot import RobotSpec
    from qpservo_sim.scene import scene_path
    from qpservo_sim.world import World

    world = World(base, seed)
    params = detector_params(RobotSpec.load(world.scene.robot.name).extra.get("perception"))
    rng = np.random.default_rng([seed, 0xA7])
    start = np.array([world.scene.start_q.get(j, 0.0) for j in world.arm_joints])
    try:
        for _ in range(200):
            q = random_start_q(rng, start, world.q_min, world.q_max)
            world.set_arm_q(q)
            if _gripper_seen(world, params, cv2, detect_gripper):
                break
        else:
            raise RuntimeError(f"no random start with the gripper in view found for seed {seed}")
    finally:
        world.close()
    src = scene_path(base)
    text = src.read_text()
    joints = {**tomllib.loads(text)["start"]["joints"],
              **{j: round(float(v), 6) for j, v in zip(world.arm_joints, q, strict=True)}}
    inline = ", ".join(f"{k} = {v!r}" for k, v in joints.items())
    lines = [f"joints = {{ {inline} }}" if line.startswith("joints = {") else line for line in text.splitlines()]
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{base}-start{seed}.toml"
    # the scene's snippets (stage, objects) resolve in sim/assets when not next to the copy
    path.write_text("\n".join(lines) + "\n")
    return path, [float(v) for v in q]


def _gripper_seen(world: Any, params: Any, cv2: Any, detect: Callable[..., Any]) -> bool:
    truth = world.truth()["fingertips"]
    for side, cam in zip(SIDES, world.camera_models(), strict=True):
        for tip in truth.values():
            px = tip["px"].get(side)
            if px is None or not (START_MARGIN_PX <= px[0] <= cam.width - START_MARGIN_PX
                                  and START_MARGIN_PX <= px[1] <= cam.height - START_MARGIN_PX):
                return False
    images = world.camera_images()
    return all(detect(img if img.ndim == 2 else cv2.cvtColor(img, cv2.COLOR_RGB2GRAY), params=params).found
               for img in images)


def _in_view(frame: TruthFrame, width: int, height: int) -> bool:
    tips = frame.tips
    return tips is not None and bool(np.all((tips[..., 0] >= 0) & (tips[..., 0] <= width - 1)
                                            & (tips[..., 1] >= 0) & (tips[..., 1] <= height - 1)))


def atlas_metrics(record: RunRecord, hold_s: float, q_min: np.ndarray, q_max: np.ndarray, width: int,
                  height: int, obj: str = "ball") -> dict[str, Any]:
    """Truth-side metrics of one Atlas trial (module docstring) as a JSON-able dictionary; the
    hold's true and measured errors are `report.hold_metrics`'."""
    out: dict[str, Any] = {"reached": False}
    if not record.targets:
        return out
    target = record.targets[-1]  # the reach (an approach click may come first)
    t_click = float(record.truth_start["stamp"])
    marker0 = np.array([record.truth_start["objects"][obj]["marker_px"][s] for s in SIDES], float)
    offset = np.array([target.left_px, target.right_px], float) - marker0
    frames = record.truth.between(t_click, float(record.truth_end["stamp"]))
    q = np.array([f.q[: len(q_min)] for f in frames]) if frames else np.zeros((0, len(q_min)))
    margins = np.minimum(q - q_min, q_max - q)
    out.update(
        click_offset_px=np.linalg.norm(offset, axis=1).tolist(),
        in_view=all(_in_view(f, width, height) for f in frames),
        feature_lost_frames=sum(1 for s in record.statuses if s.reason == "feature_lost"),
        joint_margin_rad=float(margins.min()) if len(q) else None,
        joint_margin_joint=int(np.unravel_index(int(np.argmin(margins)), margins.shape)[1]) if len(q) else None,
        required_margin_rad=required_margin_rad(record.scenario.robot, record.truth_start),
        frames=len(frames),
    )
    f0 = frames[0] if frames else None
    if f0 is not None and f0.tips is not None and obj in f0.markers:
        out["start_error_px"] = np.linalg.norm(f0.tips.mean(axis=1) - f0.markers[obj] - offset, axis=1).tolist()
    hold = hold_metrics(record, target, hold_s)
    if not hold or hold["true_error_px"] is None:
        return out
    t_arrival = hold["arrival_s"]
    held = [f for f in record.truth.between(t_arrival, t_arrival + hold["hold_s"])
            if f.tips is not None and f.tcp is not None and obj in f.markers]
    marker = np.array([f.markers[obj] for f in held])
    out.update(
        reached=True,
        time_to_converge_s=t_arrival - t_click,
        hold_s=float(held[-1].stamp - held[0].stamp) if held else 0.0,
        error_px=hold["true_error_px"],
        error_at_arrival_px=hold["true_error_at_arrival_px"],
        error_marker_px=stats(np.linalg.norm(np.array([f.tips.mean(axis=1) for f in held if f.tips is not None])
                                             - marker, axis=2)),
        error_tcp_px=stats(np.linalg.norm(np.array([f.tcp for f in held]) - marker, axis=2)),
        measured_error_px=hold["measured_error_px"],
    )
    if "true_angle_error_deg" in hold:
        out["angle_error_deg"] = hold["true_angle_error_deg"]
    if "start_error_px" in out:
        out["error_pct_of_start"] = (100.0 * np.array(out["error_px"]["mean"])
                                     / np.array(out["start_error_px"])).tolist()
    return out


def check_atlas(metrics: dict[str, Any]) -> list[str]:
    """Issue #7's thresholds; returns what failed (empty: the trial passes)."""
    failures = []
    if not metrics.get("reached"):
        failures.append("not reached")
    elif max(metrics["error_px"]["max"]) > MAX_SSE_PX:
        failures.append(f"SSE max {max(metrics['error_px']['max']):.2f} px > {MAX_SSE_PX}")
    if not metrics.get("in_view", False) or metrics.get("feature_lost_frames", 0):
        failures.append(f"gripper left the view (feature_lost frames: {metrics.get('feature_lost_frames')})")
    margin, required = metrics.get("joint_margin_rad"), metrics.get("required_margin_rad", 0.0)
    if margin is None or margin < required:
        failures.append(f"joint margin {margin if margin is None else round(margin, 4)} rad (arm joint "
                        f"{metrics.get('joint_margin_joint')}) < {required:.3f} required")
    return failures


def run_atlas_trial(seed: int, out_dir: Path, random_start: bool = False, scenario: Scenario | None = None,
                    progress: Callable[[ServiceStatus], None] | None = None,
                    timeout_s: float = 240.0, lockstep: bool = True,
                    sim_args: tuple[str, ...] = ()) -> dict[str, Any]:
    """One trial (walk end and sway from `seed`; click noise from `seed`); writes `out_dir`
    (a `report.write_report` folder plus `atlas.json`) and returns its summary. `sim_args`:
    e.g. `--perturb FILE`."""
    from qpservo_sim.world import World

    scenario = scenario or SCENARIOS["atlas-walk"]
    start_q = None
    if random_start:
        scene, start_q = random_start_scene(seed, out_dir, scenario.scene)
        scenario = dataclasses.replace(scenario, scene=str(scene))
    world = World(scenario.scene)
    q_min, q_max = world.q_min.copy(), world.q_max.copy()
    width, height = world.camera_models()[0].width, world.camera_models()[0].height
    world.close()
    record = run_scenario(scenario, seed=seed, timeout_s=timeout_s, lockstep=lockstep, log_dir=out_dir / "logs",
                          progress=progress, sim_args=sim_args)
    summary = write_report(record, out_dir)
    metrics = atlas_metrics(record, scenario.hold_s, q_min, q_max, width, height)
    failures = ([] if record.finished else [f"did not finish: {record.failure}"]) + check_atlas(metrics)
    result = {"scenario": scenario.name, "seed": seed, "start_q": start_q, "atlas": metrics,
              "report": summary, "failures": failures, "passed": not failures, "folder": str(out_dir)}
    (out_dir / "atlas.json").write_text(json.dumps(result, indent=2))
    return result


def random_starts(out_dir: Path, n: int = 20, first_seed: int = 0,
                  on_done: Callable[[dict[str, Any]], None] | None = None) -> list[dict[str, Any]]:
    """`n` trials from random starting arm configurations and walk end points."""
    results = []
    for seed in range(first_seed, first_seed + n):
        result = run_atlas_trial(seed, out_dir / f"start-s{seed}", random_start=True)
        results.append(result)
        if on_done is not None:
            on_done(result)
    return results


PAPER_TABLE_V = {"left_sse": 9.91, "left_std": 0.64, "right_sse": 13.84, "right_std": 1.28,
                 "left_pct": 3.5, "right_pct": 4.3}
"""Table V of the paper: SSE mean +/- spread per image [px], and % of the starting error."""


def table_v(results: list[dict[str, Any]]) -> list[str]:
    """Markdown: the paper's Table V row and ours (service-measured SSE, as the paper, and the
    truth SSE) as mean +/- std over the hold, averaged over the reached trials."""
    p = PAPER_TABLE_V
    lines = ["| | left SSE [px] | right SSE [px] | left % | right % | n |", "|---|---|---|---|---|---|",
             f"| paper (real Atlas) | {p['left_sse']} +/- {p['left_std']} | {p['right_sse']} +/- {p['right_std']} "
             f"| {p['left_pct']}% | {p['right_pct']}% | 1 |"]
    reached = [r["atlas"] for r in results if r["atlas"].get("reached")]
    for label, key in (("ours, measured by the service", "measured_error_px"), ("ours, true (sim truth)", "error_px")):
        rows = [m for m in reached if m.get(key)]
        if not rows:
            lines.append(f"| {label} | - | - | - | - | 0 |")
            continue
        mean = np.mean([m[key]["mean"] for m in rows], axis=0)
        std = np.mean([m[key]["std"] for m in rows], axis=0)
        start = np.mean([m["start_error_px"] for m in rows if "start_error_px" in m], axis=0)
        pct = 100.0 * mean / start
        lines.append(f"| {label} | {mean[0]:.2f} +/- {std[0]:.2f} | {mean[1]:.2f} +/- {std[1]:.2f} "
                     f"| {pct[0]:.1f}% | {pct[1]:.1f}% | {len(rows)} |")
    return lines


def random_starts_summary(results: list[dict[str, Any]]) -> dict[str, Any]:
    """Counts over the random-start trials: converged, passed (every threshold), accurate
    (reached with the TRUE error max <= `MAX_SSE_PX` over the hold), in view, within the
    joint ranges, and keeping the configured joint margin."""
    metrics = [r["atlas"] for r in results]
    return {
        "trials": len(results),
        "converged": sum(bool(m.get("reached")) for m in metrics),
        "passed": sum(bool(r["passed"]) for r in results),
        "accurate": sum(bool(m.get("reached")) and max(m["error_px"]["max"]) <= MAX_SSE_PX for m in metrics),
        "always_in_view": sum(bool(m.get("in_view")) and not m.get("feature_lost_frames") for m in metrics),
        "within_joint_ranges": sum(m.get("joint_margin_rad") is not None and m["joint_margin_rad"] >= 0.0
                                   for m in metrics),
        "kept_joint_margin": sum(m.get("joint_margin_rad") is not None
                                 and m["joint_margin_rad"] >= m.get("required_margin_rad", 0.0) for m in metrics),
        "worst_sse_max_px": max((max(m["error_px"]["max"]) for m in metrics if m.get("reached")), default=None),
        "min_joint_margin_rad": min((m["joint_margin_rad"] for m in metrics if m.get("joint_margin_rad") is not None),
                                    default=None),
    }


def report_section(results: list[dict[str, Any]], random: list[dict[str, Any]]) -> list[str]:
    """Markdown for `qpservo eval`: Table V side by side with ours, every trial, the random starts."""
    lines = ["## Atlas: walking then grasping (paper IV-E, Table V)", "",
             "SSE = image error over the 1 s hold after arrival (the body keeps swaying), per image, mean +/- "
             "std over the hold, averaged over trials; % of the starting error. The paper's numbers are its "
             "tracker-measured error on the real robot; ours both as the service measured it and from the sim "
             "truth (true fingertip midpoint vs the clicked point on the ball).", "", *table_v(results), "",
             "| trial | reached | time [s] | true SSE mean L / R [px] | true max L / R [px] | TCP max L / R [px] "
             "| angle max L / R [deg] | in view | joint margin [rad] | failures |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in [*results, *random]:
        m = r["atlas"]
        label = f"{'random start' if r['start_q'] else 'atlas-walk'} s{r['seed']}"
        if not m.get("reached"):
            lines.append(f"| {label} | no | | | | | | {m.get('in_view')} | {m.get('joint_margin_rad')} "
                         f"| {'; '.join(r['failures'])} |")
            continue
        e, tcp, angle = m["error_px"], m["error_tcp_px"], m.get("angle_error_deg")
        angle_max = f"{angle['max'][0]:.1f} / {angle['max'][1]:.1f}" if angle else "-"
        lines.append(f"| {label} | yes | {m['time_to_converge_s']:.2f} | {e['mean'][0]:.2f} / {e['mean'][1]:.2f} "
                     f"| {e['max'][0]:.2f} / {e['max'][1]:.2f} | {tcp['max'][0]:.2f} / {tcp['max'][1]:.2f} "
                     f"| {angle_max} | {m['in_view']} | {m['joint_margin_rad']:.3f} | {'; '.join(r['failures'])} |")
    if random:
        lines += ["", f"Random starts (arm uniform within +/- {START_SPREAD_RAD.tolist()} rad of the scene's, "
                  f"walk end and sway from the seed): {random_starts_summary(random)}", ""]
    return lines
