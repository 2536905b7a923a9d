"""Three hosts as network namespaces (issue 17): cameras, control, operator, over mutual TLS.

    cam  10.213.7.10   router; sims panda-a, panda-b (real time)
    ctl  10.213.7.11   router joined to cam's; services panda-a, panda-b
    op   10.213.7.12   router joined to both; the operator's `qpservo target` / `status`

Every process connects to its own host's router on loopback; the routers mesh over the
private LAN (`tests/netns.py`, namespaces made and removed here). Both robots reach the
operator's targets; the control host's router is killed (SIGKILL) mid-motion: the sims
hold still (sim truth); it comes back: status is back at the operator within 5 s and the
next targets converge. Measured on the camera host: image -> command latency across hosts
against the same with the service on the camera host itself.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from netns import Hosts, netns_available

from qpservo.security.certificates import Validity
from qpservo.security.init import write_credentials
from qpservo_clients.launch import Stack
from qpservo_clients.scenarios import Step
from qpservo_clients.scripted import click_pixels
from qpservo_sim.world import World

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(netns_available() is not None, reason=f"no network namespaces: {netns_available()}")]

ROBOTS = ("panda-a", "panda-b")
RATE = ["--rate", "15"]
"""Frames per second of each sim: five sims' and services' worth of work on two cores."""
PROBE = str(Path(__file__).with_name("host_probe.py"))


def _clicks(lift_m: float) -> list[str]:
    world = World("ball-1")  # evaluation side: where the ball truly is at the start
    try:
        left, right = click_pixels(world.truth(), Step("ball", lift_m=lift_m), np.random.default_rng(0))
    finally:
        world.close()
    return ["--left", f"{left[0]:.2f},{left[1]:.2f}", "--right", f"{right[0]:.2f},{right[1]:.2f}"]


def _run(stack: Stack, *arguments: str, timeout_s: float = 120.0) -> subprocess.CompletedProcess[str]:
    """`qpservo ARGUMENTS` on `stack`'s host, as the subcommand's role, to its router."""
    command = [*stack.host, sys.executable, "-m", "qpservo_clients.cli", *arguments, "--connect", stack.endpoint]
    assert stack.secure is not None
    return subprocess.run([*command, "--secure", str(stack.secure.path)], capture_output=True, text=True,
                          timeout=timeout_s)


def _probe(stack: Stack, kind: str, name: str, seconds: float) -> dict[str, float]:
    assert stack.secure is not None
    result = subprocess.run([*stack.host, sys.executable, PROBE, kind, str(stack.secure.path), stack.endpoint,
                             f"qpservo/{name}", str(seconds)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    return dict(json.loads(result.stdout))


def _targets(op: Stack, lift_m: float) -> None:
    """Both robots reach a target the operator sends (acknowledged, then converged)."""
    clicks = _clicks(lift_m)
    assert op.secure is not None
    sent = [subprocess.Popen([*op.host, sys.executable, "-m", "qpservo_clients.cli", "target", "--name", name,
                              *clicks, "--wait", "120", "--connect", op.endpoint, "--secure", str(op.secure.path)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for name in ROBOTS]
    for name, process in zip(ROBOTS, sent, strict=True):
        out, err = process.communicate(timeout=150)
        assert process.returncode == 0, f"{name}: {err}"
        assert json.loads(out.strip().splitlines()[-1])["state"] == "converged", f"{name}: {out}"


def test_two_robots_across_three_hosts_over_tls(tmp_path: Path) -> None:
    hosts = Hosts(["cam", "ctl", "op"])
    try:
        secure = write_credentials(tmp_path / "secure", list(hosts.address.values()), Validity.days_from_now(1))
        lan = {name: f"tls/{address}:7447" for name, address in hosts.address.items()}
        cam = Stack(tmp_path / "cam", secure=secure, host=hosts.prefix("cam"), listen=[lan["cam"]])
        ctl = Stack(tmp_path / "ctl", secure=secure, host=hosts.prefix("ctl"), listen=[lan["ctl"]],
                    peers=[lan["cam"]])
        op = Stack(tmp_path / "op", secure=secure, host=hosts.prefix("op"), listen=[lan["op"]],
                   peers=[lan["cam"], lan["ctl"]])
        with cam, ctl, op:
            for name in ROBOTS:
                cam.start(f"sim-{name}", ["sim", "panda", "--name", name, "--scene", "ball-1", *RATE])
                ctl.start(f"serve-{name}", ["serve", "--robot", "panda", "--name", name])
            for name in ROBOTS:
                ready = _run(op, "status", "--name", name, "--timeout", "90")
                assert ready.returncode == 0, ready.stderr
            _targets(op, 0.2)
            across = _probe(cam, "latency", "panda-a", 4.0)

            # the control host's router dies mid-motion: the sims hold still
            clicks = _clicks(0.1)
            for name in ROBOTS:
                sent = _run(op, "target", "--name", name, *clicks)
                assert sent.returncode == 0, sent.stderr
            time.sleep(0.6)
            ctl.processes["router"].kill()
            ctl.processes["router"].wait()
            time.sleep(0.3)  # the sims' 0.1 s hold timeout, and the last command in flight
            for name in ROBOTS:
                still = _probe(cam, "still", name, 1.5)
                assert still["frames"] >= 10 and still["moved_rad"] < 1e-3, (name, still)

            # it comes back: status at the operator within 5 s, and the next targets converge
            ctl.processes.pop("router")
            restarted = time.monotonic()
            ctl.start_router()
            back = _run(op, "status", "--name", "panda-a", "--timeout", "10")
            back_s = time.monotonic() - restarted
            assert back.returncode == 0 and back_s <= 5.0, (back_s, back.stderr)
            _targets(op, 0.15)

            # the same robot kind served on the camera host itself, for comparison
            cam.start("sim-panda-c", ["sim", "panda", "--name", "panda-c", "--scene", "ball-1", *RATE])
            cam.start("serve-panda-c", ["serve", "--robot", "panda", "--name", "panda-c"])
            assert _run(op, "status", "--name", "panda-c", "--timeout", "90").returncode == 0
            local = _probe(cam, "latency", "panda-c", 4.0)
        figures = {"across_hosts": across, "one_host": local, "status_back_s": back_s}
        (tmp_path / "figures.json").write_text(json.dumps(figures))
        print(f"\nmulti-host image->command (camera host's clock): {figures}")
        assert across["n"] > 20 and local["n"] > 20
    finally:
        hosts.close()
