"""Which stereo pair to serve now: the newest left/right images with equal `seq`.

Pure: given the frames that have arrived per camera (`seq -> arrival` [s, monotonic]),
the `seq` of the newest joint state and the clock, say which pair to take and what to
drop. Older frames are dropped, never queued (the service answers the newest pair and
so never builds a backlog); newer unpaired ones wait for their partner. A sim numbers
its joint states like its frames: while the newest joint state is the previous frame's
(`seq - 1`), the pair waits for its own, up to `stale_timeout_s` after it arrived.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass


@dataclass(frozen=True)
class Pairing:
    """The outcome of `pick_pair`.

    Attributes:
        seq: the pair to take now, or None (no pair yet, or it waits for its joint state).
        arrival_mono_s: when the later of its two images arrived [s, monotonic] (NaN without one).
        drop_left, drop_right: the seqs to remove from each camera's arrivals (the pair
            taken and everything older); empty when nothing is taken.
        waits_for_joint_state: a pair is there but its joint state is not yet.
    """

    seq: int | None
    arrival_mono_s: float = float("nan")
    drop_left: tuple[int, ...] = ()
    drop_right: tuple[int, ...] = ()
    waits_for_joint_state: bool = False


def pick_pair(left: Mapping[int, float], right: Mapping[int, float], joint_state_seq: int | None,
              mono_s: float, stale_timeout_s: float) -> Pairing:
    """The newest pair with equal `seq` in `left` and `right` (seq -> arrival [s, monotonic]).

    `joint_state_seq` is the seq of the newest joint state (None: unnumbered or none yet);
    `mono_s` is now on the arrivals' clock.
    """
    common = left.keys() & right.keys()
    if not common:
        return Pairing(None)
    seq = max(common)
    arrival_mono_s = max(left[seq], right[seq])
    if joint_state_seq == seq - 1 and mono_s - arrival_mono_s < stale_timeout_s:
        return Pairing(None, arrival_mono_s, waits_for_joint_state=True)
    return Pairing(seq, arrival_mono_s, tuple(k for k in left if k <= seq), tuple(k for k in right if k <= seq))
