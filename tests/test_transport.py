"""The router fixture and session helpers work over real loopback Zenoh."""

import json
import threading

import pytest
import zenoh

from qpservo.errors import InvalidConfigError
from qpservo.transport import make_config, namespace


def test_pub_sub_through_router(router_endpoint: str, zenoh_session: zenoh.Session) -> None:
    got = threading.Event()
    payloads: list[bytes] = []

    def on_sample(sample: zenoh.Sample) -> None:
        payloads.append(sample.payload.to_bytes())
        got.set()

    other = zenoh.open(make_config("client", connect=[router_endpoint]))
    try:
        sub = zenoh_session.declare_subscriber("qpservo/test/ping", on_sample)
        for _ in range(50):
            other.put("qpservo/test/ping", json.dumps({"n": 1}))
            if got.wait(0.1):
                break
        sub.undeclare()
    finally:
        other.close()
    assert payloads and json.loads(payloads[0]) == {"n": 1}


def test_config_defaults_are_loopback_and_no_multicast() -> None:
    conf = make_config("client")
    assert json.loads(conf.get_json("connect/endpoints")) == ["tcp/127.0.0.1:7447"]
    assert json.loads(conf.get_json("scouting/multicast/enabled")) is False


def test_bad_mode_and_name_are_refused() -> None:
    with pytest.raises(InvalidConfigError, match="client, peer or router"):
        make_config("server")
    with pytest.raises(InvalidConfigError, match="key chunk"):
        namespace("a/b")
    assert namespace("panda") == "qpservo/panda"
