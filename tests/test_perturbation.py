"""`qpservo sim --perturb`: the schema's validation, the shipped profile, and each section
doing what INTERFACE.md section 5 says (real MuJoCo, real OpenCV, real Zenoh on loopback)."""

from __future__ import annotations

import math
import threading
import time

import cv2
import numpy as np
import pytest
import zenoh
from sim_harness import SimClient, running_sim

from qpservo.camera import PinholeCamera
from qpservo.errors import InvalidConfigError
from qpservo_sim.calibration import published_cameras
from qpservo_sim.delay_line import DelayLine
from qpservo_sim.image_noise import ImageDegradation
from qpservo_sim.lens import LensDistortion
from qpservo_sim.noise import JointStateSensor
from qpservo_sim.perturbation import (
    REALISTIC,
    CameraErrors,
    ImageErrors,
    Perturbation,
    load_perturbation,
    parse_perturbation,
)
from qpservo_sim.scene import JointNoiseSpec
from qpservo_sim.world import World

ARM = [f"joint{i}" for i in range(1, 8)]


@pytest.mark.parametrize(("data", "message"), [
    ({"camera": {}}, "unknown keys ['camera']"),
    ({"cameras": {"focal_error": 0.1}}, "unknown keys ['focal_error'] in [cameras]"),
    ({"images": {"noise_std": "3"}}, "[images] noise_std must be a finite number"),
    ({"images": {"noise_std": True}}, "[images] noise_std must be a finite number"),
    ({"joint_state": {"delay_s": -0.1}}, "[joint_state] delay_s must be >= 0"),
    ({"transport": {"frame_drop": 1.0}}, "[transport] frame_drop must be < 1"),
    ({"kinematics": 0.02}, "[kinematics] must be a table"),
    ({"seed": -1}, "seed must be a non-negative integer"),
    ({"seed": 1.5}, "seed must be a non-negative integer"),
])
def test_invalid_files_are_refused_with_the_key_named(data: dict, message: str) -> None:
    with pytest.raises(InvalidConfigError) as info:
        parse_perturbation(data, "p.toml")
    assert message in str(info.value)


def test_distortion_is_signed_and_absent_means_ideal() -> None:
    assert parse_perturbation({"cameras": {"distortion_k1": -0.1}}).cameras.distortion_k1 == -0.1
    assert parse_perturbation({}).ideal and not parse_perturbation({"images": {"blur_px": 1}}).ideal


def test_the_shipped_realistic_profile(tmp_path) -> None:
    p = load_perturbation("realistic")
    assert load_perturbation(REALISTIC) == p
    assert (p.cameras.position_error_m, p.cameras.rotation_error_deg, p.cameras.focal_error_frac,
            p.cameras.principal_error_px) == (0.01, 1.0, 0.03, 5.0)
    assert (p.kinematics.joint_offset_rad, p.kinematics.link_length_error_m) == (0.02, 0.002)
    assert (p.images.noise_std, p.joint_state.noise_std_rad) == (3.0, 0.0005)
    assert (p.transport.image_delay_s, p.transport.frame_drop) == (0.033, 0.02)
    bad = tmp_path / "bad.toml"
    bad.write_text("[images]\nnoise_std = \n")
    with pytest.raises(InvalidConfigError, match="invalid TOML"):
        load_perturbation(bad)
    with pytest.raises(InvalidConfigError, match="does not exist"):
        load_perturbation(tmp_path / "none.toml")


def test_calibration_flags_are_the_cameras_shorthand() -> None:
    p = Perturbation().with_calibration_error(20.0, 2.0)
    assert p.cameras == CameraErrors(position_error_m=0.02, rotation_error_deg=2.0)
    with pytest.raises(InvalidConfigError):
        Perturbation().with_calibration_error(-1.0, 0.0)


def test_published_cameras_are_off_by_the_stated_amounts_and_repeat() -> None:
    world = World("ball-1")
    true = world.camera_models()
    world.close()
    errors = CameraErrors(position_error_m=0.01, rotation_error_deg=1.0, focal_error_frac=0.03,
                          principal_error_px=5.0)
    a, b = published_cameras(true, errors, 3), published_cameras(true, errors, 3)
    for t, pa, pb in zip(true, a, b, strict=True):
        assert np.allclose(pa.K, pb.K) and np.allclose(pa.T_parent_cam, pb.T_parent_cam)
        T_err = np.linalg.inv(t.T_parent_cam) @ pa.T_parent_cam
        assert np.linalg.norm(T_err[:3, 3]) == pytest.approx(0.01)
        assert math.degrees(math.acos((np.trace(T_err[:3, :3]) - 1) / 2)) == pytest.approx(1.0)
        assert np.hypot(*(pa.K[:2, 2] - t.K[:2, 2])) == pytest.approx(5.0)
        assert 0.0 < abs(pa.fx / t.fx - 1.0) < 0.15 and pa.fx != pa.fy
        assert not pa.has_distortion
    assert not np.allclose(published_cameras(true, errors, 4)[0].K, a[0].K)


def test_kinematic_errors_repeat_with_the_seed_and_change_the_sim_only() -> None:
    p = parse_perturbation({"kinematics": {"joint_offset_rad": 0.02, "link_length_error_m": 0.003}})
    worlds = [World("ball-1", seed=s, perturbation=p) for s in (5, 5, 6)]
    ideal = World("ball-1")
    try:
        assert np.array_equal(worlds[0].joint_offsets_rad, worlds[1].joint_offsets_rad)
        assert not np.array_equal(worlds[0].joint_offsets_rad, worlds[2].joint_offsets_rad)
        assert worlds[0].link_changes_m == worlds[1].link_changes_m and len(worlds[0].link_changes_m) >= 7
        for name, change in worlds[0].link_changes_m.items():
            a, b = worlds[0].model.body(name).pos, ideal.model.body(name).pos
            assert np.linalg.norm(a) - np.linalg.norm(b) == pytest.approx(change)
        # the same joint angles put the true fingertips elsewhere
        assert np.linalg.norm(worlds[0].truth()["tcp_world"] - np.array(ideal.truth()["tcp_world"])) > 1e-3
    finally:
        for w in [*worlds, ideal]:
            w.close()


def test_the_sensor_offsets_delays_and_adds_noise() -> None:
    sensor = JointStateSensor(JointNoiseSpec(), seed=1, offsets=np.array([0.1, -0.2]), delay_s=0.05)
    states = [{"stamp": 0.01 * k, "name": ["a", "b", "c"], "position": [float(k), 0.0, 1.0],
               "velocity": [0.0, 0.0, 0.0]} for k in range(20)]
    out = [sensor.apply(s) for s in states]
    assert out[19]["stamp"] == pytest.approx(0.14)  # 5 samples back: stamped with its own time
    assert out[19]["position"] == pytest.approx([14.1, -0.2, 1.0])
    noisy = JointStateSensor(JointNoiseSpec(position_std=0.003), seed=1, extra_position_std=0.004)
    samples = np.array([noisy.apply(states[0])["position"] for _ in range(4000)]) - np.array([0.0, 0.0, 1.0])
    assert samples.std(axis=0) == pytest.approx([0.005] * 3, rel=0.06)


def test_the_lens_shows_a_point_where_the_distorted_projection_says() -> None:
    K = np.array([[500.0, 0.0, 319.5], [0.0, 500.0, 239.5], [0.0, 0.0, 1.0]])
    cam = PinholeCamera(640, 480, K, np.array([0.2, 0.0, 0.0, 0.0, 0.0]))
    ideal_px = np.array([560.0, 400.0])
    render = np.zeros((480, 640), np.uint8)
    cv2.circle(render, (560, 400), 4, 255, -1)
    shown = LensDistortion(cam).apply(render).astype(float)
    v, u = np.nonzero(shown > 0)
    centroid = np.array([np.average(u, weights=shown[v, u]), np.average(v, weights=shown[v, u])])
    expected = cam.distort_pixels(ideal_px)[0]
    assert np.linalg.norm(expected - ideal_px) > 15.0  # far out, the lens moves it a lot
    assert np.linalg.norm(centroid - expected) < 0.5
    assert np.allclose(cam.undistort_pixels(cam.distort_pixels(ideal_px)), ideal_px, atol=1e-3)


def test_image_noise_has_its_std_and_repeats_in_a_fresh_thread() -> None:
    def noisy() -> np.ndarray:
        image = np.full((120, 160, 3), 128, np.uint8)
        out: list[np.ndarray] = []
        thread = threading.Thread(target=lambda: out.append(
            ImageDegradation(ImageErrors(noise_std=4.0, blur_px=1.0), seed=9).apply(image)))
        thread.start()
        thread.join()
        return out[0]

    a, b = noisy(), noisy()
    assert np.array_equal(a, b)
    assert a.astype(float).std() == pytest.approx(4.0, rel=0.05)


def test_the_delay_line_releases_in_order_once_due() -> None:
    line: DelayLine[int] = DelayLine(2.0)
    for t in range(4):
        line.put(float(t), t)
    assert line.take_due(1.5) == [] and line.next_due == 2.0
    assert line.take_due(3.0) == [0, 1] and line.take_due(10.0) == [2, 3] and line.next_due is None


@pytest.fixture
def client(zenoh_session: zenoh.Session) -> SimClient:
    sim_client = SimClient(zenoh_session)
    yield sim_client
    sim_client.close()


def test_lockstep_sim_drops_and_delays_frames_and_truth_carries_the_true_cameras(
        router_endpoint: str, client: SimClient) -> None:
    p = parse_perturbation({"transport": {"frame_drop": 0.3, "image_delay_s": 0.066},
                            "cameras": {"distortion_k1": 0.1, "focal_error_frac": 0.05},
                            "kinematics": {"joint_offset_rad": 0.02}})
    with running_sim(router_endpoint, perturbation=p, lockstep=True, lockstep_wait_s=5.0, seed=2) as node:
        published = client.camera("left")
        answered: set[int] = set()
        started = time.monotonic()
        for _ in range(60):  # answer every image pair as a service would
            seq = _next_image_seq(client, answered, timeout_s=5.0)
            client.send_velocity(ARM, [0.0] * 7, frame_seq=seq)
        # a dropped or still delayed frame waits for no command (5 s each otherwise)
        assert time.monotonic() - started < 30.0
        offsets = node.world.joint_offsets_rad
        true_left = node.world.camera_models()[0]
    frames = dict(client.frames)
    with_state = [k for k, f in frames.items() if f.joint_state is not None and f.truth is not None]
    with_images = {k for k, f in frames.items() if len(f.images) == 2}
    dropped = [k for k in with_state if k not in with_images and k < max(with_images)]
    assert 0.15 < len(dropped) / len(with_state) < 0.45  # about 30 % never published
    k = max(with_images)
    assert frames[k].images and frames[k].truth is not None
    truth = frames[k].truth
    assert truth["cameras"]["left"]["D"] == pytest.approx([0.1, 0, 0, 0, 0])
    assert np.allclose(truth["cameras"]["left"]["K"], true_left.K)
    assert not np.allclose(published.K, true_left.K) and not published.has_distortion
    state = frames[k].joint_state
    assert np.allclose(np.array(state["position"][:7]) - np.array(truth["q"][:7]), offsets, atol=1e-9)
    assert truth["joint_offsets_rad"] == pytest.approx(dict(zip(ARM, offsets.tolist(), strict=True)))


def _next_image_seq(client: SimClient, answered: set[int], timeout_s: float) -> int:
    """The newest image pair's seq not in `answered` (waits for one; adds it)."""
    deadline = time.monotonic() + timeout_s
    while True:
        ready = [k for k, f in list(client.frames.items()) if len(f.images) == 2 and k not in answered]
        if ready:
            answered.add(max(ready))
            return max(ready)
        assert time.monotonic() < deadline, "no image pair"
        time.sleep(0.002)
