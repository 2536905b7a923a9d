"""`qpservo calibrate` against a sim whose published camera poses are wrong.

The sim publishes each camera 30 mm / 3 deg off and adds image noise (`--perturb`: the
rendering stays true); calibration moves
the Panda through still poses and must recover each TRUE camera pose (sim truth,
evaluation only) within 5 mm and 0.5 deg; the service then reaches a target with the
calibrated cameras given to it (`serve --camera-info`).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from stack_helpers import sim_truth

from qpservo.camera import SIDES, PinholeCamera
from qpservo.camera_calibration import MarkerView, estimate_pose, pose_difference
from qpservo.camera_info_file import load_camera_infos
from qpservo.errors import InvalidInputError
from qpservo_clients.client import ServoClient
from qpservo_clients.launch import Stack
from qpservo_clients.scripted import SELF_RESUMING_HALTS
from qpservo_sim.calibration import perturb_camera
from qpservo_sim.kinematic import stereo_cameras
from qpservo_sim.world import World

WRONG_CAMERAS = """seed = 5
[cameras]
position_error_m = 0.03
rotation_error_deg = 3.0
[images]
noise_std = 2.0
"""


@pytest.mark.slow
def test_calibrate_recovers_true_camera_poses_and_the_service_reaches_targets_with_them(tmp_path: Path) -> None:
    out, perturb = tmp_path / "cams.json", tmp_path / "wrong_cameras.toml"
    perturb.write_text(WRONG_CAMERAS)
    with Stack(log_dir=tmp_path) as stack:
        stack.start("sim", ["sim", "panda", "--scene", "ball-1", "--lockstep", "--perturb", str(perturb)])
        with ServoClient(connect=[stack.endpoint]) as client:
            truth = sim_truth(client)
            calibrate = subprocess.run(
                [sys.executable, "-m", "qpservo_clients.cli", "calibrate", "panda", "--poses", "12",
                 "--out", str(out), "--connect", stack.endpoint], capture_output=True, text=True, timeout=300)
            assert calibrate.returncode == 0, calibrate.stderr
            assert "reprojection rms" in calibrate.stdout
            calibrated = load_camera_infos([out])
            for side in SIDES:
                true_T = np.asarray(truth["cameras"][side]["T_world_camera"])
                error_m, error_deg = pose_difference(calibrated[side].T_parent_cam, true_T)
                assert error_m <= 0.005 and error_deg <= 0.5, f"{side}: {error_m * 1e3:.1f} mm, {error_deg:.2f} deg"
                print(f"\npanda {side}: calibrated pose {error_m * 1e3:.2f} mm / {error_deg:.3f} deg from the true one")

            stack.start("serve", ["serve", "--robot", "panda", "--camera-info", str(out)])
            client.wait_until(lambda s: s.state == "idle", 60)
            above_ball = np.asarray(truth["objects"]["ball"]["marker_world"]) + np.array([0.0, 0.0, 0.15])
            clicks = [_true_pixel(calibrated[side], np.asarray(truth["cameras"][side]["T_world_camera"]), above_ball)
                      for side in SIDES]  # what a person sees: the true projection
            client.send_target(clicks[0], clicks[1])
            reached = client.wait_until(lambda s: s.state == "converged" or s.state == "fault" or (
                s.state == "halted" and s.reason not in SELF_RESUMING_HALTS), 90)
            assert reached.state == "converged", reached


@pytest.mark.slow
def test_calibrate_recovers_atlas_head_cameras_relative_to_the_head_while_it_walks(tmp_path: Path) -> None:
    out, perturb = tmp_path / "atlas.json", tmp_path / "wrong_cameras.toml"
    perturb.write_text(WRONG_CAMERAS)
    world = World("atlas-walk")  # evaluation side: the true cameras on the head
    true_cameras = dict(zip(SIDES, world.camera_models(), strict=True))
    world.close()
    with Stack(log_dir=tmp_path) as stack:
        stack.start("sim", ["sim", "atlas", "--lockstep", "--perturb", str(perturb)])
        calibrate = subprocess.run(
            [sys.executable, "-m", "qpservo_clients.cli", "calibrate", "atlas", "--poses", "12",
             "--out", str(out), "--connect", stack.endpoint], capture_output=True, text=True, timeout=300)
    assert calibrate.returncode == 0, calibrate.stderr
    calibrated = load_camera_infos([out])
    for side in SIDES:
        assert calibrated[side].parent_frame == true_cameras[side].parent_frame == "head"
        error_m, error_deg = pose_difference(calibrated[side].T_parent_cam, true_cameras[side].T_parent_cam)
        assert error_m <= 0.005 and error_deg <= 0.5, f"{side}: {error_m * 1e3:.1f} mm, {error_deg:.2f} deg"
        print(f"\natlas {side}: calibrated pose {error_m * 1e3:.2f} mm / {error_deg:.3f} deg from the true one")


def _true_pixel(camera: PinholeCamera, T_world_cam: np.ndarray, point_world: np.ndarray) -> tuple[float, float]:
    u, v = camera.project(T_world_cam[:3, :3].T @ (point_world - T_world_cam[:3, 3]))
    return float(u), float(v)


def test_estimate_pose_recovers_a_perturbed_camera_from_exact_marker_views() -> None:
    true_cam = stereo_cameras()[0]
    guess = perturb_camera(true_cam, 40.0, 4.0, np.random.default_rng(1))
    rng = np.random.default_rng(2)
    T_cam_world = np.linalg.inv(true_cam.T_parent_cam)
    views = []
    for _ in range(10):
        centre = np.array([0.45, 0.0, 0.35]) + rng.uniform(-0.2, 0.2, 3)
        points = centre + np.array([[0.0, -0.04, 0.0], [0.0, 0.04, 0.0]])
        pixels = true_cam.project(points @ T_cam_world[:3, :3].T + T_cam_world[:3, 3])
        views.append(MarkerView(points, pixels[::-1] if rng.random() < 0.5 else pixels))  # either order
    estimate = estimate_pose(guess, views)
    error_m, error_deg = pose_difference(estimate.camera.T_parent_cam, true_cam.T_parent_cam)
    assert error_m < 1e-6 and error_deg < 1e-5 and estimate.rms_px < 1e-6
    noisy = [MarkerView(v.points_parent, v.pixels + rng.normal(0.0, 0.3, (2, 2))) for v in views]
    bad_detection = np.array([[25.0, -30.0], [0.0, 0.0]])
    noisy[3] = MarkerView(noisy[3].points_parent, noisy[3].pixels + bad_detection)
    estimate = estimate_pose(guess, noisy)
    error_m, error_deg = pose_difference(estimate.camera.T_parent_cam, true_cam.T_parent_cam)
    assert estimate.points_dropped >= 1
    assert error_m < 0.01 and error_deg < 0.3
    assert 0.0 < np.linalg.norm(estimate.sigma_position_m) < 0.02
    with pytest.raises(InvalidInputError, match="at least 4 poses"):
        estimate_pose(guess, views[:3])
