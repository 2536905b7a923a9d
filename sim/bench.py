"""Benchmarks of the sim: stereo rendering and one physics step (medians over repeats).

Each function builds its own World, warms up, times `repeats` calls with
`time.perf_counter`, and returns a flat dict of figures (p50 plus p90 and count).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from qpservo_sim.world import World


def _percentiles(samples_s: list[float], scale: float, name: str) -> dict[str, Any]:
    values = np.asarray(samples_s) * scale
    return {
        name: float(np.percentile(values, 50)),
        f"{name}_p90": float(np.percentile(values, 90)),
        f"{name}_n": len(samples_s),
    }


def _time(call: Callable[[], object], repeats: int, warmup: int) -> list[float]:
    for _ in range(warmup):
        call()
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        call()
        samples.append(time.perf_counter() - t0)
    return samples


def bench_render_stereo(scene: str = "ball-1", repeats: int = 60) -> dict[str, Any]:
    """`render_stereo_ms`: one 640x480 left + right RGB pair, read back to numpy [ms]."""
    world = World(scene)
    try:
        samples = _time(world.render_stereo, repeats, warmup=5)
    finally:
        world.close()
    return _percentiles(samples, 1e3, "render_stereo_ms")


def bench_sim_step(scene: str = "ball-1", repeats: int = 3000) -> dict[str, Any]:
    """`sim_step_us`: one physics step (velocity-servo reference update + `mj_step`) with
    the arm moving under a velocity command [us]."""
    world = World(scene)
    qdot = [0.3 * math.sin(j) for j in range(len(world.arm_joints))]
    world.apply_velocity(world.arm_joints, qdot)
    samples = _time(lambda: world.step_frame(world.timestep_s), repeats, warmup=100)
    return _percentiles(samples, 1e6, "sim_step_us")
