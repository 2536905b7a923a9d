"""Joint-state sensor noise: what a real robot's joint state looks like on the wire.

The published state is `q + n_q`, `qdot + n_qdot` with `n ~ N(0, std^2)` independently
per joint and frame, from a generator seeded by the node's `--seed`, so a lockstep run
repeats exactly. The world (and `sim/truth`) keep the true values.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from qpservo_sim.scene import JointNoiseSpec


class JointStateNoise:
    """Adds seeded Gaussian noise to `World.joint_state()` messages."""

    def __init__(self, spec: JointNoiseSpec, seed: int = 0) -> None:
        self.spec = spec
        self._rng = np.random.default_rng([seed, 0x6A5E])  # a stream apart from other seeded draws

    def apply(self, state: dict[str, Any]) -> dict[str, Any]:
        """A copy of `state` with noisy `position` and `velocity` (unchanged when std is 0)."""
        out = dict(state)
        for key, std in (("position", self.spec.position_std), ("velocity", self.spec.velocity_std)):
            if std > 0.0:
                values = np.asarray(state[key], dtype=float)
                out[key] = (values + self._rng.normal(0.0, std, values.shape)).tolist()
        return out
