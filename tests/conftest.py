"""Shared fixtures: a real Zenoh router on a free loopback port, client sessions."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Iterator

import pytest
import zenoh

from qpservo.transport import free_loopback_endpoint, make_config

os.environ.setdefault("MUJOCO_GL", "egl")


def wait_for_router(endpoint: str, timeout_s: float = 10.0) -> None:
    """Block until a client session can open against `endpoint`."""
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            zenoh.open(make_config("client", connect=[endpoint])).close()
            return
        except Exception:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)


@pytest.fixture
def router_endpoint() -> Iterator[str]:
    """A `qpservo router` process on a free loopback port; yields its endpoint."""
    endpoint = free_loopback_endpoint()
    proc = subprocess.Popen(
        [sys.executable, "-m", "qpservo.cli", "router", "--listen", endpoint],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    try:
        wait_for_router(endpoint)
        yield endpoint
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()


@pytest.fixture
def zenoh_session(router_endpoint: str) -> Iterator[zenoh.Session]:
    """A client session connected to the test router."""
    session = zenoh.open(make_config("client", connect=[router_endpoint]))
    try:
        yield session
    finally:
        session.close()
