"""Measurements taken ON one host of a multi-host test (run there with `ip netns exec`).

    python host_probe.py latency SECURE_DIR ENDPOINT NAME SECONDS
        image -> command latency as the camera host sees it: from frame k's left image
        arriving to the command with `frame_seq` k arriving, both on this host's clock
        (a `service`-role session hears the images, a `sim`-role one the commands)
    python host_probe.py still SECURE_DIR ENDPOINT NAME SECONDS
        how far the robot's joints move over SECONDS (sim truth, `eval` role) [rad]

Each prints one JSON object.
"""

from __future__ import annotations

import json
import sys
import threading
import time

import numpy as np

from qpservo.security.credentials import secure_dir
from qpservo.transport import open_client


def latency(directory: str, endpoint: str, ns: str, seconds: float) -> dict[str, float]:
    folder = secure_dir(directory)
    assert folder is not None
    images, commands = open_client([endpoint], identity=folder.identity("service")), \
        open_client([endpoint], identity=folder.identity("sim"))
    seen: dict[int, float] = {}
    latencies: list[float] = []
    lock = threading.Lock()

    def on_image(sample: object) -> None:
        meta = json.loads(sample.attachment.to_bytes())  # type: ignore[attr-defined]
        with lock:
            seen[int(meta["seq"])] = time.monotonic()

    def on_command(sample: object) -> None:
        seq = json.loads(sample.payload.to_bytes()).get("frame_seq")  # type: ignore[attr-defined]
        with lock:
            if seq in seen:
                latencies.append((time.monotonic() - seen.pop(seq)) * 1e3)

    subs = [images.declare_subscriber(f"{ns}/camera/left/image", on_image),
            commands.declare_subscriber(f"{ns}/command/joint_velocity", on_command)]
    time.sleep(seconds)
    for sub in subs:
        sub.undeclare()
    images.close()
    commands.close()
    values = np.array(latencies)
    return {"n": len(values), "p50_ms": float(np.percentile(values, 50)) if len(values) else float("nan"),
            "p99_ms": float(np.percentile(values, 99)) if len(values) else float("nan")}


def still(directory: str, endpoint: str, ns: str, seconds: float) -> dict[str, float]:
    folder = secure_dir(directory)
    assert folder is not None
    session = open_client([endpoint], identity=folder.identity("eval"))
    q: list[np.ndarray] = []
    sub = session.declare_subscriber(f"{ns}/sim/truth",
                                     lambda s: q.append(np.array(json.loads(s.payload.to_bytes())["q"])))
    time.sleep(seconds)
    sub.undeclare()
    session.close()
    return {"frames": len(q), "moved_rad": float(np.max(np.abs(np.array(q) - q[0]))) if q else float("nan")}


if __name__ == "__main__":
    kind, directory, endpoint, ns, seconds = sys.argv[1:6]
    print(json.dumps({"latency": latency, "still": still}[kind](directory, endpoint, ns, float(seconds))))
