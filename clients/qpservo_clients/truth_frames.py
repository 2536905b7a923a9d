"""The run's `sim/truth`, frame by frame, and the true image error over the hold after arrival.

Evaluation side only (the service never sees the truth). Per frame `seq`: its sim
`stamp` [s], every reported joint `q` [rad], the TCP in the world [m], each object's
`pos` [m], and, where both cameras see them, the true pixels (through the TRUE cameras,
lens included) of the fingertips `tips` (side, tip, uv), the TCP and each object's marker.

The true error of a target over its hold (INTERFACE.md section 6), per image,

    e_true(t) = | mean(tips_px(t)) - r(t) |,   t in [t_arrival, t_arrival + hold_s],

the true fingertip-centre pixel (paper Eq. 9 without perception) against the reference
`r`: the clicked pixel (cameras fixed in the world), or, for cameras riding on the robot,
the object's true marker pixel plus the click's offset from it (the click rides with
what was clicked). The hold ends early when the service moves on to another target.
The measured error is the service's own over the same frames.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from qpservo.camera import SIDES
from qpservo.control.features import wrap_line_angle
from qpservo.messages import ServiceStatus

REACHED_STATES = ("converged", "grasping")


@dataclass(frozen=True)
class TruthFrame:
    """One `sim/truth` sample, reduced (module docstring); pixel fields None when a point
    is behind a camera."""

    seq: int
    stamp: float
    q: list[float]
    tcp_world: list[float]
    object_pos: dict[str, list[float]]
    tips: np.ndarray | None
    tcp: np.ndarray | None
    markers: dict[str, np.ndarray]


def _px(entry: dict[str, list[float]]) -> np.ndarray | None:
    return np.array([entry[s] for s in SIDES], float) if all(s in entry for s in SIDES) else None


class TruthFrames:
    """Every `sim/truth` of a run, by `seq` (thread-safe; call it with each truth dict)."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self._frames: dict[int, TruthFrame] = {}

    def __call__(self, truth: dict[str, Any]) -> None:
        tips = truth["fingertips"]
        tip_px = [p for t in tips.values() if (p := _px(t["px"])) is not None]
        markers = {n: m for n, o in truth["objects"].items() if (m := _px(o["marker_px"])) is not None}
        frame = TruthFrame(
            seq=int(truth["seq"]), stamp=float(truth["stamp"]), q=list(truth["q"]),
            tcp_world=list(truth["tcp_world"]), object_pos={n: o["pos"] for n, o in truth["objects"].items()},
            tips=np.stack(tip_px, axis=1) if tip_px and len(tip_px) == len(tips) else None,
            tcp=_px(truth["tcp_px"]), markers=markers)
        with self.lock:
            self._frames[frame.seq] = frame

    def all(self) -> list[TruthFrame]:
        with self.lock:
            return [f for _, f in sorted(self._frames.items())]

    def between(self, t0: float, t1: float) -> list[TruthFrame]:
        """Frames with stamp in [t0, t1] [s], in order."""
        return [f for f in self.all() if t0 - 1e-9 <= f.stamp <= t1 + 1e-9]

    def at(self, t: float) -> TruthFrame | None:
        """The last frame at or before sim time `t` (the first one if none; None when empty)."""
        frames = self.all()
        before = [f for f in frames if f.stamp <= t + 1e-9]
        return before[-1] if before else (frames[0] if frames else None)


def stats(values: np.ndarray) -> dict[str, list[float]]:
    """Mean, std and max over the first axis (frames), per image."""
    return {"mean": values.mean(axis=0).tolist(), "std": values.std(axis=0).tolist(),
            "max": values.max(axis=0).tolist()}


def hold_window(statuses: Sequence[ServiceStatus], target_id: str, hold_s: float) -> tuple[float, float] | None:
    """(arrival, end) of `target_id`'s hold [s of sim time] (None: not reached): from the
    first status that reached it to its last status still holding it (converged or
    grasping), at most `hold_s`. A target with another queued behind it is held only on its
    arrival frame (or while the hand grasps): the service starts the next one at once, and
    the first status naming the next may come a frame or two after the arm set off."""
    stamped = [(float(s.frame_stamp), s) for s in statuses if s.frame_stamp is not None]
    held = [t for t, s in stamped if s.target_id == target_id and s.state in REACHED_STATES and s.error]
    if not held:
        return None
    t0 = min(held)
    later = [t for t, s in stamped if t > t0 and s.target_id not in (None, target_id)]
    held_until = max(t for t in held if not later or t < min(later))
    return t0, min(t0 + hold_s, held_until if later else t0 + hold_s)


def true_hold_error(frames: Sequence[TruthFrame], reference: np.ndarray | None = None,
                    marker: str | None = None, offset: np.ndarray | None = None) -> np.ndarray:
    """e_true (frames, side) [px] over `frames` with the true tips: against the fixed pixels
    `reference` (side, uv), or against `marker`'s true pixels plus `offset` (side, uv)."""
    errors = []
    for f in frames:
        if f.tips is None:
            continue
        if reference is not None:
            r = reference
        elif marker is not None and offset is not None and marker in f.markers:
            r = f.markers[marker] + offset
        else:
            continue
        errors.append(np.linalg.norm(f.tips.mean(axis=1) - r, axis=1))
    return np.array(errors, float).reshape(-1, len(SIDES))


def per_camera_errors(error: Sequence[float]) -> tuple[list[float], list[float | None]]:
    """Point error norms [px] and angle errors [deg] (None without angles) per camera of a
    status `error` (4 entries, or 6 with the angles)."""
    per = 3 if len(error) == 6 else 2
    norms = [float(np.hypot(error[i * per], error[i * per + 1])) for i in range(len(SIDES))]
    angles: list[float | None] = [error[i * 3 + 2] if per == 3 else None for i in range(len(SIDES))]
    return norms, angles


def measured_hold_error(statuses: Sequence[ServiceStatus], target_id: str, t0: float, t1: float) -> np.ndarray:
    """The service's own image error norms (frames, side) [px] of `target_id` in [t0, t1]."""
    rows = [per_camera_errors(s.error)[0] for s in statuses
            if s.target_id == target_id and s.error and s.frame_stamp is not None
            and t0 - 1e-9 <= s.frame_stamp <= t1 + 1e-9]
    return np.array(rows, float).reshape(-1, len(SIDES))


def true_angle_error_deg(frames: Sequence[TruthFrame], target_deg: float) -> np.ndarray:
    """(frames, side): the TRUE in-image finger-line angle minus `target_deg`, modulo 180
    in [-90, 90) [deg] (frames without the tips in view left out)."""
    tips = np.array([f.tips for f in frames if f.tips is not None], float).reshape(-1, len(SIDES), 2, 2)
    d = tips[:, :, 1] - tips[:, :, 0]
    return np.asarray(np.degrees(wrap_line_angle(np.arctan2(d[..., 1], d[..., 0]) - np.radians(target_deg))))
