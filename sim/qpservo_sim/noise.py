"""The joint-state sensor: what a real robot's joint state looks like on the wire.

From the true state `(q, qdot)` at sim time `t` (every reported joint, `World.joint_names`
order, the controlled joints first), the published one is

    q_pub(t)    = q(t - delay) + offset + n_q,     n_q ~ N(0, std_q^2),
    qdot_pub(t) = qdot(t - delay) + n_qdot,        n_qdot ~ N(0, std_qdot^2),

stamped `t - delay` (the sample's own time): `offset` is each controlled joint's encoder
zero error (`[kinematics] joint_offset_rad` of a `--perturb` file, 0 for the other
joints), `std_q^2` the scene's `[joint_state] position_noise_std^2` plus the perturbation's
`noise_std_rad^2`, `delay` its `[joint_state] delay_s` (the newest kept sample at least
that old; the oldest while the history is shorter). Noise per joint and frame from a
generator seeded by the node's seed, so a lockstep run repeats exactly. The world (and
`sim/truth`) keep the true values.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

import numpy as np

from qpservo_sim.scene import JointNoiseSpec


class JointStateSensor:
    """Turns `World.joint_state()` messages into published ones (module docstring).

    Args:
        noise: the scene's noise.
        seed: seeds the noise.
        extra_position_std: the perturbation's position noise [rad or m].
        offsets: the encoder zero errors of the first `len(offsets)` joints [rad].
        delay_s: how old the published sample is [s of sim time].
    """

    def __init__(self, noise: JointNoiseSpec, seed: int = 0, extra_position_std: float = 0.0,
                 offsets: np.ndarray | None = None, delay_s: float = 0.0) -> None:
        self.position_std = math.hypot(noise.position_std, extra_position_std)
        self.velocity_std = noise.velocity_std
        self.offsets = np.zeros(0) if offsets is None else np.asarray(offsets, dtype=float)
        self.delay_s = delay_s
        self._history: deque[dict[str, Any]] = deque()
        self._rng = np.random.default_rng([seed, 0x6A5E])  # a stream apart from other seeded draws

    def apply(self, state: dict[str, Any]) -> dict[str, Any]:
        """The published copy of the true `state` (`stamp`, `name`, `position`, `velocity`)."""
        out = dict(self._delayed(state))
        position = np.asarray(out["position"], dtype=float)
        position[: len(self.offsets)] += self.offsets
        for key, values, std in (("position", position, self.position_std),
                                 ("velocity", np.asarray(out["velocity"], dtype=float), self.velocity_std)):
            if std > 0.0:
                values = values + self._rng.normal(0.0, std, values.shape)
            out[key] = values.tolist()
        return out

    def _delayed(self, state: dict[str, Any]) -> dict[str, Any]:
        if self.delay_s <= 0.0:
            return state
        if self._history and state["stamp"] < self._history[-1]["stamp"]:
            self._history.clear()  # the world was reset: time restarted
        self._history.append(state)
        due = state["stamp"] - self.delay_s + 1e-9
        while len(self._history) > 1 and self._history[1]["stamp"] <= due:
            self._history.popleft()
        return self._history[0]
