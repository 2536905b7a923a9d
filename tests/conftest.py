"""Shared fixtures: a real Zenoh router on a free loopback port, client sessions."""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest
import zenoh

from qpservo.security.credentials import ENV_VARIABLE
from qpservo.transport import make_config
from qpservo_clients.launch import Stack

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.pop(ENV_VARIABLE, None)  # each test says whether its stack is secure, whatever the shell exports


@pytest.fixture
def router_endpoint() -> Iterator[str]:
    """A `qpservo router` process on a free loopback port; yields its endpoint."""
    with Stack() as stack:
        yield stack.endpoint


@pytest.fixture
def zenoh_session(router_endpoint: str) -> Iterator[zenoh.Session]:
    """A client session connected to the test router."""
    session = zenoh.open(make_config("client", connect=[router_endpoint]))
    try:
        yield session
    finally:
        session.close()
