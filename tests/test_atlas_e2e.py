"""Atlas walk-then-reach, end to end (paper IV-E, Table V): router, `qpservo sim atlas
--lockstep` and `qpservo serve --robot atlas` as real processes, driven by the `atlas-walk`
scenario's scripted user (clicks the ball after the walk, through the true head cameras).
The service knows nothing of the walk or the sway; its head cameras give mono8, its joint
states are noisy and filtered. Errors are measured from the sim's truth
(qpservo_clients.atlas_eval): the true fingertip-midpoint pixel against the clicked point."""

from pathlib import Path

import numpy as np
import pytest

from qpservo_clients.atlas_eval import MAX_SSE_PX, run_atlas_trial

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def trial(tmp_path_factory: pytest.TempPathFactory) -> dict:
    out: Path = tmp_path_factory.mktemp("atlas-e2e")
    return run_atlas_trial(seed=0, out_dir=out)


def test_atlas_converges_after_the_walk_within_3px_despite_the_sway(trial: dict) -> None:
    m = trial["atlas"]
    assert m["reached"], trial["failures"]
    assert np.all(np.array(m["start_error_px"]) > 30.0)  # a real reach, not a start at the target
    assert m["hold_s"] >= 0.9  # the body keeps swaying while the arm follows the ball
    assert np.all(np.array(m["error_at_arrival_px"]) <= MAX_SSE_PX), m["error_at_arrival_px"]
    assert np.all(np.array(m["error_px"]["max"]) <= MAX_SSE_PX), m["error_px"]
    assert max(m["angle_error_deg"]["max"]) <= 2.0, m["angle_error_deg"]  # the finger line drawn with the click
    assert trial["passed"], trial["failures"]


def test_atlas_never_loses_the_gripper_nor_leaves_the_joint_ranges(trial: dict) -> None:
    m = trial["atlas"]
    assert m["frames"] >= 60
    assert m["in_view"] and m["feature_lost_frames"] == 0
    assert m["joint_margin_rad"] >= m["required_margin_rad"]  # the configured margin (true q)
