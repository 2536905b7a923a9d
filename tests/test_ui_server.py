"""The UI server over a real router, with a stand-in robot (camera info, images, errors) on Zenoh:
frames as JPEG over server-sent events, page requests checked and relayed on the public keys."""

from __future__ import annotations

import base64
import json
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np
import pytest
import zenoh

from qpservo.camera import PinholeCamera, look_at
from qpservo.messages import QueueReply, ServiceStatus, TargetReply, TargetRequest, encode, image_attachment
from qpservo.transport import make_config
from qpservo_clients.launch import Stack
from qpservo_clients.ui.app import UIApp
from qpservo_clients.ui.server import TOKEN_HEADER

NAME = "uitest"
NS = f"qpservo/{NAME}"
W, H = 320, 240


def info(side: str) -> dict[str, Any]:
    y = 0.15 if side == "left" else -0.15
    K = np.array([[350.0, 0.0, 159.5], [0.0, 350.0, 119.5], [0.0, 0.0, 1.0]])
    cam = PinholeCamera(W, H, K, T_parent_cam=look_at(np.array([2.0, y, 0.6]), np.array([0.4, 0.0, 0.3])))
    return cam.to_info()


@dataclass
class Robot:
    """The stand-in robot's session, every `{ns}/target` message it heard, and its `{ns}/queue`
    queryable: `queue_reply` is what it answers (None: it does not answer), `queue_asked` counts."""

    session: zenoh.Session
    heard: list[bytes] = field(default_factory=list)
    queue_reply: bytes | None = None
    queue_asked: int = 0

    def answer_target(self, query: zenoh.Query) -> None:
        """A target sent as a query (the acknowledged form): heard, and accepted as a service would."""
        payload = query.payload.to_bytes() if query.payload is not None else b""
        self.heard.append(payload)
        query.reply(f"{NS}/target", TargetReply(True, json.loads(payload)["id"]).encode())

    def answer_queue(self, query: zenoh.Query) -> None:
        self.queue_asked += 1
        if self.queue_reply is not None:
            query.reply(f"{NS}/queue", self.queue_reply)

    def publish_status(self, target_id: str | None, queue_ids: tuple[str, ...], state: str = "servoing") -> None:
        status = ServiceStatus(stamp=time.time(), state=state, target_id=target_id, queue_ids=queue_ids,
                               error=(1.0, 2.0, 3.0, 4.0))
        self.session.put(f"{NS}/status", status.encode())


@pytest.fixture(scope="module")
def endpoint() -> Iterator[str]:
    """One real router for the module (a `qpservo router` process)."""
    with Stack() as stack:
        yield stack.endpoint


@pytest.fixture(scope="module")
def robot(endpoint: str) -> Iterator[Robot]:
    """A stand-in robot: answers the camera-info queries, as a sim does, and publishes what tests ask."""
    zenoh_session = zenoh.open(make_config("client", connect=[endpoint]))
    queryables = [
        zenoh_session.declare_queryable(
            f"{NS}/camera/{side}/info",
            lambda q, side=side: q.reply(f"{NS}/camera/{side}/info", encode(info(side))))
        for side in ("left", "right")
    ]
    robot = Robot(zenoh_session)
    sub = zenoh_session.declare_subscriber(f"{NS}/target", lambda s: robot.heard.append(s.payload.to_bytes()))
    queryables.append(zenoh_session.declare_queryable(f"{NS}/queue", robot.answer_queue))
    queryables.append(zenoh_session.declare_queryable(f"{NS}/target", robot.answer_target))
    time.sleep(0.5)  # let the router learn the subscription before anything is published
    yield robot
    sub.undeclare()
    for q in queryables:
        q.undeclare()
    zenoh_session.close()


@pytest.fixture(scope="module")
def ui(endpoint: str, robot: Robot) -> Iterator[UIApp]:
    session = zenoh.open(make_config("client", connect=[endpoint]))
    app = UIApp(session, NAME, port=0, fps=20)
    deadline = time.monotonic() + 10
    while len(app.feed.cameras()) < 2:
        assert time.monotonic() < deadline, "the UI never got the camera info"
        time.sleep(0.05)
    yield app
    app.close()
    session.close()


def post(app: UIApp, action: str, body: bytes | dict[str, Any],
         headers: dict[str, str] | None = None) -> tuple[int, dict[str, Any]]:
    data = body if isinstance(body, bytes) else json.dumps(body).encode()
    request = urllib.request.Request(app.url + f"api/{action}", data=data, method="POST",
                                     headers={"Content-Type": "application/json", **(headers or {})})
    try:
        with urllib.request.urlopen(request, timeout=5) as response:
            return response.status, json.loads(response.read())
    except urllib.error.HTTPError as exc:
        return exc.code, json.loads(exc.read())


def events(app: UIApp, wanted: str, count: int, timeout_s: float = 10.0) -> list[dict[str, Any]]:
    """The first `count` events named `wanted` on /events."""
    found: list[dict[str, Any]] = []
    deadline = time.monotonic() + timeout_s
    with urllib.request.urlopen(app.url + "events", timeout=timeout_s) as stream:
        name = None
        for raw in stream:
            line = raw.decode().rstrip("\n")
            if line.startswith("event: "):
                name = line[7:]
            elif line.startswith("data: ") and name == wanted:
                found.append(json.loads(line[6:]))
                if len(found) == count:
                    return found
            assert time.monotonic() < deadline, f"only {len(found)} {wanted} events in {timeout_s} s"
    return found


def test_the_page_and_its_files_are_served(ui: UIApp) -> None:
    assert ui.url.startswith("http://127.0.0.1:")
    for path, needle in (("", b'id="canvas-left"'), ("app.js", b"EventSource"), ("style.css", b".stage")):
        with urllib.request.urlopen(ui.url + path, timeout=5) as response:
            assert needle in response.read()
    with pytest.raises(urllib.error.HTTPError):
        urllib.request.urlopen(ui.url + "secret.txt", timeout=5)


def test_frames_reach_the_page_as_jpeg_latest_only(ui: UIApp, robot: Robot) -> None:
    rgb = np.zeros((H, W, 3), np.uint8)
    rgb[:, :, 0] = 200  # red
    mono = np.full((H, W), 90, np.uint8)
    for seq in range(40):  # faster than the 20 fps cap: most are dropped
        robot.session.put(f"{NS}/camera/left/image", rgb.tobytes(), attachment=image_attachment(seq, seq / 30, rgb))
        robot.session.put(f"{NS}/camera/right/image", mono.tobytes(), attachment=image_attachment(seq, seq / 30, mono))
        time.sleep(0.005)
    frames = {f["side"]: f for f in events(ui, "frame", 2)}
    assert set(frames) == {"left", "right"}
    assert frames["left"]["seq"] > 10, "the newest frame, not the first, is what the page gets"
    left = cv2.imdecode(np.frombuffer(base64.b64decode(frames["left"]["jpeg"]), np.uint8), cv2.IMREAD_COLOR)
    right = cv2.imdecode(np.frombuffer(base64.b64decode(frames["right"]["jpeg"]), np.uint8), cv2.IMREAD_UNCHANGED)
    assert left.shape == (H, W, 3) and abs(int(left[..., 2].mean()) - 200) < 4  # BGR: red is channel 2
    assert right.shape[:2] == (H, W) and abs(int(right.mean()) - 90) < 4


def test_the_epipolar_matrix_is_sent_with_the_cameras(ui: UIApp) -> None:
    cameras = events(ui, "cameras", 1)[0]
    assert cameras["left"]["width"] == W and cameras["F_reason"] is None
    assert np.asarray(cameras["F"]).shape == (3, 3)


def heard_after(robot: Robot, count: int, timeout_s: float = 5.0) -> list[dict[str, Any]]:
    """The `{ns}/target` messages after the first `count` (waits for one, up to `timeout_s`)."""
    deadline = time.monotonic() + timeout_s
    while len(robot.heard) <= count and time.monotonic() < deadline:
        time.sleep(0.02)
    return [json.loads(m) for m in robot.heard[count:]]


def test_a_good_target_goes_out_on_the_public_key(ui: UIApp, robot: Robot) -> None:
    before = len(robot.heard)
    code, answer = post(ui, "target", {"left": [100.5, 80], "right": [90, 81], "angle_deg": 30,
                                       "mode": "queue", "on_arrival": "close", "tolerance_px": 1.5})
    assert code == 200 and answer["ok"], answer
    messages = heard_after(robot, before)
    assert len(messages) == 1
    message = messages[0]
    assert message == {"id": answer["id"], "left": [100.5, 80.0], "right": [90.0, 81.0], "angle_deg": 30.0,
                       "mode": "queue", "on_arrival": "close", "tolerance_px": 1.5}


@pytest.mark.parametrize("body,reason", [
    ({"left": [400, 80], "right": [90, 81]}, "outside the 320x240 image"),
    ({"left": [-3, 80], "right": [90, 81]}, "outside"),
    ({"left": [100, 80]}, "right view"),
    ({"right": [100, 80]}, "left view"),
    ({"left": [100, 80], "right": [90, 81], "angle_deg": "abc"}, "angle_deg must be a number"),
    ({"left": [100, 80], "right": [90, 81], "mode": "now"}, "mode must be one of"),
    ({"left": [100, 80], "right": [90, 81], "tolerance_px": 0}, "tolerance_px must be in"),
    (b'{"left": [100, 80], "right": [90, 81], "angle_deg": NaN}', "must be finite"),
    (b"{not json", "malformed JSON"),
])
def test_bad_targets_are_refused_with_a_reason_and_never_sent(ui: UIApp, robot: Robot,
                                                              body: Any, reason: str) -> None:
    before = len(robot.heard)
    code, answer = post(ui, "target", body)
    assert code == 400 and not answer["ok"]
    assert reason in answer["error"]
    assert heard_after(robot, before, timeout_s=0.3) == []


def test_other_actions_are_checked_too(ui: UIApp) -> None:
    assert post(ui, "gripper", {"action": "wiggle"})[0] == 400
    assert post(ui, "gripper", {"action": "close"})[0] == 200
    assert post(ui, "launch", {})[1]["error"].startswith("unknown action")
    assert post(ui, "stop", b"x" * 70000)[0] == 400
    assert post(ui, "clear_queue", {})[1] == {"ok": True, "action": "clear_queue", "cleared": 0,
                                              "server_ms": pytest.approx(0, abs=50)}


def test_service_errors_are_relayed_to_the_page(ui: UIApp, robot: Robot) -> None:
    robot.session.put(f"{NS}/errors", encode({"stamp": 1.0, "key": f"{NS}/target", "reason": "left pixel is outside"}))
    rejected = events(ui, "rejected", 1)[0]
    assert rejected["reason"] == "left pixel is outside" and rejected["source"] == "service"


def queue_target(target_id: str, angle_deg: float | None = None) -> TargetRequest:
    return TargetRequest(target_id, (10.0, 10.0), (12.0, 10.0), angle_deg, "queue", None, 2.0)


def queue_reply(*targets: TargetRequest) -> bytes:
    """What a service answers on `{ns}/queue`: the active target, then the queue."""
    return QueueReply(targets[0] if targets else None, targets[1:]).encode()


def wait_for(predicate: Any, what: str, timeout_s: float = 5.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, f"no {what} within {timeout_s} s"
        time.sleep(0.02)


def listing_when(ui: UIApp, predicate: Any) -> dict[str, Any]:
    """The page's queue listing once `predicate(listing)` holds."""
    wait_for(lambda: predicate(ui.hub.get("targets") or {}), "queue listing as expected")
    return dict(ui.hub.get("targets"))


def test_the_queue_listing_is_the_services_asked_when_its_ids_change(ui: UIApp, robot: Robot) -> None:
    a, b, c = queue_target("a"), queue_target("b", 45.0), queue_target("c")
    robot.queue_reply = queue_reply(a, b, c)
    robot.publish_status("a", ("b", "c"))
    listing = listing_when(ui, lambda t: [q["id"] for q in t.get("queue", [])] == ["b", "c"])
    assert listing["active"]["id"] == "a" and listing["active"]["left"] == [10.0, 10.0]
    assert listing["queue"][0]["angle_deg"] == 45.0
    # the same ids again: nothing to ask
    asked = robot.queue_asked
    for _ in range(5):
        robot.publish_status("a", ("b", "c"))
    time.sleep(0.3)
    assert robot.queue_asked == asked
    # a arrived: b is active, c waits (asked again)
    robot.queue_reply = queue_reply(b, c)
    robot.publish_status("b", ("c",))
    wait_for(lambda: ui.hub.get("status")["target_id"] == "b", "the new status on the page")
    listing = ui.hub.get("targets")  # already listed when the page gets the status naming it
    assert listing["active"]["id"] == "b" and listing["active"]["angle_deg"] == 45.0
    assert [q["id"] for q in listing["queue"]] == ["c"]
    assert robot.queue_asked == asked + 1


def test_clear_queue_resends_the_active_target_the_service_listed(ui: UIApp, robot: Robot) -> None:
    a, b = queue_target("ca", 30.0), queue_target("cb")
    robot.queue_reply = queue_reply(a, b)
    robot.publish_status("ca", ("cb",))
    listing_when(ui, lambda t: (t.get("active") or {}).get("id") == "ca")
    before = len(robot.heard)
    code, answer = post(ui, "clear_queue", {})
    assert code == 200 and answer["cleared"] == 1 and answer["id"] == "ca", answer
    assert heard_after(robot, before) == [{"id": "ca", "left": [10.0, 10.0], "right": [12.0, 10.0], "angle_deg": 30.0,
                                           "mode": "replace", "on_arrival": None, "tolerance_px": 2.0}]


def test_a_service_without_the_queue_queryable_gets_its_ids_listed(ui: UIApp, robot: Robot) -> None:
    robot.queue_reply = None  # an older service: no answer
    robot.publish_status("x", ("y", "z"), state="halted")
    listing = listing_when(ui, lambda t: (t.get("active") or {}).get("id") == "x")
    assert listing == {"active": {"id": "x"}, "queue": [{"id": "y"}, {"id": "z"}]}
    code, answer = post(ui, "clear_queue", {})  # nothing to re-send it from
    assert code == 400 and f"{NS}/queue" in answer["error"]


def test_a_status_that_does_not_decode_is_reported_not_shown(ui: UIApp, robot: Robot) -> None:
    robot.publish_status("s", ())
    listing_when(ui, lambda t: (t.get("active") or {}).get("id") == "s")
    robot.session.put(f"{NS}/status", encode({"stamp": 3.0, "state": "dancing", "target_id": "bad"}))
    wait_for(lambda: [r for r in ui.hub.events("rejected") if r["key"] == f"{NS}/status"], "a report on the page")
    rejected = [r for r in ui.hub.events("rejected") if r["key"] == f"{NS}/status"]
    assert "state must be one of" in rejected[0]["reason"] and rejected[0]["source"] == "ui"
    status = ui.feed.status()
    assert status is not None and status.target_id == "s"  # the last good status stays
    # the page's ServoClient (same session) ignored it too, and says why
    wait_for(ui.client.rejected_statuses, "the client to count it")
    assert "state must be one of" in ui.client.rejected_statuses()[0]
    client_status = ui.client.status
    assert client_status is not None and client_status.target_id == "s"


def test_with_an_operator_token_every_action_must_carry_it(endpoint: str, robot: Robot) -> None:
    session = zenoh.open(make_config("client", connect=[endpoint]))
    app = UIApp(session, NAME, port=0, operator_token="s3cret-token")
    try:
        heard = len(robot.heard)
        for headers in (None, {TOKEN_HEADER: "wrong"}, {TOKEN_HEADER: ""}):
            code, answer = post(app, "target", {"left": [100, 100], "right": [90, 100]}, headers)
            assert code == 401 and answer["token_required"] and "operator token" in answer["error"]
        time.sleep(0.3)
        assert len(robot.heard) == heard  # nothing went out
        code, answer = post(app, "stop", {}, {TOKEN_HEADER: "s3cret-token"})
        assert code == 200 and answer["ok"]
        with urllib.request.urlopen(app.url + "api/state", timeout=5) as response:  # reading needs no token
            assert json.loads(response.read())["ns"] == NS
    finally:
        app.close()
        session.close()
