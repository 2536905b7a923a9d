"""The sim over real Zenoh on loopback: camera info vs rendering, scenes, lockstep
repeatability, hold on timeout, bad commands, reset, calibration error, grasping."""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
import pytest
import zenoh
from sim_harness import NS, SimClient, running_sim

from qpservo.camera import SIDES, PinholeCamera
from qpservo.messages import MAX_JSON_BYTES
from qpservo_sim.scene import list_scenes, load_scene

ARM = [f"joint{i}" for i in range(1, 8)]
PANDA_SCENES = [s for s in list_scenes() if load_scene(s).robot.name == "panda"]


@pytest.fixture
def client(zenoh_session: zenoh.Session) -> SimClient:
    sim_client = SimClient(zenoh_session)
    yield sim_client
    sim_client.close()


def project_world(camera: PinholeCamera, p_world: list[float]) -> np.ndarray:
    """Pixel of a world point through a camera whose parent frame is the world."""
    assert camera.parent_frame == "world"
    T = camera.T_parent_cam
    return camera.project(T[:3, :3].T @ (np.asarray(p_world) - T[:3, 3]))


def yellow_mask(image: np.ndarray) -> np.ndarray:
    rgb = image.astype(int)
    return (rgb[..., 0] > 180) & (rgb[..., 1] > 160) & (rgb[..., 2] < 90)


def blue_mask(image: np.ndarray) -> np.ndarray:
    rgb = image.astype(int)
    return (rgb[..., 2] > 150) & (rgb[..., 0] < 90) & (rgb[..., 1] < 170)


def blob_near(mask: np.ndarray, uv: np.ndarray, radius_px: float) -> tuple[np.ndarray, np.ndarray]:
    """Pixel coordinates (u, v) of the mask's pixels within `radius_px` of `uv`."""
    v, u = np.nonzero(mask)
    near = np.hypot(u - uv[0], v - uv[1]) <= radius_px
    return u[near], v[near]


def check_fingertip_marker(image: np.ndarray, uv: np.ndarray, outward: float,
                           camera: PinholeCamera, depth_m: float) -> None:
    """The yellow sphere (radius 9 mm) drawn around `uv`: its row centroid is at `v` and
    its outer limb (unoccluded by the finger) at `u + outward * r_px`, within 1 px."""
    u, v = blob_near(yellow_mask(image), uv, radius_px=12.0)
    assert len(u) >= 15, f"no yellow fingertip marker near {uv}"
    r_px = camera.fx * 0.009 / depth_m
    limb_u = u.max() + 0.5 if outward > 0 else u.min() - 0.5
    assert abs(limb_u - (uv[0] + outward * r_px)) <= 1.0, (limb_u, uv, r_px)
    assert abs(v.mean() - uv[1]) <= 1.0, (v.mean(), uv)


@pytest.mark.parametrize("scene", PANDA_SCENES)
def test_scene_loads_and_camera_info_matches_rendering(
    router_endpoint: str, client: SimClient, scene: str
) -> None:
    with running_sim(router_endpoint, scene=scene):
        cameras = {side: client.camera(side) for side in SIDES}
        _, frame = client.wait_frame()
    truth = frame.truth
    assert truth is not None
    for side, cam in cameras.items():
        image = frame.images[side]
        assert image.shape == (480, 640, 3) and frame.attachments[side]["encoding"] == "rgb8"
        assert (cam.width, cam.height) == (640, 480)
        T = cam.T_parent_cam
        tcp_u = project_world(cam, truth["tcp_world"])[0]
        assert np.allclose(truth["tcp_px"][side], project_world(cam, truth["tcp_world"]))
        for site in ("fingertip_left", "fingertip_right"):
            p_world = truth["fingertips"][site]["world"]
            uv = project_world(cam, p_world)
            depth_m = float((T[:3, :3].T @ (np.asarray(p_world) - T[:3, 3]))[2])
            check_fingertip_marker(image, uv, math.copysign(1.0, uv[0] - tcp_u), cam, depth_m)
        for name, obj in truth["objects"].items():
            uv = np.asarray(obj["marker_px"][side])
            assert np.allclose(uv, project_world(cam, obj["marker_world"]))
            assert cam.contains(uv[None], margin_px=20.0)[0], f"{name} marker near the edge"
            u, _ = blob_near(blue_mask(image), uv, radius_px=12.0)
            assert len(u) >= 20, f"{scene}: {name}'s tape not visible in the {side} image"


def test_camera_info_published_at_1hz(router_endpoint: str, zenoh_session: zenoh.Session) -> None:
    stamps: list[float] = []
    sub = zenoh_session.declare_subscriber(f"{NS}/camera/left/info",
                                           lambda s: stamps.append(time.monotonic()))
    with running_sim(router_endpoint):
        time.sleep(2.6)
    sub.undeclare()
    assert 2 <= len(stamps) <= 4
    # never faster than 1 Hz; slower only by a frame or two when the machine is loaded
    assert all(0.8 < b - a < 1.6 for a, b in itertools.pairwise(stamps))


def run_lockstep_script(endpoint: str, client: SimClient, frames: int) -> list[str]:
    """Drive a lockstep sim with a fixed velocity script; digest of every frame."""
    digests = []
    with running_sim(endpoint, lockstep=True):
        seq, frame = client.wait_frame()
        for k in range(frames):
            seq, frame = client.wait_frame(seq)
            state = frame.joint_state
            assert state is not None
            h = hashlib.sha256(json.dumps([state["position"], state["velocity"],
                                           frame.truth]).encode())
            for side in SIDES:
                h.update(frame.images[side].tobytes())
            digests.append(h.hexdigest())
            qdot = [0.4 * math.sin(0.2 * k + j) for j in range(7)]
            if k == 5:
                client.put("command/gripper", {"stamp": 0.0, "action": "close"})
            client.send_velocity(ARM, qdot, frame_seq=seq)
            seq += 1
    return digests


def test_lockstep_runs_are_identical(router_endpoint: str, client: SimClient) -> None:
    first = run_lockstep_script(router_endpoint, client, frames=25)
    client.frames.clear()
    second = run_lockstep_script(router_endpoint, client, frames=25)
    assert len(set(first)) == len(first), "the script must move the robot"
    assert first == second


def test_lockstep_applies_command_for_one_frame(router_endpoint: str, client: SimClient) -> None:
    with running_sim(router_endpoint, lockstep=True):
        seq, frame = client.wait_frame()
        q0 = frame.joint_state["position"][0]
        client.send_velocity(["joint1"], [0.6], frame_seq=seq)
        _, frame1 = client.wait_frame(seq + 1)
        # no command for seq + 1: held after the 1 s wait
        _, frame2 = client.wait_frame(seq + 2)
    dq = frame1.joint_state["position"][0] - q0
    assert dq == pytest.approx(0.6 / 30.0, rel=0.15)
    assert abs(frame2.joint_state["position"][0] - frame1.joint_state["position"][0]) < 0.003
    assert frame2.truth["stamp"] - frame1.truth["stamp"] == pytest.approx(1 / 30, abs=0.003)


def test_holds_still_when_commands_stop(router_endpoint: str, client: SimClient) -> None:
    with running_sim(router_endpoint):
        client.wait_frame()
        t_end = time.monotonic() + 0.6
        while time.monotonic() < t_end:
            client.send_velocity(["joint1"], [0.5], frame_seq=0)
            time.sleep(0.02)
        _, moving = client.wait_frame()
        time.sleep(0.25)  # > 0.1 s timeout + settling
        _, held = client.wait_frame()
        time.sleep(0.3)
        _, later = client.wait_frame()
    assert moving.joint_state["velocity"][0] == pytest.approx(0.5, abs=0.08)
    assert abs(held.joint_state["velocity"][0]) < 0.02
    assert abs(later.joint_state["position"][0] - held.joint_state["position"][0]) < 0.002


def test_acceleration_commands_are_integrated(router_endpoint: str, client: SimClient) -> None:
    with running_sim(router_endpoint, lockstep=True):
        seq, _ = client.wait_frame()
        for _ in range(15):
            client.put("command/joint_acceleration",
                       {"stamp": 0.0, "frame_seq": seq, "name": ["joint2"], "acceleration": [2.0]})
            seq, frame = client.wait_frame(seq + 1)
    # 15 frames of 2 rad/s^2: qdot = 1.0 rad/s (servo lag allowed)
    assert frame.joint_state["velocity"][1] == pytest.approx(1.0, abs=0.1)


def test_bad_commands_are_rejected_and_the_sim_holds(
    router_endpoint: str, client: SimClient
) -> None:
    bad = {
        "command/joint_velocity": [
            b"{not json",
            b'{"stamp": 0, "frame_seq": 0, "name": ["joint1"], "velocity": [NaN]}',
            json.dumps({"name": ["joint9"], "velocity": [0.1]}).encode(),
            json.dumps({"name": ["joint1", "joint2"], "velocity": [0.1]}).encode(),
            json.dumps({"name": ["joint1"], "velocity": ["fast"]}).encode(),
            b"[" + b"0," * MAX_JSON_BYTES + b"0]",
        ],
        "command/joint_acceleration": [json.dumps({"name": ["joint1"]}).encode()],
        "command/gripper": [json.dumps({"action": "squeeze"}).encode(), b"\xff\xfe"],
    }
    with running_sim(router_endpoint):
        _, before = client.wait_frame()
        for key, payloads in bad.items():
            for payload in payloads:
                client.put(key, payload)
        errors = client.wait_errors(9)
        time.sleep(0.3)
        _, after = client.wait_frame()
    assert len(errors) == 9
    reasons = " | ".join(e["reason"] for e in errors)
    for expected in ("malformed JSON", "finite", "unknown joints", "2 names but 1",
                     "must be a number", "exceeds", "missing field", "action must be"):
        assert expected in reasons
    assert {e["key"] for e in errors} == {f"{NS}/{k}" for k in bad}
    assert all(isinstance(e["stamp"], float) for e in errors)
    assert np.allclose(before.joint_state["position"], after.joint_state["position"], atol=1e-3)


def test_reset_restores_the_scene(router_endpoint: str, client: SimClient) -> None:
    with running_sim(router_endpoint):
        _, start = client.wait_frame()
        t_end = time.monotonic() + 0.4
        while time.monotonic() < t_end:
            client.send_velocity(ARM[:2], [0.5, -0.5], frame_seq=0)
            time.sleep(0.02)
        _, moved = client.wait_frame()
        reply = client.reset()
        seq, after = client.wait_frame()
    assert reply["scene"] == "ball-1" and reply["seq"] <= seq
    assert not np.allclose(moved.joint_state["position"], start.joint_state["position"], atol=0.05)
    assert np.allclose(after.joint_state["position"], start.joint_state["position"], atol=1e-3)


def test_calibration_error_has_the_given_size_and_renders_true(
    router_endpoint: str, client: SimClient
) -> None:
    with running_sim(router_endpoint) as node:
        true_cams = node.world.camera_models()
    with running_sim(router_endpoint, calib_error_mm=20.0, calib_error_deg=2.0, seed=7):
        published = [client.camera(side) for side in SIDES]
        _, frame = client.wait_frame()
    for true_cam, cam in zip(true_cams, published, strict=True):
        T_err = np.linalg.inv(true_cam.T_parent_cam) @ cam.T_parent_cam
        angle_deg = math.degrees(math.acos((np.trace(T_err[:3, :3]) - 1.0) / 2.0))
        assert np.linalg.norm(T_err[:3, 3]) * 1000.0 == pytest.approx(20.0)
        assert angle_deg == pytest.approx(2.0)
        assert np.allclose(cam.K, true_cam.K)
    # truth pixels stay those of the true cameras
    for side, true_cam in zip(SIDES, true_cams, strict=True):
        assert np.allclose(frame.truth["tcp_px"][side],
                           project_world(true_cam, frame.truth["tcp_world"]))


def tcp_rate_command(model: mujoco.MjModel, data: mujoco.MjData, q: list[float],
                     goal: np.ndarray) -> list[float]:
    """Resolved-rate step: joint velocities moving the TCP towards `goal` [m], gripper
    pointing down, fingers along world y (the robot's own model, not the sim's)."""
    data.qpos[:7] = q
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    site = model.site("tcp").id
    jac_p, jac_r = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, jac_p, jac_r, site)
    J = np.vstack([jac_p, jac_r])[:, :7]
    R = data.site_xmat[site].reshape(3, 3)
    R_goal = np.diag([1.0, -1.0, -1.0])
    e_rot = 0.5 * sum(np.cross(R[:, i], R_goal[:, i]) for i in range(3))
    twist = np.concatenate([np.clip(4.0 * (goal - data.site_xpos[site]), -0.25, 0.25),
                            3.0 * e_rot])
    return (J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(6), twist)).tolist()


@pytest.mark.slow
def test_scripted_grasp_lifts_the_ball(router_endpoint: str, client: SimClient) -> None:
    from qpservo.robots import __file__ as robots_init

    model = mujoco.MjModel.from_xml_path(str(Path(robots_init).parent / "panda.xml"))
    data = mujoco.MjData(model)
    with running_sim(router_endpoint, lockstep=True):
        seq, frame = client.wait_frame()
        ball0 = np.asarray(frame.truth["objects"]["ball"]["marker_world"])
        up = np.array([0.0, 0.0, 1.0])
        plan = [(ball0 + 0.12 * up, 45, "open"), (ball0, 45, "open"),
                (ball0, 25, "close"), (ball0 + 0.15 * up, 45, "close")]
        for goal, n_frames, gripper in plan:
            client.put("command/gripper", {"stamp": 0.0, "action": gripper})
            for _ in range(n_frames):
                q = frame.joint_state["position"][:7]
                client.send_velocity(ARM, tcp_rate_command(model, data, q, goal), seq)
                seq, frame = client.wait_frame(seq + 1)
    ball = np.asarray(frame.truth["objects"]["ball"]["marker_world"])
    tcp = np.asarray(frame.truth["tcp_world"])
    assert ball[2] - ball0[2] > 0.12, "the ball was not lifted"
    assert np.linalg.norm(ball - tcp) < 0.01, "the ball is not between the fingers"


@pytest.mark.slow
def test_cli_runs_and_stops_on_sigterm(router_endpoint: str, client: SimClient) -> None:
    env = dict(os.environ, MUJOCO_GL="egl")
    proc = subprocess.Popen(
        [sys.executable, "-m", "qpservo_clients.cli", "sim", "panda", "--scene", "pitcher-2",
         "--name", "simtest", "--connect", router_endpoint],
        env=env, stderr=subprocess.PIPE, text=True,
    )
    try:
        _, frame = client.wait_frame(timeout_s=30.0)
        assert "pitcher" in frame.truth["objects"]
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=10) == 0
    finally:
        if proc.poll() is None:
            proc.kill()


def test_cli_snapshot_writes_both_views(tmp_path: Path) -> None:
    env = dict(os.environ, MUJOCO_GL="egl")
    out = subprocess.run(
        [sys.executable, "-m", "qpservo_clients.cli", "sim", "panda", "--scene", "ball-2",
         "--snapshot", str(tmp_path)], env=env, capture_output=True, text=True, timeout=60,
    )
    assert out.returncode == 0, out.stderr
    import cv2

    for side in SIDES:
        image = cv2.imread(str(tmp_path / f"ball-2_{side}.png"))
        assert image is not None and image.shape == (480, 640, 3)
        assert yellow_mask(image[..., ::-1]).sum() > 40
