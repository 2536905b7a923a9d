"""Robustness study (`qpservo eval --study robustness [--quick]`): where each method breaks.

The paper's claim: the loop closes on pixels, so model and calibration errors bend the path
but do not move the end point. Each run is the calibration study's free-space reach (a
point 10 cm above the ball, `calibration_study.REACH`, with a 1 s hold) in a world perturbed
along ONE axis (`qpservo sim --perturb`, the draws from the run's seed), with one method
(`[controller] mode`: `qp` stereo IBVS, `pbvs`, `pinv` whatever law that name runs), the sim
in lockstep or in real time. Measured from sim truth (`evaluation.run_trial`):

    success          reached, finished, TRUE error mean over the hold <= 2 px in both
                     images, and the joint margin kept (`evaluation.required_margin_rad`)
    true_error_px    the worse image's mean TRUE error over the hold [px]
    time_to_converge the click to arrival [s of sim time]
    limits           the joint margin kept (the run's `check_trial` says nothing else failed)

A method breaks on an axis at the smallest level at which a run fails. Level 0 (the ideal
world) is run once per method, mode and seed and shared by every axis. Stereo IBVS also
runs at the `beyond` levels of each axis (past the issue's ranges), to find where it breaks.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from qpservo_clients.calibration_study import METHODS, REACH, write_method_config
from qpservo_clients.evaluation import MAX_SSE_PX, JointLimits, run_trial

STUDY_REACH = dataclasses.replace(REACH, name="robustness-reach", paper="robustness study", hold_s=1.0)
MODES = ("lockstep", "realtime")


@dataclass(frozen=True)
class Axis:
    """One perturbation axis: its levels (> 0; 0 is the shared ideal run) in `unit`, the
    levels beyond them only stereo IBVS runs at, and the `--perturb` tables of a level."""

    name: str
    title: str
    unit: str
    levels: tuple[float, ...]
    beyond: tuple[float, ...]
    section: str
    keys: tuple[tuple[str, float], ...]
    """(key, factor): `[section] key = factor * level`."""

    def tables(self, level: float) -> dict[str, dict[str, float]]:
        return {self.section: {key: factor * level for key, factor in self.keys}}


AXES: tuple[Axis, ...] = (
    Axis("extrinsic", "extrinsic calibration (cm, and twice as many deg)", "cm", (1.0, 2.5, 5.0), (10.0, 20.0),
         "cameras", (("position_error_m", 0.01), ("rotation_error_deg", 2.0))),
    Axis("focal", "focal length error (fraction, N(0, sigma))", "", (0.03, 0.06, 0.10), (0.2, 0.4),
         "cameras", (("focal_error_frac", 1.0),)),
    Axis("principal", "principal point error", "px", (5.0, 10.0, 20.0), (50.0, 100.0),
         "cameras", (("principal_error_px", 1.0),)),
    Axis("distortion", "unannounced radial distortion k1", "", (0.05, 0.1, 0.2), (0.5, 1.0),
         "cameras", (("distortion_k1", 1.0),)),
    Axis("joint_offset", "encoder zero offsets (N(0, sigma))", "rad", (0.01, 0.02, 0.05), (0.1, 0.2),
         "kinematics", (("joint_offset_rad", 1.0),)),
    Axis("link_length", "link length errors (N(0, sigma))", "m", (0.002, 0.005, 0.01), (0.02, 0.05),
         "kinematics", (("link_length_error_m", 1.0),)),
    Axis("image_noise", "image noise (std, 0-255)", "", (2.0, 4.0, 8.0), (16.0, 32.0),
         "images", (("noise_std", 1.0),)),
    Axis("image_delay", "image delay", "s", (0.033, 0.066, 0.1), (0.2, 0.4),
         "transport", (("image_delay_s", 1.0),)),
    Axis("frame_drop", "dropped frame pairs (fraction)", "", (0.05, 0.1, 0.2), (0.4, 0.6),
         "transport", (("frame_drop", 1.0),)),
)
QUICK = {"extrinsic": (5.0,), "image_delay": (0.1,)}
"""`--quick`: the top level of two axes; every method in lockstep, stereo IBVS in real time too."""


def _toml(tables: dict[str, dict[str, float]]) -> str:
    return "".join(f"[{section}]\n" + "".join(f"{k} = {v!r}\n" for k, v in keys.items())
                   for section, keys in tables.items())


def plan(quick: bool) -> list[tuple[str, float, str, str]]:
    """Every (axis, level, method, mode) to run; axis `ideal` level 0 is the shared baseline."""
    axes = [(a, QUICK[a.name]) for a in AXES if a.name in QUICK] if quick else [(a, a.levels) for a in AXES]
    configs = [("ideal", 0.0), *((a.name, lv) for a, levels in axes for lv in levels)]
    runs = []
    for mode in MODES:
        for method in METHODS:
            if quick and mode == "realtime" and method != "qp":
                continue
            runs += [(axis, level, method, mode) for axis, level in configs]
            if method == "qp" and not quick:
                runs += [(a.name, level, method, mode) for a in AXES for level in a.beyond]
    return runs


def run_study(out_dir: Path, runs: list[tuple[str, float, str, str]], seeds: list[int],
              on_done: Callable[[dict[str, Any]], None] | None = None) -> list[dict[str, Any]]:
    """Every run of `runs` (`plan`) for every seed; returns one row per run."""
    limits = JointLimits.of_scene(STUDY_REACH.scene)
    configs = {m: write_method_config(m, out_dir / "configs") for m in METHODS}
    axes = {a.name: a for a in AXES}
    rows = []
    for seed in seeds:
        for axis, level, method, mode in runs:
            name = f"{axis}-{level:g}"
            world = out_dir / "worlds" / f"{name}.toml"
            world.parent.mkdir(parents=True, exist_ok=True)
            world.write_text(_toml(axes[axis].tables(level)) if axis in axes else "")
            folder = out_dir / "runs" / f"{name}-{method}-{mode}-s{seed}"
            summary = run_trial(STUDY_REACH, seed, folder, limits, timeout_s=90.0, lockstep=mode == "lockstep",
                                sim_args=("--perturb", str(world)), serve_args=("--config", str(configs[method])))
            rows.append(_row(summary, axis, level, method, mode, seed))
            if on_done is not None:
                on_done(rows[-1])
    return rows


def _row(summary: dict[str, Any], axis: str, level: float, method: str, mode: str, seed: int) -> dict[str, Any]:
    target = summary["targets"][0]
    true = target.get("true_error_px")
    margin, required = summary.get("joint_margin_rad"), summary.get("required_margin_rad")
    limits_ok = margin is not None and required is not None and margin >= required
    true_px = max(true["mean"]) if true else None
    return {"axis": axis, "level": level, "method": method, "mode": mode, "seed": seed,
            "reached": bool(target["reached"]), "finished": bool(summary["finished"]),
            "true_error_px": true_px, "time_to_converge_s": target.get("time_to_converge_s"),
            "joint_margin_rad": margin, "limits_respected": limits_ok, "failures": summary["failures"],
            "success": bool(target["reached"] and summary["finished"] and true_px is not None
                            and true_px <= MAX_SSE_PX and limits_ok),
            "folder": summary["folder"]}


def _series(rows: list[dict[str, Any]], axis: str, method: str, mode: str) -> list[list[dict[str, Any]]]:
    """Rows of one method and mode along `axis`, grouped by level (the ideal runs first)."""
    mine = [r for r in rows if r["method"] == method and r["mode"] == mode and r["axis"] in ("ideal", axis)]
    levels = sorted({r["level"] for r in mine})
    return [[r for r in mine if r["level"] == lv] for lv in levels]


def breaking_point(rows: list[dict[str, Any]], axis: str, method: str, mode: str) -> str:
    """The smallest level with a failed run, `ok to L` (the top level run) or `-` (not run)."""
    groups = _series(rows, axis, method, mode)
    if len(groups) <= 1 and not any(g and g[0]["axis"] == axis for g in groups):
        return "-"
    for group in groups:
        if not all(r["success"] for r in group):
            return f"{group[0]['level']:g}" + ("" if group[0]["axis"] == axis else " (ideal)")
    return f"ok to {groups[-1][0]['level']:g}"


def breaking_table(rows: list[dict[str, Any]]) -> list[str]:
    """Markdown: per axis, each method's breaking level in each mode."""
    cols = [(m, mode) for mode in MODES for m in METHODS if any(r["method"] == m and r["mode"] == mode for r in rows)]
    lines = ["| axis | unit | " + " | ".join(f"{METHODS[m]}, {mode}" for m, mode in cols) + " |",
             "|---|---|" + "---|" * len(cols)]
    for axis in AXES:
        if not any(r["axis"] == axis.name for r in rows):
            continue
        cells = [breaking_point(rows, axis.name, m, mode) for m, mode in cols]
        lines.append(f"| {axis.name} | {axis.unit or '-'} | " + " | ".join(cells) + " |")
    return lines


def run_table(rows: list[dict[str, Any]]) -> list[str]:
    """Markdown: every run."""
    lines = ["| axis | level | method | mode | seed | success | true error [px] | time [s] | joint margin [rad] "
             "| failures |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        err = f"{r['true_error_px']:.2f}" if r["true_error_px"] is not None else "-"
        ttc = f"{r['time_to_converge_s']:.2f}" if r["time_to_converge_s"] is not None else "-"
        margin = f"{r['joint_margin_rad']:.3f}" if r["joint_margin_rad"] is not None else "-"
        lines.append(f"| {r['axis']} | {r['level']:g} | {r['method']} | {r['mode']} | {r['seed']} "
                     f"| {'yes' if r['success'] else '**no**'} | {err} | {ttc} | {margin} "
                     f"| {'; '.join(r['failures'])} |")
    return lines


def plot_axis(rows: list[dict[str, Any]], axis: Axis, path: Path) -> None:
    """Success rate, true error and time to converge against the level; a line per method,
    solid in lockstep, dashed in real time."""
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.0))
    colors = {"qp": "tab:blue", "pinv": "tab:orange", "pbvs": "tab:red"}
    for mode, style in zip(MODES, ("-", "--"), strict=True):
        for method, name in METHODS.items():
            groups = [g for g in _series(rows, axis.name, method, mode) if g]
            if len(groups) < 2:
                continue
            x = [g[0]["level"] for g in groups]
            success = [100.0 * np.mean([r["success"] for r in g]) for g in groups]
            err = [np.mean([r["true_error_px"] for r in g]) if all(r["true_error_px"] is not None for r in g)
                   else np.nan for g in groups]
            ttc = [np.mean([r["time_to_converge_s"] for r in g]) if all(r["time_to_converge_s"] is not None
                                                                         for r in g) else np.nan for g in groups]
            for ax, y in zip(axes, (success, err, ttc), strict=True):
                ax.plot(x, y, style, marker="o", color=colors[method], label=f"{name}, {mode}")
    axes[0].set_ylabel("success [%]")
    axes[0].set_ylim(-5, 105)
    axes[1].set_ylabel("TRUE error over the hold, worse image [px]\n(runs that never arrived: none)")
    axes[1].set_yscale("log")
    axes[1].axhline(MAX_SSE_PX, color="0.4", lw=0.9, ls=":")
    axes[2].set_ylabel("time to converge [s]")
    for ax in axes:
        ax.set_xlabel(f"{axis.title}" + (f" [{axis.unit}]" if axis.unit else ""))
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"Robustness: {axis.title} (reach 10 cm above the ball; one perturbation axis at a time)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_report(out_dir: Path, rows: list[dict[str, Any]], quick: bool) -> Path:
    """`out_dir/robustness.json`, a figure per axis and `out_dir/robustness.md`."""
    (out_dir / "robustness.json").write_text(json.dumps({"quick": quick, "rows": rows}, indent=2))
    figures = []
    for axis in AXES:
        if any(r["axis"] == axis.name for r in rows):
            plot_axis(rows, axis, out_dir / f"robustness_{axis.name}.png")
            figures.append(f"robustness_{axis.name}.png")
    lines = ["# Robustness study: stereo IBVS vs PBVS vs pinv, one perturbation axis at a time", "",
             "Each run reaches a point 10 cm above the ball (no grasp) in a world perturbed along one axis "
             "(`qpservo sim --perturb`, draws from the seed); success = reached, TRUE error mean over the 1 s hold "
             f"<= {MAX_SSE_PX:g} px in both images (sim truth), joint margin kept. A method breaks at the smallest "
             "level with a failed run.", "", "## Where each method breaks", "", *breaking_table(rows), "",
             "## Figures", "", *(f"![{f}]({f})" for f in figures), "", "## Every run", "", *run_table(rows), ""]
    path = out_dir / "robustness.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def run_cli(out: Path, quick: bool, seeds: list[int]) -> int:
    """`qpservo eval --study robustness`: run, report, print the breaking table; 0 when stereo
    IBVS succeeded in the ideal world in every mode."""
    out_dir = out / "robustness"
    out_dir.mkdir(parents=True, exist_ok=True)
    total = len(plan(quick)) * len(seeds)

    def done(row: dict[str, Any]) -> None:
        err = f"{row['true_error_px']:.2f} px" if row["true_error_px"] is not None else "-"
        print(f"[{len(rows_seen) + 1}/{total}] {row['axis']} {row['level']:g} {row['method']} {row['mode']} "
              f"s{row['seed']}: {'ok' if row['success'] else 'FAIL'} {err}", file=sys.stderr, flush=True)
        rows_seen.append(row)

    rows_seen: list[dict[str, Any]] = []
    rows = run_study(out_dir, plan(quick), seeds, on_done=done)
    report = write_report(out_dir, rows, quick)
    print("\n".join(breaking_table(rows)))
    print(f"report: {report}")
    ideal = [r for r in rows if r["axis"] == "ideal" and r["method"] == "qp"]
    return 0 if ideal and all(r["success"] for r in ideal) else 1
