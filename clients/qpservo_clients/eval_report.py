"""`qpservo eval`'s report.md: the paper's Tables I-IV side by side with ours, the figures,
the calibration study table and plot, and every threshold check, as measured.

Ours per paper row: mean (max) over the trials (click-noise seeds) of the TRUE error of the
matching target (sim truth, mean over the hold after arrival), per image, and that error as
% of the measured starting error. The service's measured error at arrival (its stopping
rule) is in the trial table, labelled as measured.
"""

from __future__ import annotations

import itertools
import os
from pathlib import Path
from typing import Any

import numpy as np

from qpservo_clients.calibration_study import IBVS_MAX_ERROR_MM, METHODS, aggregate, markdown_table
from qpservo_clients.paper_reference import PAPER_ROWS, TABLE_TITLES, PaperRow
from qpservo_clients.report import lr_cell


def _ours(row: PaperRow, trials: list[dict[str, Any]]) -> tuple[str, str, str, str, int]:
    """(left, right, left %, right %, n) for `row` from the trials of its scenario."""
    values = []
    for trial in trials:
        if trial["scenario"] != row.scenario:
            continue
        for t in trial["targets"]:
            if t["label"] != row.target_label or "final_error_px" not in t:
                continue
            true = t.get("true_error_px") if row.unit == "px" else t.get("true_angle_error_deg")
            if true is None:
                continue
            final = true["mean"]
            start = t["start_error_px"] if row.unit == "px" else [abs(a) for a in t["start_angle_error_deg"]]
            values.append([*final, *(100.0 * f / s if s > 0 else np.nan for f, s in zip(final, start, strict=True))])
    if not values:
        return "-", "-", "-", "-", 0
    v = np.array(values, dtype=float)
    mean, worst = np.nanmean(v, axis=0), np.nanmax(v, axis=0)
    cells = [f"{m:.2f} ({w:.2f})" for m, w in zip(mean[:2], worst[:2], strict=True)]
    cells += [f"{m:.1f}% ({w:.1f}%)" for m, w in zip(mean[2:], worst[2:], strict=True)]
    return cells[0], cells[1], cells[2], cells[3], len(values)


def paper_tables(trials: list[dict[str, Any]]) -> list[str]:
    lines: list[str] = []
    for table, title in TABLE_TITLES.items():
        lines += [f"### {title}", "",
                  "| trial | paper left | paper right | paper left % | paper right % "
                  "| ours left | ours right | ours left % | ours right % | n |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for row in (r for r in PAPER_ROWS if r.table == table):
            ol, orr, olp, orp, n = _ours(row, trials)
            lines.append(f"| {row.trial} | {row.left_sse:g} | {row.right_sse:g} | {row.left_pct:g}% | "
                         f"{row.right_pct:g}% | {ol} | {orr} | {olp} | {orp} | {n} |")
        lines.append("")
    return lines


def trial_table(trials: list[dict[str, Any]]) -> list[str]:
    lines = ["| trial | target | reached | TRUE mean L / R [px] | TRUE max L / R [px] | hold [s] "
             "| measured at arrival L / R [px] | TRUE angle L / R [deg] | time [s] | TCP vs goal [mm] "
             "| min joint margin [rad] (joint) | grasp |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for trial in trials:
        grasp = trial.get("grasp")
        held = "-" if grasp is None else ("held" if grasp["held"] else "**not held**") + \
            f" (rose {grasp['rise_m'] * 100:.1f} cm)"
        for t in trial["targets"]:
            name = f"{trial['scenario']} s{trial['seed']}"
            if "final_error_px" not in t:
                lines.append(f"| {name} | {t['id']} | not started | | | | | | | | | |")
                continue
            true, ang = t.get("true_error_px"), t.get("true_angle_error_deg")
            ttc = f"{t['time_to_converge_s']:.2f}" if t["time_to_converge_s"] is not None else "-"
            tcp = f"{t['tcp_error_mm']:.1f}" if t.get("tcp_error_mm") is not None else "-"
            hold = f"{t['hold_s']:.2f}" if t.get("hold_s") is not None else "-"
            margin = (f"{t['joint_margin_rad']:.3f} ({t['joint_margin_joint']})"
                      if t.get("joint_margin_rad") is not None else "-")
            lines.append(f"| {name} | {t['id']} | {'yes' if t['reached'] else '**no**'} "
                         f"| {lr_cell(true['mean'] if true else None)} | {lr_cell(true['max'] if true else None)} "
                         f"| {hold} | {lr_cell(t['final_error_px'])} | {lr_cell(ang['mean'] if ang else None)} | {ttc} "
                         f"| {tcp} | {margin} | {held} |")
    return lines


def calibration_verdict(rows: list[dict[str, Any]]) -> list[str]:
    """The issue's claim, checked on the measured rows (stated either way)."""
    agg = aggregate(rows)
    lines = []
    at2 = [a for a in agg if a["method"] == "qp" and a["calib_error_mm"] == 20.0 and a["calib_error_deg"] == 2.0]
    if at2:
        worst = at2[0]["tcp_error_mm_max"]
        ok = worst <= IBVS_MAX_ERROR_MM
        lines.append(f"- Stereo IBVS at 2 cm / 2 deg: worst final 3-D TCP error {worst:.1f} mm "
                     f"({'within' if ok else '**exceeds**'} {IBVS_MAX_ERROR_MM:g} mm).")
    for mode in ("pbvs", "pinv"):
        means = [(a["calib_error_mm"], a["tcp_error_mm_mean"]) for a in agg if a["method"] == mode]
        if len(means) > 1:
            values = [m for _, m in sorted(means)]
            grows = all(b >= a for a, b in itertools.pairwise(values))
            lines.append(f"- {METHODS[mode]}: mean 3-D error {' -> '.join(f'{v:.1f}' for v in values)} mm "
                         f"over the error levels ({'grows with' if grows else 'does **not** grow monotonically with'}"
                         " the calibration error).")
    return lines


def write(out_dir: Path, trials: list[dict[str, Any]], study: list[dict[str, Any]], settings: dict[str, Any],
          figures: dict[str, list[str]]) -> Path:
    """Write `out_dir/report.md`; `figures` maps a trial folder to its PNGs (relative to out_dir)."""
    passed = sum(bool(t["passed"]) for t in trials)
    lines = [
        "# qpservo eval: the seed paper's Panda experiments (IV B-D) and a calibration-error study", "",
        f"Settings: {settings}. Every trial runs (settings: sim) through the real router, sim and service "
        "(`qpservo_clients.scripted.run_scenario`); clicks are the true marker projections plus click noise "
        "(sigma 0.7 px). Ours = the TRUE image error of that target (sim truth: true fingertip-centre pixel vs "
        "the click, mean over the 1 s hold after arrival or until the next target starts), per image: mean (max) "
        "over trials. The paper's numbers are its tracker's (measured).", "",
        f"**Paper trials passing every threshold (true error <= 2 px per image, <= 2 deg, grasp held, joint "
        f"margin kept): "
        f"{passed} / {len(trials)}.**",
        "",
    ]
    for t in trials:
        if not t["passed"]:
            lines.append(f"- {t['scenario']} s{t['seed']}: " + "; ".join(t["failures"]))
    lines += ["", "## The paper's tables and ours", "", *paper_tables(trials),
              "## Every trial", "", *trial_table(trials), "",
              "## Figures (paper Fig. 4, 6, 8 style; views at start and end of each target)", ""]
    for folder, pngs in figures.items():
        lines += [f"### {os.path.basename(folder)}", "", *(f"![{p}]({p})" for p in pngs), ""]
    if study:
        lines += ["## Calibration-error study", "",
                  "The camera model the controller believes is off by the stated extrinsic error (random "
                  "directions per seed, `qpservo sim --calib-error-mm/--calib-error-deg --seed`); the images are "
                  "rendered with the true cameras. Task: reach a point 10 cm above the ball (no grasp). 3-D error: "
                  "final TCP (sim truth) vs the clicked pixels triangulated with the true cameras.", "",
                  *markdown_table(aggregate(study)), "", *calibration_verdict(study), "",
                  "![calibration study](calibration_study.png)", ""]
        failed = [r for r in study if r["failure"]]
        if failed:
            lines += ["Runs that ended in a halt (the 3-D error is where the arm stopped):", ""]
            lines += [f"- {r['method']} {r['calib_error_mm']:g} mm / {r['calib_error_deg']:g} deg s{r['seed']}: "
                      f"{r['failure']}" for r in failed]
            lines.append("")
    path = out_dir / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path
