"""The service's joint-state filter: a rolling average, as the paper filters Atlas's.

A plain average of the last N positions lags the newest by (N - 1) / 2 frames, i.e.
`qdot (N - 1) dt / 2`: with N = 5 at 30 Hz and 0.5 rad/s that is 33 mrad, enough to carry
a joint past the position limit's margin before the controller sees it. So each sample's
position is first carried to the newest stamp with its own velocity,

    q = mean_i( q_i + qdot_i (t - t_i) ),    qdot = mean_i( qdot_i ),

which is exact for a constant velocity and still averages the sensor noise (velocity
noise enters scaled by t - t_i <= (N - 1) dt).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from qpservo.messages import JointState


def rolling_average(states: Sequence[JointState]) -> JointState:
    """The filtered state at the newest sample's stamp (the samples that name the same
    joints as the newest, oldest first; older stamps than the newest only)."""
    latest = states[-1]
    same = [s for s in states if s.names == latest.names]
    if len(same) <= 1:
        return latest
    dt_s = np.array([max(latest.stamp - s.stamp, 0.0) for s in same])
    velocities = np.array([s.velocity for s in same])
    positions = np.array([s.position for s in same]) + velocities * dt_s[:, None]
    return JointState(latest.stamp, latest.seq, latest.names, positions.mean(axis=0), velocities.mean(axis=0))
