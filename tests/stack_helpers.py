"""Helpers for tests that run a real stack (router, sim, service) and read the sim's truth."""

from __future__ import annotations

import json
import time
from typing import Any

import numpy as np

from qpservo_clients.client import ServoClient
from qpservo_clients.scenarios import Step
from qpservo_clients.scripted import click_pixels, query_cameras


def wait_for(predicate: Any, timeout_s: float) -> None:
    """Poll `predicate()` every 5 ms until it holds; fail after `timeout_s`."""
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.005)


def sim_truth(client: ServoClient, ns: str = "qpservo/panda") -> dict[str, Any]:
    """One `sim/truth` message (evaluation only)."""
    truth: dict[str, Any] = {}
    sub = client.session.declare_subscriber(f"{ns}/sim/truth", lambda s: truth.update(json.loads(s.payload.to_bytes())))
    wait_for(lambda: "objects" in truth, 20)
    sub.undeclare()
    return truth


def click_above_ball(client: ServoClient, lift_m: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """The clicks of a point `lift_m` above the ball's marker (free space: nothing to bump into)."""
    query_cameras(client.session, "qpservo/panda", 10.0)  # the service's camera model is up
    left, right = click_pixels(sim_truth(client), Step("ball", lift_m=lift_m), np.random.default_rng(0))
    return (left[0], left[1]), (right[0], right[1])
