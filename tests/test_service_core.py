"""`ServoCore` without Zenoh or a simulation: the Panda's own MJCF kinematics moves by the
commands it returns (`KinematicWorld`), and each frame is drawn with OpenCV (a yellow
disc on a black pad where the model projects each fingertip marker) and measured by the
real detector. The clocks are the test's: monotonic `mono_s`, wall `wall_s`, and the
robot's (the frames' stamps), each advanced on its own.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
import pytest

from qpservo.camera import PinholeCamera
from qpservo.config import Config, load_config
from qpservo.control.features import camera_features, project_fingertips
from qpservo.messages import Image, JointState, ServiceStatus
from qpservo.perception.gripper import detector_params
from qpservo.robot import RobotModel, RobotSpec
from qpservo.service.core import ServoCore
from qpservo.service.events import Control, FramePair, Inputs, Outputs
from qpservo.service.pairing import pick_pair
from qpservo_sim.kinematic import START_Q, KinematicWorld, stereo_cameras

SPEC = RobotSpec.load("panda")
CONFIG = load_config(SPEC.default_config_path)
CAMERAS = stereo_cameras()
DT_S = 1.0 / 30.0
GOAL_Q = START_Q + np.array([0.04, 0.03, 0.0, 0.04, 0.0, -0.03, 0.0])
"""A configuration ~15 px from the start in both images."""
FAR_GOAL_Q = START_Q + np.array([-0.1, 0.1, 0.0, 0.15, 0.0, -0.1, 0.0])


@functools.cache
def background(height: int, width: int) -> np.ndarray:
    return np.full((height, width, 3), (96, 102, 110), np.uint8)


def draw(camera: PinholeCamera, tips_px: np.ndarray | None) -> np.ndarray:
    """An rgb8 view: grey background, each fingertip a yellow r = 5 px disc on a black pad."""
    image = background(camera.height, camera.width).copy()
    if tips_px is not None:
        for radius_px, colour in ((12, (10, 10, 10)), (5, (255, 240, 0))):
            for u, v in tips_px:
                cv2.circle(image, (round(u * 16), round(v * 16)), radius_px * 16, colour, -1, cv2.LINE_AA, 4)
    return image


def goal_pixels(q: np.ndarray, cameras: tuple[PinholeCamera, PinholeCamera] = CAMERAS
                ) -> tuple[list[list[float]], float]:
    """The fingertip-centre pixel in each image at `q`, and the finger line's angle [deg]."""
    world = KinematicWorld(q, cameras)
    world.truth.set_joint_positions(world.names, world.q)
    features = [camera_features(project_fingertips(world.truth, cam)[0], True) for cam in cameras]
    return [f[:2].tolist() for f in features], math.degrees(float(np.mean([f[2] for f in features])))


def target(target_id: str, q: np.ndarray = GOAL_Q, **fields: Any) -> Control:
    (left, right), _ = goal_pixels(q)
    return Control("target", json.dumps({"id": target_id, "left": left, "right": right, **fields}).encode())


@dataclass
class Step:
    out: Outputs
    status: ServiceStatus
    """The status after the tick (published or not)."""


class Rig:
    """One `ServoCore` and the kinematic Panda it drives, frame by frame."""

    def __init__(self, config: Config = CONFIG, cameras: tuple[PinholeCamera, PinholeCamera] = CAMERAS,
                 infos: bool = True) -> None:
        self.world = KinematicWorld(START_Q, cameras)
        self.cameras = cameras
        self.mono_s, self.wall_s, self.stamp_s, self.seq = 1000.0, 1.7e9, 0.0, 0
        self.core = ServoCore(RobotModel(SPEC), config, detector_params(None), lambda: self.mono_s)
        self.hidden: int | None = None
        """Draw no markers in this camera (0 left, 1 right): the gripper is occluded."""
        self.published: list[ServiceStatus] = []
        if infos:
            self.tick(infos=True, frame=False)

    def frame(self) -> FramePair:
        self.world.truth.set_joint_positions(self.world.names, self.world.q)
        left, right = (Image(self.seq, self.stamp_s, draw(cam, None if i == self.hidden else
                                                          project_fingertips(self.world.truth, cam)[0]))
                       for i, cam in enumerate(self.cameras))
        return FramePair(left, right, self.mono_s - 0.002)

    def joint_state(self) -> JointState:
        w = self.world
        return JointState(self.stamp_s, self.seq, tuple(w.names), w.q.copy(), w.qdot.copy())

    def tick(self, *controls: Control, frame: bool = True, joint_state: bool = True, infos: bool = False,
             dt_mono_s: float = DT_S, dt_stamp_s: float = DT_S) -> Step:
        """Advance the clocks, hand the core what arrived, apply its command to the robot."""
        self.mono_s += dt_mono_s
        self.wall_s += dt_mono_s
        if frame:
            self.stamp_s += dt_stamp_s
            self.seq += 1
        inputs = Inputs(self.mono_s, self.wall_s,
                        infos=dict(zip(("left", "right"), self.cameras, strict=True)) if infos else {},
                        joint_state=self.joint_state() if joint_state else None,
                        joint_state_mono_s=self.mono_s - 0.001, controls=controls,
                        frame=self.frame() if frame else None)
        out = self.core.tick(inputs)
        if out.command is not None:
            self.world.apply(out.command.command, DT_S)
        self.published += out.statuses
        status = self.core.published(self.mono_s + 0.0005, self.wall_s)
        if status is not None:
            self.published.append(status)
        return Step(out, status or self.core.status(self.wall_s))

    def run_until(self, state: str, frames: int, **kwargs: Any) -> list[Step]:
        steps = []
        for _ in range(frames):
            steps.append(self.tick(**kwargs))
            if steps[-1].status.state == state:
                return steps
        raise AssertionError(f"no {state!r} in {frames} frames; last {steps[-1].status}")

    def converge(self, *controls: Control, until: str = "converged", frames: int = 80) -> list[Step]:
        steps = [self.tick(*controls)]
        return steps + self.run_until(until, frames)


def with_service(**fields: Any) -> Config:
    return dataclasses.replace(CONFIG, service=dataclasses.replace(CONFIG.service, **fields))


def with_controller(**fields: Any) -> Config:
    return dataclasses.replace(CONFIG, controller=dataclasses.replace(CONFIG.controller, **fields))


# ---------------------------------------------------------------- fault and idle
def test_fault_until_both_camera_infos_then_idle_and_zeros_meanwhile() -> None:
    rig = Rig(infos=False)
    step = rig.tick()
    assert (step.status.state, step.status.reason) == ("fault", "no_camera_info")
    assert step.out.command is not None and step.out.command.frame_seq == rig.seq
    assert not np.any(step.out.command.command.velocity_rad_s)
    refused = rig.tick(target("a"))
    assert refused.out.rejections == [("target", "target refused: the camera info of both cameras has not "
                                       "arrived yet")]
    step = rig.tick(infos=True)
    assert (step.status.state, step.status.reason) == ("idle", None)
    assert step.status.target_id is None and step.status.error == ()


def test_a_controller_that_cannot_be_built_is_a_fault_with_its_reason() -> None:
    status = Rig(config=with_controller(solver="no-such-solver")).tick(frame=False).status
    assert status.state == "fault" and status.reason is not None
    assert status.reason.startswith("controller: unknown or uninstalled QP solver 'no-such-solver'")


def test_new_camera_info_rebuilds_the_controller_and_keeps_the_active_target() -> None:
    rig = Rig()
    rig.tick(target("a", FAR_GOAL_Q))
    assert rig.run_until("servoing", 3)[-1].status.target_id == "a"
    moved = dataclasses.replace(CAMERAS[0], K=CAMERAS[0].K * np.array([[1.01, 1, 1], [1, 1.01, 1], [1, 1, 1]]))
    rig.cameras = (moved, CAMERAS[1])
    before = rig.core.controller
    rig.tick(infos=True)
    assert rig.core.controller is not before and rig.core.controller is not None
    assert rig.core.controller.target is not None
    assert rig.tick().status.state == "servoing"


# ---------------------------------------------------------------- servoing and arrival
def test_idle_servoing_converged_and_every_client_sees_the_arrival() -> None:
    rig = Rig()
    steps = rig.converge(target("a"))
    states = [s.status.state for s in steps]
    assert states[0] == "servoing" and states[-1] == "converged" and set(states) == {"servoing", "converged"}
    final = steps[-1].status
    assert final.target_id == "a" and len(final.error) == 4 and final.error_norm_px <= 2.0 * math.sqrt(2)
    assert final.initial_error_norm_px > 5.0 and final.frame_seq == rig.seq
    arrival = steps[-1].out.statuses
    assert [s.state for s in arrival] == ["converged"] and arrival[0].target_id == "a"
    holding = [rig.tick() for _ in range(10)]
    assert all(s.status.state == "converged" for s in holding)
    assert np.allclose(holding[-1].out.command.command.velocity_rad_s, 0.0)  # type: ignore[union-attr]


def test_status_error_has_its_angles_in_degrees_after_the_last_arrival() -> None:
    rig = Rig()
    (left, right), angle_deg = goal_pixels(GOAL_Q)
    payload = json.dumps({"id": "a", "left": left, "right": right, "angle_deg": angle_deg + 3.0}).encode()
    during = rig.tick(Control("target", payload)).status
    assert len(during.error) == 6
    final = rig.run_until("converged", 120)[-1].status
    assert rig.core.mission.active is None, "the last target was reached"
    radians = rig.core.frame.controller.error  # type: ignore[union-attr]
    assert len(final.error) == 6 and abs(radians[2]) > 1e-4
    assert final.error[2] == pytest.approx(math.degrees(radians[2]))
    assert final.error[5] == pytest.approx(math.degrees(radians[5]))
    assert final.error[0] == pytest.approx(radians[0])
    decoded = ServiceStatus.decode(final.encode())
    assert decoded.error == pytest.approx(final.error)


def test_an_unreachable_target_halts_and_resume_retries_it() -> None:
    rig = Rig(config=with_controller(stall_window_s=0.3))
    (left, right), _ = goal_pixels(GOAL_Q)
    right = [right[0], right[1] + 60.0]  # no point in space projects to both: the error cannot vanish
    rig.tick(Control("target", json.dumps({"id": "x", "left": left, "right": right}).encode()))
    halted = rig.run_until("halted", 120)[-1].status
    assert (halted.reason, halted.target_id) == ("unreachable", "x")
    step = rig.tick(Control("resume", b""))
    assert step.status.state == "servoing"


# ---------------------------------------------------------------- grasping
def test_arrival_grasps_timed_on_frame_stamps_then_the_queue_goes_on() -> None:
    rig = Rig()
    steps = rig.converge(target("a", on_arrival="close"), target("b", FAR_GOAL_Q, mode="queue"), until="grasping")
    arrived = steps[-1]
    assert arrived.out.grippers == ["close"] and arrived.status.state == "grasping"
    assert arrived.status.target_id == "a" and arrived.status.queue_ids == ("b",)
    # a fast lockstep sim: 1 ms of service time per frame, 40 ms of robot time
    grasping = [rig.tick(dt_mono_s=0.001, dt_stamp_s=0.04) for _ in range(8)]  # still for 0.28 s: not settled
    assert all(s.status.state == "grasping" for s in grasping)
    assert all(not np.any(s.out.command.command.velocity_rad_s) for s in grasping[-2:])  # type: ignore[union-attr]
    done = rig.tick(dt_mono_s=0.001, dt_stamp_s=0.04).status  # 0.32 s of still fingers on the frames' clock
    assert (done.state, done.target_id, done.queue_ids) == ("servoing", "b", ())


def test_moving_fingers_hold_the_grasp_until_its_timeout() -> None:
    rig = Rig(config=with_service(grasp_timeout_s=0.55))
    rig.converge(target("a", on_arrival="open"), until="grasping")
    rig.world.qdot[7:] = 0.01  # the fingers keep moving
    states = [rig.tick().status.state for _ in range(17)]
    assert states[:16] == ["grasping"] * 16 and states[-1] == "converged"  # 0.567 s after the arrival


def test_a_robot_clock_that_jumps_back_mid_grasp_restarts_the_grasp_timing() -> None:
    rig = Rig()
    rig.stamp_s = 100.0
    rig.converge(target("a", on_arrival="close"), target("b", FAR_GOAL_Q, mode="queue"), until="grasping")
    assert rig.tick().status.state == "grasping"
    rig.stamp_s = 0.0  # the sim was reset: frames are stamped from 0 again
    states = [rig.tick(dt_stamp_s=0.04).status.state for _ in range(9)]
    assert states[:8] == ["grasping"] * 8, "timing restarts at the reset instead of finishing or waiting for ever"
    assert states[-1] == "servoing"


# ---------------------------------------------------------------- queue and replace
def test_queue_ids_in_order_and_the_targets_are_visited_in_order() -> None:
    rig = Rig()
    step = rig.tick(target("a"), target("b", FAR_GOAL_Q, mode="queue"), target("c", mode="queue"))
    assert (step.status.target_id, step.status.queue_ids, step.status.to_dict()["queue"]) == ("a", ("b", "c"), 2)
    assert step.out.targets is not None and step.out.targets.active is not None
    assert [step.out.targets.active.id, *(r.id for r in step.out.targets.queue)] == ["a", "b", "c"]
    arrivals = [arrival for s in rig.run_until("converged", 300) for arrival in s.out.statuses]
    assert [(a.state, a.target_id, a.queue_ids) for a in arrivals] == [
        ("converged", "a", ("b", "c")), ("converged", "b", ("c",)), ("converged", "c", ())]
    final = rig.tick()
    assert final.status.queue_ids == () and final.out.targets is None  # nothing changed this tick


def test_replace_drops_the_queue_and_servos_to_the_new_target() -> None:
    rig = Rig()
    rig.tick(target("a", FAR_GOAL_Q), target("b", mode="queue"), target("c", mode="queue"))
    step = rig.tick(target("d"))
    assert (step.status.target_id, step.status.queue_ids, step.status.state) == ("d", (), "servoing")
    assert step.out.targets is not None and step.out.targets.queue == ()
    assert rig.run_until("converged", 80)[-1].status.target_id == "d"


def test_a_queued_target_while_idle_starts_at_once_and_the_reached_one_is_reported_until_then() -> None:
    rig = Rig()
    rig.converge(target("a"))
    assert rig.core.targets().active is not None and rig.core.targets().active.id == "a"  # type: ignore[union-attr]
    step = rig.tick(target("b", FAR_GOAL_Q, mode="queue"))
    assert (step.status.state, step.status.target_id, step.status.queue_ids) == ("servoing", "b", ())


def test_rejected_targets_leave_the_active_target_and_the_queue_intact() -> None:
    rig = Rig()
    rig.tick(target("a", FAR_GOAL_Q), target("b", mode="queue"))
    bad = [b"{", b'{"left": [1, 2]}', b'{"left": [NaN, 1], "right": [1, 2]}', b'{"left": [-50, 2], "right": [1, 2]}',
           b'{"left": [1, 2], "right": [1, 2], "mode": "sideways"}', b'{"left": [1, 2], "right": [1, 2], "id": ""}']
    step = rig.tick(*(Control("target", p) for p in bad))
    assert [key for key, _ in step.out.rejections] == ["target"] * len(bad)
    assert all(reason for _, reason in step.out.rejections)
    assert (step.status.target_id, step.status.queue_ids, step.status.state) == ("a", ("b",), "servoing")
    assert step.out.targets is None


def test_a_target_the_controller_refuses_changes_nothing() -> None:
    """With distortion a clicked pixel inside the image can undistort outside it."""
    barrel = tuple(dataclasses.replace(c, D=np.array([-0.2, 0.0, 0.0, 0.0, 0.0])) for c in CAMERAS)
    rig = Rig(cameras=barrel)  # type: ignore[arg-type]
    rig.tick(target("a", FAR_GOAL_Q), target("b", mode="queue"))
    controller_target = rig.core.controller.target  # type: ignore[union-attr]
    corner = json.dumps({"id": "c", "left": [0.0, 0.0], "right": [0.0, 0.0]}).encode()
    step = rig.tick(Control("target", corner))
    assert step.out.rejections and step.out.rejections[0][0] == "target"
    assert "outside" in step.out.rejections[0][1]
    assert (step.status.target_id, step.status.queue_ids, step.status.state) == ("a", ("b",), "servoing")
    assert rig.core.controller.target == controller_target  # type: ignore[union-attr]


def test_a_target_refused_when_its_turn_comes_is_dropped_and_the_next_one_servoed() -> None:
    """New camera info (with distortion) can make the active target's pixel undistort outside
    the image: the rebuilt controller refuses it, so it is dropped with a reason on the
    errors and the queue goes on (it must not kill the worker, nor be counted as reached)."""
    rig = Rig()
    corner = json.dumps({"id": "a", "left": [1.0, 1.0], "right": [1.0, 1.0]}).encode()
    rig.tick(Control("target", corner), target("b", mode="queue"))
    assert rig.tick().status.target_id == "a"
    rig.cameras = tuple(dataclasses.replace(c, D=np.array([-0.2, 0.0, 0.0, 0.0, 0.0])) for c in CAMERAS)  # type: ignore[assignment]
    step = rig.tick(infos=True)
    assert [key for key, _ in step.out.rejections] == ["target"]
    assert "target a dropped when its turn came" in step.out.rejections[0][1]
    assert (step.status.target_id, step.status.queue_ids) == ("b", ())
    assert rig.run_until("servoing", 3)[-1].status.target_id == "b"


def test_a_target_beyond_max_queue_is_refused_as_queue_full_and_nothing_queued_is_lost() -> None:
    rig = Rig(config=with_service(max_queue=2))
    step = rig.tick(target("a", FAR_GOAL_Q), target("b", mode="queue"), target("c", mode="queue"),
                    target("d", mode="queue"))
    assert [key for key, _ in step.out.rejections] == ["target"]
    assert step.out.rejections[0][1].startswith("queue_full: the queue holds at most 2 targets; target d")
    assert (step.status.target_id, step.status.queue_ids) == ("a", ("b", "c"))
    step = rig.tick(target("e"))  # a replace is never refused for a full queue: it drops the queue
    assert not step.out.rejections and (step.status.target_id, step.status.queue_ids) == ("e", ())


def test_bad_controls_are_rejected_one_each_and_a_gripper_command_goes_out() -> None:
    rig = Rig()
    step = rig.tick(Control("gripper", b'{"action": "wave"}'), Control("stop", b"[1]"), Control("resume", b"{"),
                    Control("gripper", b'{"action": "open"}'), Control("dance", b"{}"))
    assert [key for key, _ in step.out.rejections] == ["gripper", "stop", "resume", "dance"]
    assert step.out.grippers == ["open"] and step.status.state == "idle"


# ---------------------------------------------------------------- stop, stale input, lost features
def test_stop_halts_and_brakes_to_zero_and_resume_goes_on() -> None:
    rig = Rig()
    rig.tick(target("a", FAR_GOAL_Q))
    rig.run_until("servoing", 5)
    moving = [rig.tick() for _ in range(5)][-1].out.command
    assert moving is not None and np.abs(moving.command.velocity_rad_s).max() > 1e-3
    steps = [rig.tick(Control("stop", b"{}"))] + [rig.tick() for _ in range(10)]
    assert all((s.status.state, s.status.reason) == ("halted", "stopped") for s in steps)
    speeds = [np.abs(s.out.command.command.velocity_rad_s).max() for s in steps]  # type: ignore[union-attr]
    assert speeds == sorted(speeds, reverse=True) and speeds[-1] == 0.0
    resumed = rig.tick(Control("resume", b""))
    assert (resumed.status.state, resumed.status.target_id) == ("servoing", "a")


def test_stale_images_halt_brake_once_per_period_and_resume_by_themselves() -> None:
    rig = Rig()
    rig.tick(target("a", FAR_GOAL_Q))
    rig.run_until("servoing", 5)
    quiet = [rig.tick(frame=False, joint_state=False, dt_mono_s=0.01) for _ in range(30)]
    states = [s.status.state for s in quiet]
    assert states[:19] == ["servoing"] * 19 and states[-1] == "halted"  # after 0.2 s without a pair
    assert quiet[-1].status.reason == "stale_images"
    brakes = [s.out.command for s in quiet if s.out.command is not None]
    assert brakes and all(c.frame_seq is None for c in brakes)
    assert len(brakes) <= math.ceil(0.1 / rig.core.controller.dt_s) + 1  # type: ignore[union-attr]
    assert rig.tick().status.state == "servoing"


def test_stale_joint_state_halts_and_resumes_when_it_returns() -> None:
    rig = Rig()
    rig.tick(target("a", FAR_GOAL_Q))
    rig.run_until("servoing", 5)
    steps = [rig.tick(joint_state=False) for _ in range(7)]
    assert [s.status.state for s in steps[:5]] == ["servoing"] * 5, "the last one is fresh enough for 0.2 s"
    assert (steps[-1].status.state, steps[-1].status.reason) == ("halted", "stale_joint_state")
    assert steps[-1].out.command is not None and steps[-1].out.command.frame_seq == rig.seq
    assert rig.tick().status.state == "servoing"


def test_no_joint_state_at_all_is_stale_at_once() -> None:
    rig = Rig(infos=False)
    rig.tick(joint_state=False, infos=True)
    assert (rig.core.state.state.value, rig.core.state.reason) == ("halted", "stale_joint_state")


def test_a_hidden_fingertip_halts_with_feature_lost_and_resumes_when_seen() -> None:
    rig = Rig()
    rig.tick(target("a", FAR_GOAL_Q))
    rig.run_until("servoing", 5)
    rig.hidden = 0
    lost = rig.tick().status
    assert (lost.state, lost.reason, lost.target_id) == ("halted", "feature_lost", "a")
    rig.hidden = None
    assert rig.tick().status.state == "servoing"


def test_a_bad_frame_is_reported_and_answered_with_a_brake() -> None:
    rig = Rig()
    rig.tick(target("a", FAR_GOAL_Q))
    pixels = np.zeros((480, 640, 2), np.uint8)  # two channels: not an image the detector takes
    bad = FramePair(Image(99, 1.0, pixels), Image(99, 1.0, pixels), rig.mono_s)
    rig.mono_s += DT_S
    out = rig.core.tick(Inputs(rig.mono_s, rig.wall_s, joint_state=rig.joint_state(),
                               joint_state_mono_s=rig.mono_s, frame=bad))
    assert len(out.rejections) == 1 and out.rejections[0][0] == "camera"
    assert out.rejections[0][1].startswith("frame 99: ")
    assert out.command is not None and out.command.frame_seq == 99


# ---------------------------------------------------------------- commands, latency, status pacing
def test_one_command_per_frame_pair_in_every_state_and_none_without_a_pair() -> None:
    rig = Rig(infos=False)
    seen = [rig.tick(), rig.tick(infos=True)]  # fault, idle
    seen += rig.converge(target("a", on_arrival="close"), until="grasping")  # servoing, grasping
    seen.append(rig.tick(Control("stop", b"")))  # halted
    for step in seen:
        assert step.out.command is not None and step.out.command.frame_seq == step.status.frame_seq
    assert {s.status.state for s in seen} == {"fault", "idle", "servoing", "grasping", "halted"}
    assert rig.tick(frame=False, dt_mono_s=0.001).out.command is None


def test_latency_and_its_stages_from_the_frame_arrival_to_the_publish() -> None:
    rig = Rig()
    rig.tick(target("a", FAR_GOAL_Q))
    rig.run_until("servoing", 3)
    frame = rig.frame()
    rig.mono_s += 0.004  # the worker takes the pair 2 ms + 4 ms after it arrived
    rig.core.tick(Inputs(rig.mono_s, rig.wall_s, joint_state=rig.joint_state(), joint_state_mono_s=rig.mono_s,
                         frame=frame))
    rig.core.published(rig.mono_s + 0.003, rig.wall_s)
    status = rig.core.status(rig.wall_s)
    assert status.latency_ms == pytest.approx(9.0)
    assert status.stages_ms == pytest.approx({"wait": 6.0, "perception": 0.0, "control": 0.0, "publish": 3.0})


def test_status_goes_out_on_every_change_and_otherwise_at_the_status_rate() -> None:
    rig = Rig(config=with_service(status_rate_hz=20.0))
    rig.published.clear()
    for _ in range(6):
        rig.tick(frame=False, dt_mono_s=0.03)  # 0.18 s idle: due 0.05 s after each
    assert len(rig.published) == 3
    rig.published.clear()
    rig.tick(target("a"), frame=False, dt_mono_s=0.001)
    assert [s.target_id for s in rig.published] == ["a"]


def test_default_target_ids_are_unique_within_a_tick() -> None:
    rig = Rig()
    (left, right), _ = goal_pixels(GOAL_Q)
    payload = json.dumps({"left": left, "right": right, "mode": "queue"}).encode()
    step = rig.tick(*(Control("target", payload) for _ in range(3)))
    ids = [step.status.target_id, *step.status.queue_ids]
    assert len(set(ids)) == 3 and all(i is not None and i.startswith("target-") for i in ids)


def test_a_followed_target_without_texture_stays_where_it_was_clicked() -> None:
    rig = Rig(config=with_service(track_target=True))
    rig.tick()  # a frame first: the click is looked for on it
    left, right = [100.0, 100.0], [90.0, 100.0]  # plain background, far from the gripper
    step = rig.tick(Control("target", json.dumps({"id": "a", "left": left, "right": right}).encode()))
    assert "a" in rig.core.followers.by_id and rig.core.followers.by_id["a"] is None
    steps = [step] + [rig.tick() for _ in range(5)]
    assert all(s.status.target_px == ((100.0, 100.0), (90.0, 100.0)) for s in steps[1:])


# ---------------------------------------------------------------- pairing (pure)
def test_pairing_takes_the_newest_equal_seq_and_drops_the_older() -> None:
    left, right = {3: 1.0, 4: 1.1, 5: 1.2}, {3: 1.05, 4: 1.15}
    pairing = pick_pair(left, right, 4, 1.3, 0.2)
    assert (pairing.seq, pairing.arrival_mono_s) == (4, 1.15)
    assert (pairing.drop_left, pairing.drop_right) == ((3, 4), (3, 4))  # 5 waits for its partner
    assert pick_pair({5: 1.0}, {4: 1.0}, None, 1.1, 0.2).seq is None


def test_pairing_waits_for_the_joint_state_of_the_same_frame_up_to_the_timeout() -> None:
    left, right = {7: 2.0}, {7: 2.01}
    waiting = pick_pair(left, right, 6, 2.05, 0.2)
    assert waiting.seq is None and waiting.waits_for_joint_state and waiting.drop_left == ()
    assert pick_pair(left, right, 7, 2.05, 0.2).seq == 7
    assert pick_pair(left, right, None, 2.05, 0.2).seq == 7  # unnumbered joint states never make it wait
    late = pick_pair(left, right, 6, 2.22, 0.2)
    assert late.seq == 7 and not late.waits_for_joint_state



# ---------------------------------------------------------------- the measured period
def test_with_every_other_frame_dropped_each_command_is_for_the_interval_measured() -> None:
    """Frame pairs 1/15 s apart (every other one dropped), each command applied until the
    next: the acceleration command integrates to the velocity command over that interval,
    and the velocity changes by no more than the acceleration limit allows in it."""
    rig = Rig()
    first = rig.tick(target("a", FAR_GOAL_Q)).out.command
    assert first is not None
    a_max = SPEC.acceleration_limits_rad_s2
    v_prev = first.command.velocity_rad_s
    for _ in range(12):
        command = rig.tick(dt_stamp_s=2 * DT_S).out.command
        assert command is not None
        rig.world.apply(command.command, DT_S)  # the rig applied it for DT_S: the second half
        v, a = command.command.velocity_rad_s, command.command.acceleration_rad_s2
        assert np.allclose(v_prev + a * 2 * DT_S, v, atol=1e-9)
        assert np.all(np.abs(v - v_prev) <= a_max * 2 * DT_S + 1e-9)
        v_prev = v
    assert np.linalg.norm(v_prev) > 0.01  # it moved


def test_a_long_gap_between_frames_counts_as_at_most_three_periods() -> None:
    rig = Rig()
    first = rig.tick(target("a", FAR_GOAL_Q)).out.command
    command = rig.tick(dt_stamp_s=10 * DT_S).out.command
    assert first is not None and command is not None
    v_prev, v, a = (first.command.velocity_rad_s, command.command.velocity_rad_s,
                    command.command.acceleration_rad_s2)
    assert np.all(np.abs(v - v_prev) <= SPEC.acceleration_limits_rad_s2 * 3 * DT_S + 1e-9)
    assert np.allclose(v_prev + a * 3 * DT_S, v, atol=1e-9)
