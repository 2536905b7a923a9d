"""End to end: real `qpservo router / sim / serve` processes over a real Zenoh router."""

from __future__ import annotations

import json
import math
import os
import signal
import time
from typing import Any

import cv2
import numpy as np
import pytest
import zenoh
from stack_helpers import click_above_ball, sim_truth, wait_for

from qpservo.messages import ServiceStatus, encode, encode_joint_state, image_attachment
from qpservo_clients.client import ServoClient
from qpservo_clients.evaluation import MAX_SSE_PX
from qpservo_clients.launch import Stack
from qpservo_clients.report import results
from qpservo_clients.scenarios import SCENARIOS, Scenario, Step
from qpservo_clients.scripted import run_scenario
from qpservo_sim.world import World

pytestmark = pytest.mark.slow


def test_demo_grasps_and_lifts_the_ball() -> None:
    record = run_scenario(SCENARIOS["panda-ball"], seed=1)
    summary = results(record)
    assert record.finished, record.failure
    for target in summary["targets"]:
        assert target["reached"]
        assert max(target["final_error_px"]) <= 2.0  # measured: the stopping rule
        assert max(target["true_error_px"]["mean"]) <= MAX_SSE_PX  # true, over the hold
    assert summary["lift"]["held"] and summary["lift"]["rise_m"] > 0.1


def test_queued_targets_are_visited_in_order() -> None:
    scenario = Scenario("queue", "panda", "ball-1",
                        (Step("ball", lift_m=0.20, label="high"), Step("ball", lift_m=0.08, label="low")), "-")
    record = run_scenario(scenario, seed=2)
    assert record.finished, record.failure
    servoing = [s for s in record.statuses if s.state == "servoing"]
    order = [s.target_id for s in servoing]
    first_low = order.index("1-low")
    assert "0-high" in order[:first_low] and "0-high" not in order[first_low:]
    # the status carries the queue behind the active target
    assert {s.queue_ids for s in servoing if s.target_id == "0-high"} == {("1-low",)}
    assert {s.queue_ids for s in servoing if s.target_id == "1-low"} == {()}
    for target in results(record)["targets"]:
        assert target["reached"] and max(target["final_error_px"]) <= 2.0
        assert max(target["true_error_px"]["mean"]) <= MAX_SSE_PX


def test_the_status_after_the_last_arrival_of_an_angle_target_is_in_degrees() -> None:
    """While servoing, an angle error beyond pi/2 can only be degrees (a line's angle error is
    wrapped to [-90, 90) deg); once the last target is reached (the service brakes and holds),
    every status repeats the arrival's error, so its angles stay in degrees too."""
    scenario = Scenario("angle", "panda", "keyboard-box",
                        (Step("keyboard_box", angle_deg=30.0, lift_m=0.08, label="approach"),), "-")
    record = run_scenario(scenario, seed=0)
    assert record.finished, record.failure
    mine = [s for s in record.statuses if s.target_id == "0-approach" and s.error]
    assert all(len(s.error) == 6 for s in mine)
    servoing = [max(abs(s.error[2]), abs(s.error[5])) for s in mine if s.state == "servoing"]
    assert max(servoing) > 10.0, f"the angle error is not in degrees while servoing: {servoing[:5]}"
    converged = [s for s in mine if s.state == "converged"]
    assert len(converged) >= 3, "too few statuses after the arrival to judge"
    arrival = converged[0]
    assert 0.01 < max(abs(arrival.error[2]), abs(arrival.error[5])) <= 2.0, arrival.error
    assert all(s.error == arrival.error for s in converged[1:]), [s.error for s in converged[:3]]


def test_stale_images_halt_within_0_3_s_and_motion_resumes() -> None:
    with Stack() as stack:
        sim = stack.start("sim", ["sim", "panda", "--scene", "ball-1"])  # real time
        stack.start("serve", ["serve", "--robot", "panda"])
        with ServoClient(connect=[stack.endpoint]) as client:
            commands: list[tuple[float, list[float]]] = []
            sub = client.session.declare_subscriber(
                "qpservo/panda/command/joint_velocity",
                lambda s: commands.append((time.monotonic(), json.loads(s.payload.to_bytes())["velocity"])),
            )
            client.wait_until(lambda s: s.state == "idle", 60)
            left, right = click_above_ball(client, 0.2)  # free space: nothing to bump into
            client.send_target(left, right)
            client.wait_until(lambda s: s.state == "servoing" and s.error_norm_px > 50, 10)
            frozen_at = time.monotonic()
            os.kill(sim.pid, signal.SIGSTOP)
            halted = client.wait_until(lambda s: s.state == "halted", 2.0)
            halted_after_s = time.monotonic() - frozen_at
            assert halted.reason == "stale_images"
            assert halted_after_s <= 0.3
            wait_for(lambda: commands and commands[-1][0] > frozen_at and max(map(abs, commands[-1][1])) == 0.0, 1.0)
            assert commands[-1][0] - frozen_at <= 0.5, "zero velocity soon after the halt"
            os.kill(sim.pid, signal.SIGCONT)
            client.wait_until(lambda s: s.state == "servoing", 3.0)
            final = client.wait_until(lambda s: s.state == "converged", 30.0)
            assert final.error_norm_px <= 2.0 * math.sqrt(2)
            sub.undeclare()


class FakeCameras:
    """The test plays the sim: real MuJoCo renders, published as the sim would, with an
    optional occluder painted over one fingertip marker in the left image."""

    def __init__(self, session: zenoh.Session, ns: str) -> None:
        self.world = World("ball-1")
        self.session, self.ns = session, ns
        self.cameras = self.world.camera_models()
        self.seq = 0
        self.occlude = False
        self.queryables = [
            session.declare_queryable(f"{ns}/camera/{side}/info", self._answer(f"{ns}/camera/{side}/info", cam))
            for side, cam in zip(("left", "right"), self.cameras, strict=True)
        ]

    @staticmethod
    def _answer(key: str, camera: Any) -> Any:
        payload = encode(camera.to_info())
        return lambda query: query.reply(key, payload)

    def publish(self) -> None:
        left, right = self.world.render_stereo()
        if self.occlude:
            left = left.copy()
            tip = self.world.truth()["fingertips"]["fingertip_left"]["px"]["left"]
            cv2.circle(left, (round(tip[0]), round(tip[1])), 14, (90, 90, 95), -1)  # a grey occluder
        for side, image in (("left", left), ("right", right)):
            self.session.put(f"{self.ns}/camera/{side}/image", image.tobytes(),
                             attachment=image_attachment(self.seq, self.world.time_s, image))
        js = self.world.joint_state()
        self.session.put(f"{self.ns}/joint_state",
                         encode_joint_state(self.world.time_s, self.seq, js["name"], js["position"], js["velocity"]))
        self.seq += 1


def test_hidden_fingertip_halts_with_feature_lost_and_resumes() -> None:
    with Stack() as stack:
        stack.start("serve", ["serve", "--robot", "panda", "--name", "occl"])
        with ServoClient(name="occl", connect=[stack.endpoint]) as client:
            cams = FakeCameras(client.session, "qpservo/occl")

            def stream_until(state: str, timeout_s: float) -> ServiceStatus:
                deadline = time.monotonic() + timeout_s
                while time.monotonic() < deadline:
                    cams.publish()
                    time.sleep(1 / 30)
                    status = client.status
                    if status is not None and status.state == state:
                        return status
                raise AssertionError(f"no {state!r} within {timeout_s} s; last status {client.status}")

            try:
                stream_until("idle", 60)
                marker = cams.world.truth()["objects"]["ball"]["marker_px"]
                client.send_target(marker["left"], marker["right"])
                stream_until("servoing", 5)
                cams.occlude = True
                assert stream_until("halted", 2).reason == "feature_lost"
                cams.occlude = False
                stream_until("servoing", 2)
            finally:
                cams.world.close()


def hostile_payloads(key: str, n: int, rng: np.random.Generator) -> list[tuple[bytes, bytes | None]]:
    """`n` malformed or hostile (payload, attachment) pairs for one input key."""
    huge = json.dumps({"left": [1.0] * 20000, "right": [1.0, 2.0]}).encode()
    common: list[bytes] = [b"{", b"\xff\xfe", b"[1, 2]", b"null", b"42", b'"text"', huge, b"{" * 70000]
    by_key: dict[str, list[bytes]] = {
        "target": [b"", b'{"left": [1, 2]}', b'{"left": "a", "right": [1, 2]}', b'{"left": [NaN, 1], "right": [1, 2]}',
                   b'{"left": [1, 2], "right": [1e9, 2]}', b'{"left": [-50, 2], "right": [1, 2]}',
                   b'{"left": [1, 2], "right": [1, 2], "mode": "sideways"}',
                   b'{"left": [1, 2], "right": [1, 2], "angle_deg": Infinity}',
                   b'{"left": [1, 2], "right": [1, 2], "tolerance_px": -1}',
                   b'{"left": [1, 2, 3], "right": [1, 2]}', b'{"left": [true, 2], "right": [1, 2]}',
                   b'{"left": [1, 2], "right": [1, 2], "on_arrival": "explode"}'],
        "gripper": [b"", b'{"action": "wave"}', b'{"action": 1}', b'{"act": "open"}'],
        "stop": [],
        "resume": [],
        "joint_state": [b'{"name": ["joint1"], "position": [0], "velocity": [0]}',
                        b'{"name": "joint1", "position": [0]}',
                        json.dumps({"name": [f"joint{i}" for i in range(1, 8)] + ["bogus"],
                                    "position": [0.0] * 8, "velocity": [0.0] * 8}).encode(),
                        json.dumps({"name": [f"joint{i}" for i in range(1, 8)], "position": [0.0] * 6}).encode(),
                        json.dumps({"name": [f"joint{i}" for i in range(1, 8)],
                                    "position": [float("nan")] * 7}).encode(),
                        json.dumps({"name": ["joint1"] * 7, "position": [0.0] * 7}).encode()],
    }
    if key.endswith("image"):
        good = {"seq": 1, "stamp": 0.0, "width": 640, "height": 480, "encoding": "rgb8"}
        attachments = [None, b"{", json.dumps({**good, "encoding": "bgr16"}).encode(),
                       json.dumps({**good, "width": 10**6}).encode(), json.dumps({**good, "seq": -3}).encode(),
                       json.dumps({**good, "height": "480"}).encode(), json.dumps(good).encode()]
        return [(bytes(int(rng.integers(0, 5000))), attachments[i % len(attachments)]) for i in range(n)]
    if key.endswith("info"):
        K = [[500, 0, 320], [0, 500, 240], [0, 0, 1]]
        good_info = {"width": 640, "height": 480, "K": K, "D": [0] * 5, "parent_frame": "world",
                     "T_parent_camera": np.eye(4).tolist()}
        bad = [{**good_info, "K": [[0, 0, 0]] * 3}, {**good_info, "T_parent_camera": np.zeros((4, 4)).tolist()},
               {**good_info, "width": -1}, {k: v for k, v in good_info.items() if k != "K"},
               {**good_info, "D": [float("nan")] * 5}]
        infos = [json.dumps(b).encode() for b in bad] + common
        return [(infos[i % len(infos)], None) for i in range(n)]
    options = by_key[key.rsplit("/", 1)[1]] + common
    return [(options[i % len(options)], None) for i in range(n)]


def test_hostile_input_is_rejected_one_error_each_and_service_keeps_working() -> None:
    keys = ["target", "gripper", "stop", "resume", "joint_state", "camera/left/image", "camera/right/image",
            "camera/left/info", "camera/right/info"]
    rng = np.random.default_rng(0)
    with Stack() as stack:
        stack.start("sim", ["sim", "panda", "--scene", "ball-1", "--lockstep"])
        stack.start("serve", ["serve", "--robot", "panda"])
        with ServoClient(connect=[stack.endpoint]) as client:
            client.wait_until(lambda s: s.state == "idle", 60)
            sent = 0
            for key in keys:
                for payload, attachment in hostile_payloads(f"qpservo/panda/{key}", 200, rng):
                    client.session.put(f"qpservo/panda/{key}", payload, attachment=attachment,
                                       congestion_control=zenoh.CongestionControl.BLOCK)
                    sent += 1
            errors = client.wait_for_errors(sent, 60)
            assert len(errors) == sent
            counted = {k: sum(e["key"] == f"qpservo/panda/{k}" for e in errors) for k in keys}
            assert counted == dict.fromkeys(keys, 200)
            assert all(isinstance(e["reason"], str) and e["reason"] for e in errors)
            # nothing crashed: a valid target still converges
            stack.check_alive()
            marker = sim_truth(client)["objects"]["ball"]["marker_px"]
            target_id = client.send_target(marker["left"], marker["right"])
            final = client.wait_until(lambda s: s.target_id == target_id and s.state == "converged", 60)
            assert final.error_norm_px <= 2.0 * math.sqrt(2)
            # the Panda's cameras are fixed: the target stays where it was clicked
            assert np.allclose(final.target_px, [marker["left"], marker["right"]])
            stages = final.stages_ms
            assert set(stages) == {"wait", "perception", "control", "publish"}
            assert all(v >= 0.0 for v in stages.values()) and sum(stages.values()) == pytest.approx(final.latency_ms)
            assert client.rejected_statuses() == []
