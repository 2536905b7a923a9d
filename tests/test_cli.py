"""The `qpservo` command line: every subcommand listed, only the one that runs imported."""

from __future__ import annotations

import subprocess
import sys

from qpservo_clients.cli import SUBCOMMANDS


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
