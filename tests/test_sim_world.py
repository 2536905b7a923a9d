"""The sim's World, scenes and command decoding, without transport."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from qpservo.errors import InvalidConfigError, InvalidInputError
from qpservo.messages import decode_gripper, decode_joint_command
from qpservo_clients.bench.sim import bench_render_stereo, bench_sim_step
from qpservo_sim.calibration import perturb_camera
from qpservo_sim.scene import list_scenes, load_scene
from qpservo_sim.world import World

ARM = [f"joint{i}" for i in range(1, 8)]
PANDA_QDOT_MAX = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]


@pytest.fixture(scope="module")
def world() -> World:
    w = World("ball-1")
    yield w
    w.close()


def test_builtin_scenes_are_the_papers() -> None:
    assert list_scenes() == ["atlas-walk", "ball-1", "ball-2", "ball-3", "keyboard-box",
                             "pitcher-1", "pitcher-2"]
    scene = load_scene("keyboard-box")
    assert {o.name for o in scene.objects} == {"keyboard_box", "place_spot"}
    assert scene.timestep_s <= 0.002


def test_cameras_are_placed_as_in_the_paper(world: World) -> None:
    left, right = world.camera_models()
    p_left, p_right = left.T_parent_cam[:3, 3], right.T_parent_cam[:3, 3]
    assert np.linalg.norm(p_left - p_right) == pytest.approx(0.3, abs=0.02)
    workspace = np.array([0.45, 0.0, 0.3])
    assert 1.4 < np.linalg.norm(p_left - workspace) < 2.0
    assert left.fx == left.fy and left.cx == pytest.approx(319.5)
    assert p_left[1] < p_right[1]  # left camera on the image-left (-y) side


def test_unknown_scene_lists_the_choices() -> None:
    with pytest.raises(InvalidConfigError, match="ball-1"):
        load_scene("ball-9")


def test_velocity_is_tracked_and_clipped_to_the_limits(world: World) -> None:
    world.reset()
    world.apply_velocity(ARM, [0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 10.0])
    q0 = np.array(world.joint_state()["position"][:7])
    world.step_frame(0.5)
    state = world.joint_state()
    qdot = np.array(state["velocity"][:7])
    assert qdot[0] == pytest.approx(0.5, rel=0.03)
    assert qdot[6] == pytest.approx(PANDA_QDOT_MAX[6], rel=0.03)
    assert state["position"][0] - q0[0] == pytest.approx(0.25, abs=0.01)
    assert np.all(np.abs(qdot[1:6]) < 0.05)
    assert state["name"][7:] == ["finger_joint1", "finger_joint2"]


def test_reference_stops_at_the_joint_range(world: World) -> None:
    world.reset()
    world.apply_velocity(["joint4"], [2.0])  # joint4 range ends at -0.0698
    world.step_frame(2.0)
    q4 = world.joint_state()["position"][3]
    assert q4 <= -0.0698 + 2e-3 and q4 == pytest.approx(-0.0698, abs=5e-3)


def test_hold_and_set_arm_q(world: World) -> None:
    world.reset()
    q = [0.2, -0.1, 0.1, -2.0, 0.1, 2.0, 0.5]
    world.set_arm_q(q)
    world.step_frame(0.5)
    assert np.allclose(world.joint_state()["position"][:7], q, atol=2e-3)
    with pytest.raises(InvalidInputError):
        world.set_arm_q(q[:6])


def test_acceleration_integrates_into_velocity(world: World) -> None:
    world.reset()
    world.apply_acceleration(["joint1"], [2.0])
    world.step_frame(0.5)
    assert world.joint_state()["velocity"][0] == pytest.approx(1.0, abs=0.06)
    world.hold()
    world.step_frame(0.3)
    assert abs(world.joint_state()["velocity"][0]) < 0.01


def test_gripper_closes_at_the_hands_speed(world: World) -> None:
    world.reset()
    world.set_gripper("close")
    world.step_frame(0.4)  # 0.04 m at 0.05 m/s takes 0.8 s (Franka Hand), not a slam
    state = world.joint_state()
    assert min(state["position"][7:]) > 0.015
    assert max(map(abs, state["velocity"][7:])) <= 0.055
    world.step_frame(0.6)
    assert max(world.joint_state()["position"][7:]) < 0.002
    with pytest.raises(InvalidInputError, match="open"):
        world.set_gripper("squeeze")


def test_truth_projects_through_the_true_cameras(world: World) -> None:
    world.reset()
    truth = world.truth()
    left, _ = world.camera_models()
    T = left.T_parent_cam
    p = T[:3, :3].T @ (np.array(truth["tcp_world"]) - T[:3, 3])
    assert np.allclose(truth["tcp_px"]["left"], left.project(p))
    assert set(truth["objects"]["ball"]) == {"pos", "marker_world", "marker_px"}


@pytest.mark.parametrize(
    ("payload", "reason"),
    [
        (b'{"name": ["joint1"], "velocity": [Infinity]}', "finite"),
        (b'{"name": ["joint1", "joint1"], "velocity": [0, 0]}', "repeated"),
        (b'{"name": "joint1", "velocity": [0]}', "list of joint names"),
        (b'{"name": ["joint1"], "velocity": [true]}', "number"),
        (b'{"name": ["joint1"], "velocity": [0], "frame_seq": 1.5}', "frame_seq"),
        (b'{"name": ["joint1"], "velocity": [0], "stamp": "now"}', "stamp"),
        (b"[1, 2]", "JSON object"),
    ],
)
def test_bad_joint_commands_say_why(payload: bytes, reason: str) -> None:
    with pytest.raises(InvalidInputError, match=reason):
        decode_joint_command(payload, "velocity", ARM)


def test_good_commands_decode() -> None:
    cmd = decode_joint_command(json.dumps(
        {"stamp": 1.0, "frame_seq": 3, "name": ["joint2"], "velocity": [0.1]}).encode(),
        "velocity", ARM)
    assert (cmd.frame_seq, cmd.names, cmd.values) == (3, ("joint2",), (0.1,))
    assert decode_gripper(b'{"stamp": 0, "action": "close"}') == "close"


def test_calibration_error_is_seeded(world: World) -> None:
    left, _ = world.camera_models()
    a = perturb_camera(left, 20.0, 2.0, np.random.default_rng(3))
    b = perturb_camera(left, 20.0, 2.0, np.random.default_rng(3))
    c = perturb_camera(left, 20.0, 2.0, np.random.default_rng(4))
    assert np.array_equal(a.T_parent_cam, b.T_parent_cam)
    assert not np.allclose(a.T_parent_cam, c.T_parent_cam)
    T_err = np.linalg.inv(left.T_parent_cam) @ a.T_parent_cam
    assert math.degrees(math.acos((np.trace(T_err[:3, :3]) - 1) / 2)) == pytest.approx(2.0)


def test_benchmarks_report_medians() -> None:
    render = bench_render_stereo(repeats=10)
    step = bench_sim_step(repeats=200)
    assert 0.0 < render["render_stereo_ms"]["p50"] < 200.0
    assert 0.0 < step["sim_step_us"]["p50"] < 5000.0
