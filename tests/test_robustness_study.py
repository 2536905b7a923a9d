"""`qpservo eval --study robustness`: where each method breaks, from the rows (unit), and the
CI-sized study end to end (real router, sim, service), whose claim could fail: stereo IBVS
reaches within 2 px (true, over the hold) at 5 cm / 10 deg of extrinsic error and 100 ms of
image delay, in lockstep and in real time, while PBVS does not survive the extrinsic error."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from qpservo_clients.cli import main
from qpservo_clients.robustness_study import breaking_point, plan


def _row(axis: str, level: float, success: bool, method: str = "qp", mode: str = "lockstep") -> dict[str, Any]:
    return {"axis": axis, "level": level, "method": method, "mode": mode, "success": success}


def test_the_breaking_point_is_the_first_failed_level_and_the_ideal_counts() -> None:
    rows = [_row("ideal", 0.0, True), _row("focal", 0.03, True), _row("focal", 0.06, False),
            _row("focal", 0.1, True), _row("noise", 2.0, True)]
    assert breaking_point(rows, "focal", "qp", "lockstep") == "0.06"
    assert breaking_point(rows, "noise", "qp", "lockstep") == "ok to 2"
    assert breaking_point([_row("ideal", 0.0, False), _row("focal", 0.03, True)], "focal", "qp",
                          "lockstep") == "0 (ideal)"
    assert breaking_point(rows, "focal", "pbvs", "lockstep") == "-"


def test_the_quick_plan_is_ci_sized_and_the_full_one_covers_every_axis() -> None:
    assert len(plan(True)) <= 12
    full = plan(False)
    assert {a for a, *_ in full} >= {"extrinsic", "focal", "principal", "distortion", "joint_offset", "link_length",
                                    "image_noise", "image_delay", "frame_drop"}
    assert {(m, mode) for _, _, m, mode in full} == {(m, mode) for m in ("qp", "pinv", "pbvs")
                                                    for mode in ("lockstep", "realtime")}


@pytest.mark.slow
def test_quick_study_ibvs_survives_what_pbvs_does_not(tmp_path: Path) -> None:
    main(["eval", "--study", "robustness", "--quick", "--out", str(tmp_path)])
    out = tmp_path / "robustness"
    rows = json.loads((out / "robustness.json").read_text())["rows"]
    assert len(rows) == len(plan(True))
    qp = [r for r in rows if r["method"] == "qp"]
    assert all(r["success"] for r in qp), [(r["axis"], r["mode"], r["failures"]) for r in qp if not r["success"]]
    pbvs = {r["axis"]: r for r in rows if r["method"] == "pbvs"}
    assert pbvs["ideal"]["success"] and not pbvs["extrinsic"]["success"]
    for name in ("extrinsic", "image_delay"):
        assert (out / f"robustness_{name}.png").stat().st_size > 10_000
    assert "Where each method breaks" in (out / "robustness.md").read_text()
