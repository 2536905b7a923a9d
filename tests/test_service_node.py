"""`ServoNode` in this process on a real router: the `{ns}/queue` queryable answers the
service's own view of its targets, and bad control input gets its `{ns}/errors` entry."""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import pytest
import zenoh

from qpservo.config import load_config
from qpservo.messages import TargetReply, decode_target, encode, encode_target
from qpservo.robot import RobotSpec
from qpservo.service.node import ServoNode
from qpservo.transport import make_config
from qpservo_clients.client import ServoClient, ServoTimeoutError, TargetRefusedError
from qpservo_sim.kinematic import stereo_cameras

NAME = "nodetest"
NS = f"qpservo/{NAME}"


@pytest.fixture
def node(router_endpoint: str, zenoh_session: zenoh.Session) -> Iterator[ServoNode]:
    """A running node whose camera info a stand-in camera pair answers."""
    cameras = zip(("left", "right"), stereo_cameras(), strict=True)
    infos = {f"{NS}/camera/{side}/info": encode(camera.to_info()) for side, camera in cameras}
    queryables = [zenoh_session.declare_queryable(key, _replier(key, info)) for key, info in infos.items()]
    session = zenoh.open(make_config("client", connect=[router_endpoint]))
    spec = RobotSpec.load("panda")
    service = ServoNode(session, spec, load_config(spec.default_config_path), NAME)
    stop = threading.Event()
    worker = threading.Thread(target=service.run, args=(stop,))
    worker.start()
    try:
        yield service
    finally:
        stop.set()
        worker.join(5.0)
        service.close()
        session.close()
        for queryable in queryables:
            queryable.undeclare()


def _replier(key: str, payload: bytes) -> Callable[[zenoh.Query], None]:
    return lambda query: query.reply(key, payload)


def _queue(session: zenoh.Session) -> dict[str, Any]:
    replies = [r.ok for r in session.get(f"{NS}/queue", timeout=2.0) if r.ok is not None]
    assert len(replies) == 1, "one service answers"
    return dict(json.loads(replies[0].payload.to_bytes()))


def _until(session: zenoh.Session, predicate: Any, timeout_s: float = 5.0) -> dict[str, Any]:
    deadline = time.monotonic() + timeout_s
    while True:
        listing = _queue(session)
        if predicate(listing) or time.monotonic() > deadline:
            return listing
        time.sleep(0.02)


def _target(target_id: str, mode: str, **fields: Any) -> bytes:
    return json.dumps({"id": target_id, "left": [320.0, 250.0], "right": [300.0, 250.0], "mode": mode,
                       **fields}).encode()


def test_the_queue_queryable_answers_the_active_target_and_the_queue_in_order(
        node: ServoNode, zenoh_session: zenoh.Session) -> None:
    assert _queue(zenoh_session) == {"active": None, "queue": []}
    _until(zenoh_session, lambda _: node.core.controller is not None)  # camera info taken
    sent = {"a": _target("a", "replace", on_arrival="close"), "b": _target("b", "queue", angle_deg=10.0),
            "c": _target("c", "queue", tolerance_px=1.5)}
    for payload in sent.values():
        zenoh_session.put(f"{NS}/target", payload)
    listing = _until(zenoh_session, lambda q: len(q["queue"]) == 2)
    as_encoded = {k: json.loads(encode_target(decode_target(p, [(640, 480)] * 2, k))) for k, p in sent.items()}
    assert listing == {"active": as_encoded["a"], "queue": [as_encoded["b"], as_encoded["c"]]}
    zenoh_session.put(f"{NS}/target", _target("d", "replace"))
    listing = _until(zenoh_session, lambda q: q["active"] is not None and q["active"]["id"] == "d")
    assert (listing["active"]["id"], listing["queue"]) == ("d", [])


def test_a_bad_target_gets_an_error_and_leaves_the_queue(node: ServoNode, zenoh_session: zenoh.Session) -> None:
    errors: list[dict[str, Any]] = []
    sub = zenoh_session.declare_subscriber(f"{NS}/errors", lambda s: errors.append(json.loads(s.payload.to_bytes())))
    _until(zenoh_session, lambda _: node.core.controller is not None)
    zenoh_session.put(f"{NS}/target", _target("a", "replace"))
    zenoh_session.put(f"{NS}/target", _target("b", "queue"))
    _until(zenoh_session, lambda q: len(q["queue"]) == 1)
    zenoh_session.put(f"{NS}/target", b'{"left": [1, 2], "right": [1e9, 2]}')
    deadline = time.monotonic() + 5.0
    while not errors and time.monotonic() < deadline:
        time.sleep(0.01)
    sub.undeclare()
    assert [e["key"] for e in errors] == [f"{NS}/target"] and "outside" in errors[0]["reason"]
    listing = _queue(zenoh_session)
    assert (listing["active"]["id"], [t["id"] for t in listing["queue"]]) == ("a", ["b"])


def test_servo_client_reads_the_queue_as_typed_targets(node: ServoNode, router_endpoint: str) -> None:
    with ServoClient(name=NAME, connect=[router_endpoint]) as client:
        deadline = time.monotonic() + 5.0
        while node.core.controller is None and time.monotonic() < deadline:
            time.sleep(0.02)
        client.send_target((320.0, 250.0), (300.0, 250.0), target_id="a", on_arrival="close")
        client.send_target((330.0, 240.0), (310.0, 240.0), angle_deg=20.0, mode="queue", target_id="b")
        while len(client.queue().queue) < 1 and time.monotonic() < deadline:
            time.sleep(0.02)
        reply = client.queue()
    assert reply.active is not None and (reply.active.id, reply.active.on_arrival) == ("a", "close")
    assert [(t.id, t.angle_deg, t.left_px) for t in reply.queue] == [("b", 20.0, (330.0, 240.0))]


def test_a_target_sent_as_a_query_is_acknowledged_accepted_with_the_queue_or_refused_with_the_reason(
        node: ServoNode, router_endpoint: str) -> None:
    with ServoClient(name=NAME, connect=[router_endpoint]) as client:
        deadline = time.monotonic() + 5.0
        while node.core.controller is None and time.monotonic() < deadline:
            time.sleep(0.02)
        first = client.send_target((320.0, 250.0), (300.0, 250.0), target_id="a")
        replies = [r.ok for r in client.session.get(f"{NS}/target", payload=_target("b", "queue"), timeout=2.0)
                   if r.ok is not None]
        assert first == "a" and len(replies) == 1
        assert TargetReply.decode(replies[0].payload.to_bytes()) == TargetReply(True, "b", ("b",))
        with pytest.raises(TargetRefusedError, match="outside the 640x480 image"):
            client.send_target((1e4, 250.0), (300.0, 250.0), mode="queue")
        assert [t.id for t in client.queue().queue] == ["b"], "a refused target changes nothing"


def test_send_target_fails_clearly_when_no_service_answers(router_endpoint: str) -> None:
    with ServoClient(name="nobody", connect=[router_endpoint]) as client:
        started = time.monotonic()
        with pytest.raises(ServoTimeoutError, match=r"no service answered qpservo/nobody/target within 0\.5 s"):
            client.send_target((1.0, 2.0), (3.0, 4.0), timeout_s=0.5)
        assert time.monotonic() - started < 2.0
