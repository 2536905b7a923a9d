"""`qpservo soak` on a short run: it cycles targets on a live stack and samples every process."""

from __future__ import annotations

import pytest

from qpservo_clients.soak import MEASURES, PROCESSES, soak

pytestmark = pytest.mark.slow


def test_a_short_soak_serves_targets_and_samples_every_process() -> None:
    record = soak(minutes=0.25, every_s=1.0)
    assert record.targets["converged"] >= 2, record.targets
    summary = record.summary()
    for name in PROCESSES:
        assert len(record.samples[name]) >= 10
        assert set(summary[name]) == set(MEASURES)
        assert summary[name]["rss_mb"]["first"] > 10.0  # a real process, not a zero
        assert summary[name]["threads"]["last"] >= 1 and summary[name]["fds"]["last"] >= 3
