"""Atlas from random starting arm configurations and walk end points (issue #7): each trial
draws the arm's start uniformly around the scene's (gripper in view of both head cameras)
and the walk's end and sway from its seed, then runs the `atlas-walk` scenario end to end.

The configured joint margin (0.05 rad) is measured and reported (`kept_joint_margin`,
`min_joint_margin_rad`) but not asserted here: Atlas comes to 0.040-0.045 rad of a range
from some starts (README, known gaps); the joint ranges themselves are asserted.

CI runs `ATLAS_STARTS` trials (default 5, ~15 s each); `qpservo eval` runs the full 20
(the issue's count: >= 19 converge, none leaves the joint ranges or loses the gripper)."""

import os
from pathlib import Path

import pytest

from qpservo_clients.atlas_eval import random_starts, random_starts_summary

pytestmark = pytest.mark.slow

N = int(os.environ.get("ATLAS_STARTS", "5"))


def test_random_starts_converge_in_view_within_the_joint_ranges(tmp_path: Path) -> None:
    results = random_starts(tmp_path, n=N)
    summary = random_starts_summary(results)
    print(f"\natlas random starts: {summary}")
    assert summary["trials"] == N
    # reached with the TRUE error <= 3 px over the hold (not just the service's claim)
    assert summary["accurate"] >= N - max(1, N // 20), summary  # 19 of 20, 4 of 5
    assert summary["always_in_view"] == N, summary
    assert summary["within_joint_ranges"] == N, summary
