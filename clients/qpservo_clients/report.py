"""Turn a `RunRecord` into the paper's figures and table row: a report folder.

    DIR/results.json            per target: start/final error per camera [px, deg], % of start,
                                time to converge [s], whether the grasped object was lifted
    DIR/error_over_time.png     image error per camera over time (paper Fig. 4, 6, 8)
    DIR/<target>_start.png      both views at the start, features and error vectors drawn
    DIR/<target>_end.png        ... and at arrival (paper Fig. 2, 11)
    DIR/report.md               the table rows (paper Tables I-IV) and the figures
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from qpservo.perception.gripper import DetectorParams, detect_gripper, detector_params
from qpservo.perception.overlay import draw_stereo, save_png
from qpservo.robot import RobotSpec
from qpservo_clients.scripted import RunRecord, Snapshot, TargetRecord

REACHED_STATES = ("converged", "grasping")


def per_camera_errors(error: Sequence[float]) -> tuple[list[float], list[float | None]]:
    """Point error norms [px] and angle errors [deg] (None without angles) per camera."""
    per = 3 if len(error) == 6 else 2
    norms = [math.hypot(error[i * per], error[i * per + 1]) for i in range(2)]
    angles: list[float | None] = [error[i * 3 + 2] if per == 3 else None for i in range(2)]
    return norms, angles


def target_metrics(record: RunRecord, target: TargetRecord) -> dict[str, Any]:
    """Start/final error per camera, % of start, time to converge for one target."""
    mine = [s for s in record.statuses if s.target_id == target.id and s.error]
    result: dict[str, Any] = {"id": target.id, "label": target.step.label, "target": target.step.target,
                              "angle_deg": target.step.angle_deg, "click_left": target.left_px,
                              "click_right": target.right_px, "reached": False}
    if not mine:
        return result
    start_norms, start_angles = per_camera_errors(mine[0].error)
    final_norms, final_angles = per_camera_errors(mine[-1].error)
    reached = [s for s in mine if s.state in REACHED_STATES]
    t0 = mine[0].frame_stamp or 0.0
    result.update(
        reached=bool(reached),
        start_error_px=start_norms,
        final_error_px=final_norms,
        final_error_pct=[100.0 * f / s if s > 0 else 0.0 for f, s in zip(final_norms, start_norms, strict=True)],
        start_angle_error_deg=start_angles,
        final_angle_error_deg=final_angles,
        time_to_converge_s=(reached[0].frame_stamp or t0) - t0 if reached else None,
        final_state=mine[-1].state,
    )
    return result


def lifted(record: RunRecord) -> dict[str, Any] | None:
    """How far the scenario's `lifted` object rose [m], and whether that counts as lifted."""
    name = record.scenario.lifted
    if name is None:
        return None
    z0 = record.truth_start["objects"][name]["pos"][2]
    z1 = record.truth_end["objects"][name]["pos"][2]
    return {"object": name, "rise_m": z1 - z0, "held": bool(z1 - z0 >= record.scenario.lift_check_m)}


def results(record: RunRecord) -> dict[str, Any]:
    return {
        "scenario": record.scenario.name,
        "scene": record.scenario.scene,
        "paper": record.scenario.paper,
        "finished": record.finished,
        "failure": record.failure,
        "targets": [target_metrics(record, t) for t in record.targets],
        "lift": lifted(record),
        **record.extra,
    }


def plot_error_over_time(record: RunRecord, path: Path) -> None:
    """Image error components per camera against sim time (paper Fig. 4)."""
    rows = [s for s in record.statuses if s.error and s.frame_stamp is not None]
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8), sharey=True)
    if rows:
        t = np.array([s.frame_stamp for s in rows]) - rows[0].frame_stamp
        for cam, ax in enumerate(axes):
            per = [3 if len(s.error) == 6 else 2 for s in rows]
            eu = np.array([s.error[cam * p] for s, p in zip(rows, per, strict=True)])
            ev = np.array([s.error[cam * p + 1] for s, p in zip(rows, per, strict=True)])
            ax.plot(t, eu, label="u error [px]", lw=1.2)
            ax.plot(t, ev, label="v error [px]", lw=1.2)
            ax.plot(t, np.hypot(eu, ev), label="|e| [px]", lw=1.6, color="k")
            for tid in dict.fromkeys(s.target_id for s in rows):
                first = next(i for i, s in enumerate(rows) if s.target_id == tid)
                ax.axvline(t[first], color="0.7", lw=0.8, ls="--")
                ax.text(t[first], ax.get_ylim()[1] if cam else 0, f" {tid}", fontsize=7, color="0.4", va="top")
            ax.set_title(f"{('left', 'right')[cam]} image")
            ax.set_xlabel("time [s]")
            ax.grid(alpha=0.3)
        axes[0].set_ylabel("feature error e = p* - g* [px]")
        axes[0].legend(fontsize=8)
    fig.suptitle(f"{record.scenario.name}: image error over time")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def draw_snapshot(record: RunRecord, snapshot: Snapshot, target: TargetRecord, path: Path,
                  params: DetectorParams) -> None:
    """Both views with the gripper detected with `params` (the robot's), the target and the
    error vector. The target is where the service had it on that frame (status
    `target_px`: it follows the click when the cameras move), else the click."""
    images = (snapshot.left, snapshot.right)
    detections = (detect_gripper(snapshot.left, params=params), detect_gripper(snapshot.right, params=params))
    seen = [s.target_px for s in record.statuses if s.target_id == target.id and s.target_px is not None
            and s.frame_seq is not None and s.frame_seq <= snapshot.seq]
    left, right = seen[-1] if seen else (target.left_px, target.right_px)
    save_png(str(path), draw_stereo(images, detections, (np.array(left), np.array(right))))


def table_rows(summary: dict[str, Any]) -> list[str]:
    """Markdown rows in the paper's form: SSE [px] and % of the starting error per image."""
    rows = []
    for t in summary["targets"]:
        if "final_error_px" not in t:
            rows.append(f"| {summary['scenario']} | {t['id']} | not started | | | | |")
            continue
        fe, pct = t["final_error_px"], t["final_error_pct"]
        ang = t["final_angle_error_deg"]
        angle = f"{abs(ang[0]):.1f} / {abs(ang[1]):.1f}" if ang[0] is not None else "-"
        ttc = f"{t['time_to_converge_s']:.1f}" if t["time_to_converge_s"] is not None else "not reached"
        rows.append(f"| {summary['scenario']} | {t['id']} | {fe[0]:.2f} | {fe[1]:.2f} | {pct[0]:.1f}% | "
                    f"{pct[1]:.1f}% | {angle} | {ttc} |")
    return rows


TABLE_HEADER = [
    "| scenario | target | left SSE [px] | right SSE [px] | left % | right % | angle SSE L/R [deg] | time [s] |",
    "|---|---|---|---|---|---|---|---|",
]


def write_report(record: RunRecord, out_dir: Path) -> dict[str, Any]:
    """Write the report folder; returns the results dictionary."""
    out_dir.mkdir(parents=True, exist_ok=True)
    summary = results(record)
    (out_dir / "results.json").write_text(json.dumps(summary, indent=2))
    plot_error_over_time(record, out_dir / "error_over_time.png")
    figures = ["error_over_time.png"]
    params = detector_params(RobotSpec.load(record.scenario.robot).extra.get("perception"))
    for target in record.targets:
        for moment, snapshot in (("start", target.start), ("end", target.end)):
            if snapshot is not None:
                name = f"{target.id}_{moment}.png"
                draw_snapshot(record, snapshot, target, out_dir / name, params)
                figures.append(name)
    lift = summary["lift"]
    lines = [
        f"# {record.scenario.name} ({record.scenario.paper})",
        "",
        f"Scene `{record.scenario.scene}`, robot `{record.scenario.robot}`. "
        + ("Finished." if record.finished else f"**Did not finish:** {record.failure}"),
        "",
        *TABLE_HEADER,
        *table_rows(summary),
        "",
    ]
    if lift is not None:
        lines += [f"Lift: `{lift['object']}` rose {lift['rise_m'] * 100:.1f} cm: "
                  + ("held." if lift["held"] else "**not held**."), ""]
    lines += [f"![{f}]({f})" for f in figures]
    (out_dir / "report.md").write_text("\n".join(lines) + "\n")
    return summary
