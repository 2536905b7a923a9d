"""Turn a `RunRecord` into the paper's figures and table row: a report folder.

    DIR/results.json            per target: the TRUE error over the hold after arrival
                                (`true_error_px` {mean, std, max} per image, from sim truth:
                                `qpservo_clients.truth_frames`) and the service's own over the
                                same frames (`measured_error_px`); the measured start/final
                                error per camera [px, deg] (`final_error_px`: the frame the
                                stopping rule fired on), % of start, time to converge [s],
                                whether the grasped object was lifted
    DIR/error_over_time.png     image error per camera over time (paper Fig. 4, 6, 8)
    DIR/<target>_start.png      both views at the start, features and error vectors drawn
    DIR/<target>_end.png        ... and at arrival (paper Fig. 2, 11)
    DIR/report.md               the table rows (paper Tables I-IV) and the figures
"""

from __future__ import annotations

import json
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
from qpservo_clients.truth_frames import (
    REACHED_STATES,
    hold_window,
    measured_hold_error,
    per_camera_errors,
    stats,
    true_angle_error_deg,
    true_hold_error,
)

HOLD_S = 1.0
"""The hold after arrival the true error is measured over [s of sim time] (shorter when the
service moves on to the next target earlier)."""
CAMERAS_MOVE_M = 1e-3
"""A camera whose true pose changed this much over the run rides on the robot [m]."""


def cameras_move(record: RunRecord) -> bool:
    """The true cameras moved during the run (a head's): clicks then ride with the object."""
    a, b = (np.asarray(t["cameras"]["left"]["T_world_camera"], float) for t in (record.truth_start, record.truth_end))
    return bool(np.linalg.norm(a[:3, 3] - b[:3, 3]) > CAMERAS_MOVE_M)


def hold_metrics(record: RunRecord, target: TargetRecord, hold_s: float = HOLD_S) -> dict[str, Any]:
    """The true and the measured error of `target` over its hold (empty: not reached):
    `true_error_px`, `measured_error_px`, `true_angle_error_deg` (with an angle), `arrival_s`,
    `hold_s`, `true_error_at_arrival_px`. The reference is the click (fixed cameras) or the clicked
    object's true marker plus the click's offset from it (`cameras_move`)."""
    window = hold_window(record.statuses, target.id, hold_s)
    if window is None:
        return {}
    t0, t1 = window
    frames = record.truth.between(t0, t1)
    click = np.array([target.left_px, target.right_px], float)
    if cameras_move(record):
        marker_px = record.truth_start["objects"][target.step.target]["marker_px"]
        marker0 = np.array([marker_px[s] for s in ("left", "right")])
        err = true_hold_error(frames, marker=target.step.target, offset=click - marker0)
    else:
        err = true_hold_error(frames, reference=click)
    measured = measured_hold_error(record.statuses, target.id, t0, t1)
    out: dict[str, Any] = {"arrival_s": t0, "hold_s": t1 - t0, "hold_frames": len(err),
                           "true_error_px": stats(err) if len(err) else None,
                           "true_error_at_arrival_px": err[0].tolist() if len(err) else None,
                           "measured_error_px": stats(measured) if len(measured) else None}
    if target.step.angle_deg is not None and len(err):
        out["true_angle_error_deg"] = stats(np.abs(true_angle_error_deg(frames, target.step.angle_deg)))
    return out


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
        **hold_metrics(record, target),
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


def lr_cell(values: list[float] | None, fmt: str = ".2f") -> str:
    """A table cell `left / right` ("-" for None)."""
    return "-" if values is None else f"{values[0]:{fmt}} / {values[1]:{fmt}}"


def table_rows(summary: dict[str, Any]) -> list[str]:
    """Markdown rows in the paper's form: the TRUE error over the hold (mean, max) per image,
    then the service's measured error at arrival and its % of the measured start."""
    rows = []
    for t in summary["targets"]:
        if "final_error_px" not in t:
            rows.append(f"| {summary['scenario']} | {t['id']} | not started | | | | | |")
            continue
        true = t.get("true_error_px")
        ang = t.get("true_angle_error_deg")
        ttc = f"{t['time_to_converge_s']:.1f}" if t["time_to_converge_s"] is not None else "not reached"
        rows.append(f"| {summary['scenario']} | {t['id']} | {lr_cell(true['mean'] if true else None)} "
                    f"| {lr_cell(true['max'] if true else None)} | {lr_cell(t['final_error_px'])} "
                    f"| {lr_cell(t['final_error_pct'], '.1f')} | {lr_cell(ang['mean'] if ang else None, '.1f')} "
                    f"| {ttc} |")
    return rows


TABLE_HEADER = [
    "| scenario | target | TRUE error mean L / R [px] | TRUE max L / R [px] | measured at arrival L / R [px] "
    "| measured % of start L / R | TRUE angle L / R [deg] | time [s] |",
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
        f"TRUE: from sim truth, the true fingertip-centre pixel against the click over the {HOLD_S:g} s "
        "hold after arrival (shorter when the next target starts first). Measured: what the service saw on "
        "the frame its stopping rule fired.",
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
