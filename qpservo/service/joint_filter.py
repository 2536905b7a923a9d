"""The service's joint-state filter: a rolling average, as the paper filters Atlas's.

A plain average of the last N positions lags the newest by (N - 1) / 2 frames, i.e.
`qdot (N - 1) dt / 2`: with N = 5 at 30 Hz and 0.5 rad/s that is 33 mrad, enough to carry
a joint past the position limit's margin before the controller sees it. So each sample's
position is first carried to the newest stamp with its own velocity,

    q = mean_i( q_i + qdot_i (t - t_i) ),    qdot = mean_i( qdot_i ),

which is exact for a constant velocity and still averages the sensor noise (velocity
noise enters scaled by t - t_i <= (N - 1) dt). Only samples with `0 <= t - t_i <= max_age_s`
count: across a gap in the stream an old sample would be carried far on a velocity it no
longer has (1 s at 0.5 rad/s is 0.5 rad), and after the robot's clock jumps back (a reset)
the samples from before it have later stamps than the newest.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from qpservo.messages import JointState


def rolling_average(states: Sequence[JointState], max_age_s: float) -> JointState:
    """The filtered state at the newest sample's stamp, from the samples (oldest first) that
    name the same joints as the newest and are at most `max_age_s` older than it."""
    latest = states[-1]
    same = [s for s in states if s.names == latest.names and 0.0 <= latest.stamp - s.stamp <= max_age_s]
    if len(same) <= 1:
        return latest
    dt_s = np.array([latest.stamp - s.stamp for s in same])
    velocities = np.array([s.velocity for s in same])
    positions = np.array([s.position for s in same]) + velocities * dt_s[:, None]
    return JointState(latest.stamp, latest.seq, latest.names, positions.mean(axis=0), velocities.mean(axis=0))
