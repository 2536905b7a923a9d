"""The `qpservo` command line: every subcommand listed, only the one that runs imported."""

from __future__ import annotations

import json
import subprocess
import sys
import time

import zenoh

from qpservo.messages import QPStatus, ServiceStatus
from qpservo.transport import make_config
from qpservo_clients.cli import SUBCOMMANDS
from qpservo_clients.launch import Stack


def _modules_after(*args: str) -> subprocess.CompletedProcess[str]:
    """Run `qpservo ARGS` in a fresh interpreter; stdout ends with which heavy modules it imported."""
    script = ("import atexit, sys; atexit.register(lambda: print(sorted(m for m in ('matplotlib', 'qpservo_sim') "
              f"if m in sys.modules))); from qpservo_clients.cli import main; sys.exit(main({list(args)!r}))")
    return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)


def test_help_lists_every_subcommand() -> None:
    done = subprocess.run([sys.executable, "-m", "qpservo_clients.cli", "--help"], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0
    for name in SUBCOMMANDS:
        assert name in done.stdout


def test_a_subcommand_imports_only_its_own_module() -> None:
    # `status` must not pay for the demo's plots (matplotlib) nor the sim (MuJoCo worlds)
    done = _modules_after("status", "--help")
    assert done.returncode == 0, done.stderr
    assert "--follow" in done.stdout
    assert done.stdout.strip().endswith("[]"), done.stdout
    assert _modules_after("--help").stdout.strip().endswith("['matplotlib', 'qpservo_sim']")  # all of them


def test_an_unknown_subcommand_says_what_was_expected() -> None:
    done = subprocess.run([sys.executable, "-m", "qpservo_clients.cli", "serve-all"], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 2
    assert "invalid choice: 'serve-all'" in done.stderr and "status" in done.stderr


def _status_printed(endpoint: str, status: ServiceStatus, *flags: str) -> str:
    """What `qpservo status FLAGS` prints while a stand-in service publishes `status` at 20 Hz."""
    with zenoh.open(make_config("client", connect=[endpoint])) as session:
        command = [sys.executable, "-m", "qpservo_clients.cli", "status", "--name", "clitest", "--connect", endpoint,
                   "--timeout", "20", *flags]
        with subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) as process:
            while process.poll() is None:
                session.put("qpservo/clitest/status", status.encode())
                time.sleep(0.05)
            out, err = process.communicate()
    assert process.returncode == 0, err
    return out


def test_status_prints_the_fields_or_the_wire_json() -> None:
    status = ServiceStatus(stamp=12.5, state="halted", reason="feature_lost", target_id="a", queue_ids=("b", "c"),
                           error=(1.0, -2.0, 3.5, 0.5, 1.5, -4.0), error_norm_px=3.25, initial_error_norm_px=80.0,
                           frame_seq=41, qp=QPStatus("osqp", 120.0, ("joint_velocity",)))
    with Stack() as stack:
        printed = json.loads(_status_printed(stack.endpoint, status, "--json"))
        assert printed == json.loads(status.encode())
        assert printed["queue"] == 2 and printed["queue_ids"] == ["b", "c"]
        plain = _status_printed(stack.endpoint, status).strip()
    assert plain == ("halted (feature_lost) target=a queue=2 [b,c] |e|=3.25px (start 80.0) frame=41 "
                     "qp=osqp 120us active=joint_velocity")


def test_a_stack_whose_port_is_taken_draws_another_instead_of_sharing_that_router() -> None:
    with Stack() as first:
        second = Stack()
        second.endpoint = first.endpoint  # as two runs that picked the same free port
        with second:
            assert second.endpoint != first.endpoint
            assert second.processes["router"].poll() is None
