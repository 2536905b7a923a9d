"""`qpservo soak --minutes N [--out FILE] [--every S] [--secure [DIR]]`: a live stack
(router + real-time sim + service, `launch.Stack`) kept busy for N minutes, a target
above the ball and one lower alternating as soon as the last one converged or halted,
while each process's resident memory, threads and open file descriptors are sampled
(psutil) every S seconds.

The report gives, per process, the first, last and largest value of each and its slope,
the least-squares line through the samples after the first `WARMUP_FRACTION` of the run
(imports, caches, allocator arenas and Zenoh's pools fill first: in a 30-minute run the
service grew 156 -> 204 MB in its first 5 minutes, then 0.01 MB/min) [per minute]: a leak
shows as a steady positive slope, threads or descriptors growing with the targets served.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import psutil

from qpservo.transport import open_client
from qpservo_clients.client import ServoClient, ServoTimeoutError, TargetRefusedError
from qpservo_clients.launch import Stack
from qpservo_clients.scenarios import Step
from qpservo_clients.scripted import click_pixels, query_cameras
from qpservo_clients.secure_run import add_secure_argument, secure_environment

HELP = "keep a live stack cycling targets for N minutes and report memory, threads and descriptors over time"
PROCESSES = ("router", "sim", "serve")
MEASURES = ("rss_mb", "threads", "fds")
WARMUP_FRACTION = 1 / 3
TARGET_TIMEOUT_S = 30.0
LIFTS_M = (0.2, 0.08)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--minutes", type=float, required=True, help="how long to run [min]")
    parser.add_argument("--out", type=Path, metavar="FILE", help="also write every sample and the summary as JSON")
    parser.add_argument("--every", type=float, default=5.0, metavar="S", help="sampling period (default 5 s)")
    add_secure_argument(parser)


def sample(process: psutil.Process) -> dict[str, float]:
    """One process's resident memory [MB], thread count and open descriptors."""
    with process.oneshot():
        return {"rss_mb": process.memory_info().rss / 2**20, "threads": process.num_threads(),
                "fds": process.num_fds()}


def trend(t_s: list[float], values: list[float]) -> dict[str, float]:
    """First, last, max, and the least-squares slope after the warm-up [per minute]."""
    t, v = np.asarray(t_s), np.asarray(values, dtype=float)
    settled = t >= t[-1] * WARMUP_FRACTION
    slope = float(np.polyfit(t[settled] / 60.0, v[settled], 1)[0]) if np.count_nonzero(settled) >= 2 else 0.0
    return {"first": float(v[0]), "last": float(v[-1]), "max": float(v.max()), "slope_per_min": slope}


@dataclass
class Soak:
    """What one soak run saw: samples per process, targets sent and how they ended."""

    samples: dict[str, list[dict[str, float]]] = field(default_factory=lambda: {p: [] for p in PROCESSES})
    targets: dict[str, int] = field(default_factory=lambda: {"sent": 0, "converged": 0, "halted": 0,
                                                             "timed_out": 0, "refused": 0})
    halts: dict[str, int] = field(default_factory=dict)
    """Halted targets by the status's reason."""

    def summary(self) -> dict[str, Any]:
        out: dict[str, Any] = {"targets": dict(self.targets), "halts": dict(self.halts)}
        for name, rows in self.samples.items():
            t = [r["t_s"] for r in rows]
            out[name] = {m: trend(t, [r[m] for r in rows]) for m in MEASURES} if len(rows) >= 2 else {}
        return out


def soak(minutes: float, every_s: float = 5.0, log_dir: Path | None = None,
         progress: Any = None) -> Soak:
    """Run the stack for `minutes`, cycling targets and sampling every `every_s` [s]."""
    record = Soak()
    with Stack(log_dir=log_dir) as stack:
        stack.start("sim", ["sim", "panda", "--scene", "ball-1"])
        stack.start("serve", ["serve", "--robot", "panda"])
        processes = {name: psutil.Process(stack.processes[name].pid) for name in PROCESSES}
        evaluator = open_client([stack.endpoint], identity=stack.identity("eval"))
        truth: dict[str, Any] = {}
        sub = evaluator.declare_subscriber("qpservo/panda/sim/truth",
                                           lambda s: truth.update(json.loads(s.payload.to_bytes())))
        with ServoClient(connect=[stack.endpoint], identity=stack.identity("operator")) as client:
            client.wait_until(lambda s: s.state == "idle", 60)
            _wait_for(lambda: "objects" in truth, 30.0, "the sim's truth")
            query_cameras(client.session, "qpservo/panda", 10.0)  # the service's camera model is up
            goals = [click_pixels(truth, Step("ball", lift_m=lift), np.random.default_rng(0))
                     for lift in LIFTS_M]
            sub.undeclare()
            started = time.monotonic()
            next_sample = started
            current: tuple[str, float] | None = None
            while (now := time.monotonic()) - started < minutes * 60.0:
                stack.check_alive()
                current = _cycle(client, goals, record, current, now)
                if now >= next_sample:
                    for name, process in processes.items():
                        record.samples[name].append({"t_s": now - started, **sample(process)})
                    next_sample += every_s
                    if progress is not None:
                        progress(now - started, record)
                time.sleep(0.05)
        evaluator.close()
    return record


def _wait_for(predicate: Any, timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            raise ServoTimeoutError(f"no {what} within {timeout_s} s")
        time.sleep(0.05)


def _cycle(client: ServoClient, goals: list[tuple[list[float], list[float]]], record: Soak,
           current: tuple[str, float] | None, now: float) -> tuple[str, float]:
    """Send the next target when the current one ended (converged, halted, or timed out)."""
    status = client.status
    if current is not None:
        target_id, sent_at = current
        ended = status is not None and status.target_id == target_id and status.state in ("converged", "halted")
        if not ended and now - sent_at < TARGET_TIMEOUT_S:
            return current
        record.targets[status.state if ended and status is not None else "timed_out"] += 1
        if ended and status is not None and status.state == "halted":
            record.halts[str(status.reason)] = record.halts.get(str(status.reason), 0) + 1
    left, right = goals[record.targets["sent"] % len(goals)]
    target_id = f"soak-{record.targets['sent']}"
    record.targets["sent"] += 1
    try:
        client.send_target((left[0], left[1]), (right[0], right[1]), target_id=target_id)
    except (TargetRefusedError, ServoTimeoutError):
        record.targets["refused"] += 1
    return target_id, now


def run(args: argparse.Namespace) -> int:
    with secure_environment(args.secure):
        def progress(t_s: float, record: Soak) -> None:
            rss = {name: rows[-1]["rss_mb"] for name, rows in record.samples.items()}
            print(f"\r{t_s / 60:5.1f} min  targets {record.targets['sent']}  "
                  + "  ".join(f"{n} {mb:.0f} MB" for n, mb in rss.items()), end="", file=sys.stderr, flush=True)

        record = soak(args.minutes, args.every, progress=progress)
    print(file=sys.stderr)
    summary = record.summary()
    print(f"targets: {summary['targets']}, halted by reason: {summary['halts']}")
    print("| process | RSS first / last / max [MB] | RSS slope [MB/min] | threads first / last | "
          "threads slope [/min] | fds first / last | fds slope [/min] |")
    print("|---|---|---|---|---|---|---|")
    for name in PROCESSES:
        s = summary[name]
        if not s:
            continue
        r, th, fd = s["rss_mb"], s["threads"], s["fds"]
        print(f"| {name} | {r['first']:.1f} / {r['last']:.1f} / {r['max']:.1f} | {r['slope_per_min']:+.3f} | "
              f"{th['first']:.0f} / {th['last']:.0f} | {th['slope_per_min']:+.3f} | "
              f"{fd['first']:.0f} / {fd['last']:.0f} | {fd['slope_per_min']:+.3f} |")
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps({"minutes": args.minutes, "every_s": args.every, "summary": summary,
                                        "samples": record.samples}, indent=2))
        print(f"samples: {args.out}")
    return 0
