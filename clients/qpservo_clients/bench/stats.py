"""Timing helpers shared by every benchmark: repeat a call, report percentiles."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import numpy as np


def time_calls(call: Callable[[], object], repeats: int, warmup: int = 3) -> list[float]:
    """Wall time [s] of `repeats` calls of `call`, after `warmup` untimed calls."""
    for _ in range(warmup):
        call()
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        call()
        samples.append(time.perf_counter() - t0)
    return samples


def summarize(samples: Sequence[float], scale: float) -> dict[str, float]:
    """`{"p50", "p99", "n"}` of `samples` multiplied by `scale` (1e3 for ms, 1e6 for us)."""
    values = np.asarray(samples, dtype=float) * scale
    return {"p50": float(np.percentile(values, 50)), "p99": float(np.percentile(values, 99)), "n": len(values)}
