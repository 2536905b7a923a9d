"""Test helper: one Atlas walk-then-reach run through real processes over a real router.

`qpservo sim atlas --lockstep` and `qpservo serve --robot atlas` (its default config:
acceleration output, rolling-average joint filter, target tracking) run as subprocesses;
this side plays the user: it waits for the scripted walk to end (`sim/truth` body phase),
"clicks" the ball's marker (its true projection plus ~0.7 px of click noise) and watches
the status. Ground truth is read here, on the evaluation side only.

Error per image = |tcp_px - marker_px| through the TRUE cameras [px].
"""

from __future__ import annotations

import json
import threading
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import zenoh

from qpservo.launch import Stack
from qpservo.transport import make_config

SIDES = ("left", "right")
SETTLE_AFTER_WALK_S = 0.5
"""The user clicks this long after the walk ended (the sway is on by then) [s]."""


@dataclass
class AtlasRun:
    converged: bool
    converged_seq: int | None
    start_error_px: np.ndarray  # (2,) per image at the click
    final_error_px: np.ndarray  # (2,) per image at convergence
    hold_error_px: np.ndarray  # (frames, 2) per image over the hold after convergence
    lost_frames: int  # frames with state halted/feature_lost during the run
    states: list[str] = field(default_factory=list)
    q_history: list[list[float]] = field(default_factory=list)


def image_errors(truth: dict[str, Any], obj: str = "ball") -> np.ndarray:
    marker = truth["objects"][obj]["marker_px"]
    return np.array([np.linalg.norm(np.subtract(truth["tcp_px"][s], marker[s])) for s in SIDES])


def write_scene(base: str, arm_q: dict[str, float], out: Path) -> Path:
    """A copy of built-in scene `base` with the right arm starting at `arm_q` [rad]."""
    from qpservo_sim.scene import scene_path

    src = scene_path(base)
    text = src.read_text()
    data = tomllib.loads(text)
    joints = {**data["start"]["joints"], **arm_q}
    inline = ", ".join(f"{k} = {v!r}" for k, v in joints.items())
    lines = [f"joints = {{ {inline} }}" if line.startswith("joints = {") else line
             for line in text.splitlines()]
    # snippets resolve next to the scene first, then in sim/assets: keep names as they are
    out.write_text("\n".join(lines) + "\n")
    return out


def run_atlas(scene: str = "atlas-walk", seed: int = 0, tolerance_px: float = 1.0,
              hold_s: float = 1.0, timeout_s: float = 120.0, log_dir: Path | None = None) -> AtlasRun:
    """Walk, click, servo to convergence (or `timeout_s` of wall time), hold `hold_s`."""
    truths: dict[int, dict[str, Any]] = {}
    statuses: list[dict[str, Any]] = []
    cond = threading.Condition()

    def on_truth(sample: zenoh.Sample) -> None:
        t = json.loads(sample.payload.to_bytes())
        with cond:
            truths[int(t["seq"])] = t
            cond.notify_all()

    def on_status(sample: zenoh.Sample) -> None:
        with cond:
            statuses.append(json.loads(sample.payload.to_bytes()))
            cond.notify_all()

    def wait(pred: Any, what: str, limit_s: float) -> None:
        deadline = time.monotonic() + limit_s
        with cond:
            while not pred():
                if time.monotonic() > deadline:
                    raise TimeoutError(f"timed out waiting for {what}")
                cond.wait(0.2)

    with Stack(log_dir=log_dir) as stack:
        session = zenoh.open(make_config("client", connect=[stack.endpoint]))
        subs = [session.declare_subscriber("qpservo/atlas/sim/truth", on_truth),
                session.declare_subscriber("qpservo/atlas/status", on_status)]
        try:
            stack.start("serve", ["serve", "--robot", "atlas"])
            stack.start("sim", ["sim", "atlas", "--scene", scene, "--lockstep", "--seed", str(seed)])

            def latest() -> dict[str, Any] | None:
                return truths[max(truths)] if truths else None

            def walked() -> bool:
                t = latest()
                return t is not None and t["stamp"] >= t["body"]["walk_end_s"] + SETTLE_AFTER_WALK_S

            wait(walked, "the walk to end", timeout_s)
            with cond:
                truth = latest()
            assert truth is not None
            rng = np.random.default_rng(seed + 1000)
            marker = truth["objects"]["ball"]["marker_px"]
            click = {s: (np.asarray(marker[s]) + np.clip(rng.normal(0.0, 0.7, 2), -1.5, 1.5)).tolist()
                     for s in SIDES}
            start_error = image_errors(truth)
            session.put("qpservo/atlas/target", json.dumps(
                {"id": "ball", "left": click["left"], "right": click["right"], "tolerance_px": tolerance_px}))
            click_seq = int(truth["seq"])

            def converged() -> bool:
                return any(s["state"] == "converged" and s.get("target_id") in ("ball", None)
                           and (s.get("frame_seq") or 0) > click_seq for s in statuses)

            ok = True
            try:
                wait(converged, "convergence", timeout_s)
            except TimeoutError:
                ok = False
            with cond:
                conv = next((s for s in statuses if s["state"] == "converged"
                             and (s.get("frame_seq") or 0) > click_seq), None)
            conv_seq = int(conv["frame_seq"]) if conv else None
            hold_frames = round(hold_s * 30)
            if conv_seq is not None:
                wait(lambda: max(truths) >= conv_seq + hold_frames + 1, "the hold", 60.0)
            with cond:
                seqs = sorted(truths)
                final = image_errors(truths[conv_seq + 1]) if conv_seq is not None else np.full(2, np.nan)
                hold = (np.array([image_errors(truths[k]) for k in seqs
                                  if conv_seq + 1 <= k <= conv_seq + 1 + hold_frames])
                        if conv_seq is not None else np.zeros((0, 2)))
                lost = sum(1 for s in statuses if s.get("reason") == "feature_lost")
                q_hist = [truths[k]["q"][:7] for k in seqs if k >= click_seq]
                states = [s["state"] for s in statuses]
            stack.check_alive()
            return AtlasRun(ok, conv_seq, start_error, final, hold, lost, states, q_hist)
        finally:
            for sub in subs:
                sub.undeclare()
            session.close()
