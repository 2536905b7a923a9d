"""Stale input (INTERFACE.md section 3): no fresh image pair or joint state for
`timeout_s` halts the service, which resumes by itself when input returns.

Times are monotonic seconds of the service's clock (`mono_s`): when an input arrived,
never the stamp it carries (the robot's clock may run at any rate, or be reset).
"""

from __future__ import annotations

from qpservo.messages import JointState


def images_stale(last_frame_mono_s: float, mono_s: float, timeout_s: float) -> bool:
    """No frame pair has been served for longer than `timeout_s`."""
    return mono_s - last_frame_mono_s > timeout_s


def joint_state_stale(joint_state: JointState | None, joint_state_mono_s: float, frame_seq: int,
                      mono_s: float, timeout_s: float) -> bool:
    """The joint state cannot go with frame `frame_seq`: there is none, or it is not that
    frame's own (`seq`) and arrived longer than `timeout_s` ago."""
    if joint_state is None:
        return True
    return joint_state.seq != frame_seq and mono_s - joint_state_mono_s > timeout_s
