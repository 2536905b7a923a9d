"""Benchmarks of the sim: stereo rendering and one physics step.

Each function builds its own World, warms up, times `repeats` calls and returns
`{name: {"p50", "p99", "n"}}` (`qpservo_clients.bench.stats`).
"""

from __future__ import annotations

import math
from typing import Any

from qpservo_clients.bench.stats import summarize, time_calls
from qpservo_sim.world import World


def bench_render_stereo(scene: str = "ball-1", repeats: int = 60) -> dict[str, Any]:
    """`render_stereo_ms`: one 640x480 left + right RGB pair, read back to numpy [ms]."""
    world = World(scene)
    try:
        samples = time_calls(world.render_stereo, repeats, warmup=5)
    finally:
        world.close()
    return {"render_stereo_ms": summarize(samples, 1e3)}


def bench_sim_step(scene: str = "ball-1", repeats: int = 3000) -> dict[str, Any]:
    """`sim_step_us`: one physics step (velocity-servo reference update + `mj_step`) with
    the arm moving under a velocity command [us]."""
    world = World(scene)
    try:
        qdot = [0.3 * math.sin(j) for j in range(len(world.arm_joints))]
        world.apply_velocity(world.arm_joints, qdot)
        samples = time_calls(lambda: world.step_frame(world.timestep_s), repeats, warmup=100)
    finally:
        world.close()
    return {"sim_step_us": summarize(samples, 1e6)}
