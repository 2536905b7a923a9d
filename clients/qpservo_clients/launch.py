"""Start and stop the processes of a run: a router on a free loopback port, a sim, a service.

Used by `qpservo demo`, `qpservo eval`, the UI and the end-to-end tests, so they all
run the real commands (`python -m qpservo_clients.cli ...`) over a real router. With a
`SecureDir`, every process (and every session the caller opens with `identity(role)`)
runs as its role of the table over mutual TLS, the router enforcing the access control.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from types import TracebackType

from qpservo.errors import QPServoError
from qpservo.security.credentials import ENV_VARIABLE, Identity, SecureDir, secure_dir
from qpservo.transport import free_loopback_endpoint, open_client


class LaunchError(QPServoError):
    """A child process did not start or died."""


def wait_for_router(endpoint: str, timeout_s: float = 15.0, identity: Identity | None = None) -> None:
    """Block until a client session (as `identity` when secure) can open against `endpoint`."""
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            open_client([endpoint], identity=identity).close()
            return
        except Exception as exc:
            if time.monotonic() > deadline:
                raise LaunchError(f"no Zenoh router answered on {endpoint} within {timeout_s} s") from exc
            time.sleep(0.1)


class Stack:
    """A router plus any `qpservo` subcommands connected to it, stopped on exit.

    Child processes get SIGTERM (the service then brakes and sends zero velocity), then
    SIGKILL after `grace_s`. Their output goes to `log_dir` when given. `secure` (default:
    the folder `QPSERVO_SECURE` names, if any) makes the whole stack secure.

    One stack is one host's processes: `host` prefixes every command (e.g. `ip netns exec
    NS`, a network namespace a test made), `listen` adds router endpoints other hosts reach
    it on, and `peers` are other hosts' routers it joins (`qpservo router --connect`).
    """

    def __init__(self, log_dir: Path | None = None, grace_s: float = 5.0, secure: SecureDir | None = None,
                 host: Sequence[str] = (), listen: Sequence[str] = (), peers: Sequence[str] = ()) -> None:
        self.secure = secure or secure_dir(os.environ.get(ENV_VARIABLE))
        self.endpoint = free_loopback_endpoint("tcp" if self.secure is None else "tls")
        self.log_dir = log_dir
        self.grace_s = grace_s
        self.host, self.listen, self.peers = list(host), list(listen), list(peers)
        self.processes: dict[str, subprocess.Popen[bytes]] = {}
        self._logs: list[object] = []

    def __enter__(self) -> Stack:
        self.start_router()
        return self

    def start_router(self) -> None:
        """Start (or restart) the router and wait until it answers. A router that exits at
        once lost its port to another process (two test runs can pick the same free port):
        a session would then reach that other router and its robots, so the port is drawn
        again (up to 3 times) rather than shared."""
        for _ in range(3):
            arguments = ["router", *(a for ep in [self.endpoint, *self.listen] for a in ("--listen", ep)),
                         *(a for ep in self.peers for a in ("--connect", ep))]
            router = self.start("router", arguments, connect=False)
            self._wait_for_router()
            time.sleep(0.2)
            if router.poll() is None:
                return
            self.processes.pop("router")
            self.endpoint = free_loopback_endpoint("tcp" if self.secure is None else "tls")
        raise LaunchError(f"the router exited at start three times (last on {self.endpoint})")

    def _wait_for_router(self) -> None:
        if not self.host:
            wait_for_router(self.endpoint, identity=self.identity("viewer"))
            return
        secure = f", identity=secure_dir({str(self.secure.path)!r}).identity('viewer')" if self.secure else ""
        probe = subprocess.run(
            [*self.host, sys.executable, "-c", "from qpservo.security.credentials import secure_dir; "
             f"from qpservo_clients.launch import wait_for_router; wait_for_router({self.endpoint!r}{secure})"],
            capture_output=True, text=True)
        if probe.returncode != 0:
            raise LaunchError(f"no router answered on {self.endpoint} on host {' '.join(self.host)}: "
                              f"{probe.stderr.strip()[-300:]}")

    def identity(self, role: str) -> Identity | None:
        """Role `role`'s credentials for a session of the caller's (None when not secure)."""
        return self.secure.identity(role) if self.secure is not None else None

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        self.close()

    def start(self, name: str, arguments: Sequence[str], connect: bool = True) -> subprocess.Popen[bytes]:
        """Run `qpservo ARGUMENTS` (with `--connect` to the router, and `--secure` when the
        stack is secure: the subcommand's own role) as process `name`."""
        command = [*self.host, sys.executable, "-m", "qpservo_clients.cli", *arguments]
        if connect:
            command += ["--connect", self.endpoint]
        if self.secure is not None:
            command += ["--secure", str(self.secure.path)]
        out: int | object = subprocess.DEVNULL
        if self.log_dir is not None:
            self.log_dir.mkdir(parents=True, exist_ok=True)
            out = open(self.log_dir / f"{name}.log", "wb")  # noqa: SIM115 - closed in close()
            self._logs.append(out)
        env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
        env.pop(ENV_VARIABLE, None)  # secure exactly when the stack is
        process = subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT, env=env)  # type: ignore[arg-type]
        self.processes[name] = process
        return process

    def stop(self, name: str) -> int | None:
        """SIGTERM process `name`, wait up to `grace_s`, then SIGKILL; returns its exit code."""
        process = self.processes.pop(name, None)
        if process is None:
            return None
        if process.poll() is None:
            process.send_signal(signal.SIGTERM)
            try:
                process.wait(self.grace_s)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        return process.returncode

    def check_alive(self) -> None:
        """Raise `LaunchError` naming any child that exited."""
        dead = {name: p.returncode for name, p in self.processes.items() if p.poll() is not None}
        if dead:
            where = f" (logs in {self.log_dir})" if self.log_dir else ""
            raise LaunchError(f"processes exited early: {dead}{where}")

    def close(self) -> None:
        """Stop every child, the router last."""
        for name in [n for n in self.processes if n != "router"]:
            self.stop(name)
        self.stop("router")
        for log in self._logs:
            log.close()  # type: ignore[attr-defined]
        self._logs.clear()
