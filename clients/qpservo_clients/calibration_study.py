"""Calibration-error study (Hager 1995, relied on but not measured by the seed paper).

The sim publishes camera poses off by exactly `mm` and `deg` (`--calib-error-mm/-deg`,
random directions drawn from `--seed`) while rendering with the true cameras. The same
free-space reach (a point `REACH_LIFT_M` above the ball, no grasp) is run with:

    qp    stereo IBVS, the constrained QP (the product)
    pinv  the paper's law, Eq. 8: qdot = -(alpha/dt) J^# e, J^# damped least squares, no
          image limits (clipped to the joint box like every law)
    pbvs  triangulate the clicks with the believed (wrong) cameras, servo the model TCP there

Measured from `sim/truth` (evaluation side only) once the method stops:
    tcp_error_mm  |p_tcp - X_click| [mm], X_click = the clicks triangulated with the TRUE
                  cameras (the point the click was made for; click noise excluded)
    marker_error_mm  |p_tcp - (marker + lift)| [mm] (click noise included)
and from the service's status: the final measured image error per camera [px].
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from qpservo.camera import PinholeCamera
from qpservo.control.triangulation import triangulate_world
from qpservo.messages import ServiceStatus
from qpservo_clients.evaluation import JointLimits, run_trial
from qpservo_clients.scenarios import Scenario, Step
from qpservo_clients.scripted import true_cameras

REACH_LIFT_M = 0.10
REACH = Scenario("calibration-reach", "panda", "ball-1", (Step("ball", lift_m=REACH_LIFT_M, label="reach"),),
                 "calibration study")
METHODS: dict[str, str] = {"qp": "stereo IBVS (QP)", "pinv": "damped pseudo-inverse, Eq. 8", "pbvs": "PBVS baseline"}
FULL_LEVELS: tuple[tuple[float, float], ...] = ((0.0, 0.0), (10.0, 1.0), (20.0, 2.0), (50.0, 5.0))
QUICK_LEVELS: tuple[tuple[float, float], ...] = ((0.0, 0.0), (20.0, 2.0))
IBVS_MAX_ERROR_MM = 5.0
"""The issue's claim: stereo IBVS stays within this at 2 cm / 2 deg of calibration error."""


def write_method_config(mode: str, out_dir: Path) -> Path:
    """A `qpservo serve --config` TOML selecting controller `mode`."""
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{mode}.toml"
    path.write_text(f'[controller]\nmode = "{mode}"\n')
    return path


def reach_errors(summary: dict[str, Any], cameras: tuple[PinholeCamera, PinholeCamera],
                 truth_end_tcp: list[float], marker_goal: np.ndarray) -> dict[str, Any]:
    """3-D and pixel errors of one finished reach."""
    target = summary["targets"][0]
    goal = triangulate_world(cameras, target["click_left"], target["click_right"])  # the TRUE cameras
    tcp = np.asarray(truth_end_tcp)
    return {
        "tcp_error_mm": float(np.linalg.norm(tcp - goal) * 1e3),
        "marker_error_mm": float(np.linalg.norm(tcp - marker_goal) * 1e3),
        "final_error_px": target.get("final_error_px"),
        "final_state": target.get("final_state"),
        "reached": target["reached"],
    }


def run_study(out_dir: Path, levels: tuple[tuple[float, float], ...], seeds: list[int],
              on_status: Callable[[str, ServiceStatus], None] | None = None,
              on_done: Callable[[dict[str, Any]], None] | None = None) -> list[dict[str, Any]]:
    """Every (level, seed, method); returns one row per run."""
    cameras = true_cameras(REACH.scene)
    limits = JointLimits.of_scene(REACH.scene)
    configs = {mode: write_method_config(mode, out_dir / "configs") for mode in METHODS}
    rows = []
    for mm, deg in levels:
        for seed in seeds:
            for mode in METHODS:
                label = f"calib {mm:g} mm/{deg:g} deg s{seed} {mode}"
                progress = (lambda s, label=label: on_status(label, s)) if on_status is not None else None
                folder = out_dir / "calibration" / f"{mm:g}mm-{deg:g}deg-s{seed}-{mode}"
                sim_args = ("--calib-error-mm", str(mm), "--calib-error-deg", str(deg))
                summary = run_trial(REACH, seed, folder, limits, progress=progress, timeout_s=120.0,
                                    sim_args=sim_args, serve_args=("--config", str(configs[mode])))
                marker = np.asarray(summary["targets"][0].get("goal_world", [np.nan] * 3))
                row = {"method": mode, "calib_error_mm": mm, "calib_error_deg": deg, "seed": seed,
                       "folder": str(folder), "wall_s": summary["wall_s"],
                       "joint_margin_rad": summary["joint_margin_rad"], "failure": summary["failure"],
                       **reach_errors(summary, cameras, summary["tcp_end_world"], marker)}
                rows.append(row)
                if on_done is not None:
                    on_done(row)
    return rows


def aggregate(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (method, level): mean and max of the 3-D error [mm] and of the worst camera's pixel error."""
    out = []
    keys = sorted({(r["calib_error_mm"], r["calib_error_deg"]) for r in rows})
    for mode in METHODS:
        for mm, deg in keys:
            mine = [r for r in rows if r["method"] == mode and (r["calib_error_mm"], r["calib_error_deg"]) == (mm, deg)]
            if not mine:
                continue
            e3 = np.array([r["tcp_error_mm"] for r in mine])
            px = np.array([max(r["final_error_px"]) if r["final_error_px"] else np.nan for r in mine])
            out.append({"method": mode, "calib_error_mm": mm, "calib_error_deg": deg, "n": len(mine),
                        "tcp_error_mm_mean": float(e3.mean()), "tcp_error_mm_max": float(e3.max()),
                        "final_px_mean": float(np.nanmean(px)) if np.isfinite(px).any() else None,
                        "final_px_max": float(np.nanmax(px)) if np.isfinite(px).any() else None,
                        "reached": sum(bool(r["reached"]) for r in mine)})
    return out


def markdown_table(agg: list[dict[str, Any]]) -> list[str]:
    lines = ["| method | calibration error | runs (reached) | 3-D TCP error mean / max [mm] "
             "| final image error mean / max [px] |", "|---|---|---|---|---|"]
    for a in agg:
        px = (f"{a['final_px_mean']:.2f} / {a['final_px_max']:.2f}" if a["final_px_mean"] is not None else "-")
        lines.append(f"| {METHODS[a['method']]} | {a['calib_error_mm'] / 10:g} cm, {a['calib_error_deg']:g} deg "
                     f"| {a['n']} ({a['reached']}) | {a['tcp_error_mm_mean']:.1f} / {a['tcp_error_mm_max']:.1f} "
                     f"| {px} |")
    return lines


def plot(rows: list[dict[str, Any]], path: Path) -> None:
    """3-D TCP error and final image error against the calibration error, one line per method."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    levels = sorted({(r["calib_error_mm"], r["calib_error_deg"]) for r in rows})
    x_of = {lv: i for i, lv in enumerate(levels)}
    styles = {"qp": ("tab:blue", "o"), "pinv": ("tab:orange", "s"), "pbvs": ("tab:red", "^")}
    for mode, name in METHODS.items():
        mine = [r for r in rows if r["method"] == mode]
        if not mine:
            continue
        color, marker = styles[mode]
        for ax, key in zip(axes, ("tcp_error_mm", "px"), strict=True):
            xs = np.array([x_of[(r["calib_error_mm"], r["calib_error_deg"])] for r in mine], float)
            ys = np.array([r[key] if key != "px" else (max(r["final_error_px"]) if r["final_error_px"] else np.nan)
                           for r in mine])
            jitter = {"qp": -0.08, "pinv": 0.0, "pbvs": 0.08}[mode]
            reached = np.array([bool(r["reached"]) for r in mine])
            ax.scatter(xs[reached] + jitter, ys[reached], color=color, marker=marker, alpha=0.6, s=22)
            ax.scatter(xs[~reached] + jitter, ys[~reached], facecolors="none", edgecolors=color, marker=marker,
                       s=40, lw=1.2)
            means = [np.nanmean(ys[xs == i]) for i in range(len(levels)) if (xs == i).any()]
            ax.plot([i + jitter for i in range(len(levels)) if (xs == i).any()], means, color=color,
                    marker=marker, label=name, lw=1.6)
    labels = [f"{mm / 10:g} cm\n{deg:g} deg" for mm, deg in levels]
    for ax in axes:
        ax.set_xticks(range(len(levels)), labels)
        ax.set_xlabel("extrinsic calibration error of the camera model the controller believes")
        ax.grid(alpha=0.3)
    axes[0].axhline(IBVS_MAX_ERROR_MM, color="0.4", ls="--", lw=0.9)
    axes[0].text(0.0, IBVS_MAX_ERROR_MM, " 5 mm", va="bottom", fontsize=8, color="0.3")
    axes[0].set_ylabel("final 3-D TCP error vs the clicked point [mm]")
    axes[0].set_yscale("symlog", linthresh=5.0)
    axes[1].set_ylabel("final image error, worse camera [px]")
    axes[1].set_yscale("symlog", linthresh=2.0)
    for ax in axes:
        ax.set_ylim(bottom=0.0)
    axes[0].legend(fontsize=8)
    fig.suptitle("Calibration-error study: reach a point 10 cm above the ball "
                 "(lines: means; filled: converged, hollow: halted)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
