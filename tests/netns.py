"""Hosts as Linux network namespaces, made and removed by the test that uses them.

    lan namespace:  bridge br0, one veth end per host
    host namespace: lo, eth0 = 10.213.<subnet>.<10 + i>/24

Every address is in 10.213.0.0/16, inside namespaces this module creates; nothing is
routed out of them (no default route, no link to the root namespace). Names carry the
process id so parallel runs never collide; `close` deletes every namespace it made
(their veth pairs go with them).
"""

from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Sequence


def netns_available() -> str | None:
    """None when namespaces can be made here, else why not."""
    if shutil.which("ip") is None:
        return "iproute2's `ip` is not installed"
    if os.geteuid() != 0:
        return "network namespaces need root (CAP_NET_ADMIN)"
    probe = f"qps-probe-{os.getpid()}"
    made = subprocess.run(["ip", "netns", "add", probe], capture_output=True, text=True)
    if made.returncode != 0:
        return f"`ip netns add` failed: {made.stderr.strip()}"
    subprocess.run(["ip", "netns", "del", probe], capture_output=True)
    return None


def _ip(*arguments: str, netns: str | None = None) -> None:
    command = ["ip", *(("-n", netns) if netns else ()), *arguments]
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        raise RuntimeError(f"{' '.join(command)}: {result.stderr.strip()}")


class Hosts:
    """Named hosts on one private LAN (`hosts[name]` is the address, `prefix(name)` the
    command prefix that runs a process on that host)."""

    def __init__(self, names: Sequence[str], subnet: int = 7) -> None:
        tag = os.getpid() % 100000
        self._lan = f"qps-lan-{tag}"
        self._netns = {name: f"qps-{name}-{tag}" for name in names}
        self.address = {name: f"10.213.{subnet}.{10 + i}" for i, name in enumerate(names)}
        self._made: list[str] = []
        try:
            self._build(tag)
        except Exception:
            self.close()
            raise

    def _build(self, tag: int) -> None:
        _ip("netns", "add", self._lan)
        self._made.append(self._lan)
        _ip("link", "add", "br0", "type", "bridge", netns=self._lan)
        _ip("link", "set", "br0", "up", netns=self._lan)
        for i, (name, netns) in enumerate(self._netns.items()):
            _ip("netns", "add", netns)
            self._made.append(netns)
            _ip("link", "set", "lo", "up", netns=netns)
            host_end, lan_end = f"qh{tag}x{i}", f"ql{tag}x{i}"
            _ip("link", "add", host_end, "netns", netns, "type", "veth", "peer", "name", lan_end, "netns", self._lan)
            _ip("link", "set", host_end, "name", "eth0", netns=netns)
            _ip("addr", "add", f"{self.address[name]}/24", "dev", "eth0", netns=netns)
            _ip("link", "set", "eth0", "up", netns=netns)
            _ip("link", "set", lan_end, "master", "br0", netns=self._lan)
            _ip("link", "set", lan_end, "up", netns=self._lan)

    def prefix(self, name: str) -> list[str]:
        """Run a command on host `name`: `[*prefix(name), command...]`."""
        return ["ip", "netns", "exec", self._netns[name]]

    def set_link(self, name: str, up: bool) -> None:
        """Unplug (or plug back) host `name`'s cable."""
        _ip("link", "set", "eth0", "up" if up else "down", netns=self._netns[name])

    def close(self) -> None:
        """Delete every namespace made (the caller has stopped the processes in them)."""
        for netns in reversed(self._made):
            subprocess.run(["ip", "netns", "del", netns], capture_output=True)
        self._made.clear()
