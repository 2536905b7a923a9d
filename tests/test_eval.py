"""`qpservo eval --quick` end to end (real router, sim, service): the issue's thresholds.

One trial per paper scene must reach a TRUE error (sim truth, over the hold) <= 2 px per
image and <= 2 degrees with the grasp held and the configured joint margin kept; in the
calibration study stereo IBVS stays within 5 mm of the clicked point at 2 cm / 2 deg of
calibration error while the position-based baseline's error grows.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from qpservo.control.triangulation import triangulate_world
from qpservo_clients.cli import main
from qpservo_clients.evaluation import MAX_SSE_PX, PAPER_SCENARIOS, check_trial
from qpservo_clients.scripted import true_cameras


@pytest.fixture(scope="module")
def quick_eval(tmp_path_factory: pytest.TempPathFactory) -> tuple[int, dict[str, Any], Path]:
    out = tmp_path_factory.mktemp("eval")
    code = main(["eval", "--quick", "--out", str(out)])
    return code, json.loads((out / "results.json").read_text()), out


@pytest.mark.slow
def test_quick_eval_writes_the_report_and_every_figure(quick_eval: tuple[int, dict[str, Any], Path]) -> None:
    _, results, out = quick_eval
    assert {t["scenario"] for t in results["trials"]} == set(PAPER_SCENARIOS)
    report = (out / "report.md").read_text()
    for title in ("Table I", "Table II", "Table III", "Table IV", "Calibration-error study"):
        assert title in report
    assert (out / "calibration_study.png").stat().st_size > 10_000
    for trial in results["trials"]:
        folder = Path(trial["folder"])
        assert (folder / "error_over_time.png").is_file()
        assert any(folder.glob("*_start.png")) and any(folder.glob("*_end.png"))


@pytest.mark.slow
@pytest.mark.parametrize("scenario", PAPER_SCENARIOS)
def test_every_paper_trial_meets_the_thresholds(quick_eval: tuple[int, dict[str, Any], Path], scenario: str) -> None:
    _, results, _ = quick_eval
    trials = [t for t in results["trials"] if t["scenario"] == scenario]
    assert trials
    for trial in trials:
        assert check_trial(trial) == [], trial["failures"]
        for target in trial["targets"]:
            assert max(target["final_error_px"]) <= 2.0  # measured: the stopping rule
            assert max(target["true_error_px"]["mean"]) <= MAX_SSE_PX  # true, over the hold
            assert target["joint_margin_rad"] is not None
            assert target["joint_margin_rad"] >= trial["required_margin_rad"]  # the configured margin


@pytest.mark.slow
def test_calibration_study_ibvs_within_5_mm_and_pbvs_grows(quick_eval: tuple[int, dict[str, Any], Path]) -> None:
    _, results, _ = quick_eval
    rows = results["calibration_study"]

    def errors(method: str, mm: float) -> list[float]:
        return [r["tcp_error_mm"] for r in rows if r["method"] == method and r["calib_error_mm"] == mm]

    assert errors("qp", 20.0) and max(errors("qp", 20.0)) <= 5.0
    assert min(errors("pbvs", 20.0)) > max(errors("pbvs", 0.0))


def test_true_triangulation_recovers_a_point_from_its_true_pixels() -> None:
    """The study's yardstick: clicks at a point's true projections triangulate back to it."""
    cameras = true_cameras("ball-1")
    point = np.array([0.45, -0.05, 0.2])
    pixels = []
    for cam in cameras:
        R, p = cam.T_parent_cam[:3, :3], cam.T_parent_cam[:3, 3]
        pixels.append(cam.project(R.T @ (point - p)).tolist())
    assert np.allclose(triangulate_world(cameras, pixels[0], pixels[1]), point, atol=1e-6)


@pytest.mark.slow
def test_the_damped_eq_8_baseline_passes_a_paper_trial_served_with_its_config(tmp_path: Path) -> None:
    """`qpservo eval --config`: the pinv law (damped least squares) picks and lifts the ball of
    Table I trial 1; the undamped pseudo-inverse halted `unreachable` on its first target."""
    config = tmp_path / "pinv.toml"
    config.write_text('[controller]\nmode = "pinv"\nmin_fingertip_separation_ratio = 0.85\n')
    out = tmp_path / "eval"
    code = main(["eval", "--no-calibration", "--no-atlas", "--trials", "1", "--scenarios", "panda-ball",
                 "--config", str(config), "--out", str(out)])
    results = json.loads((out / "results.json").read_text())
    assert results["settings"]["config"] == str(config)
    [trial] = results["trials"]
    assert trial["passed"], trial["failures"]
    assert code == 0
    assert [t["reached"] for t in trial["targets"]] == [True, True, True]
