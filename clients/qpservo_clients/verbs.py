"""The direct CLI verbs: `qpservo target / gripper / stop / resume / status`.

Each is a `Verb` (help, add_arguments, run) the `qpservo` registry points at.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from qpservo.messages import ServiceStatus
from qpservo.transport import add_zenoh_arguments, identity_of
from qpservo_clients.client import ServoClient, ServoTimeoutError


@dataclass(frozen=True)
class Verb:
    HELP: str
    add_options: Callable[[argparse.ArgumentParser], None]
    action: Callable[[ServoClient, argparse.Namespace], int]
    role: str = "operator"
    """The row of the role table the verb runs as under `--secure`."""

    def add_arguments(self, parser: argparse.ArgumentParser) -> None:
        self.add_options(parser)
        parser.add_argument("--name", default="panda", help="robot namespace ID (default panda)")
        add_zenoh_arguments(parser, self.role)

    def run(self, args: argparse.Namespace) -> int:
        with ServoClient(name=args.name, connect=args.connect, zenoh_config=args.zenoh_config,
                         identity=identity_of(args)) as client:
            return self.action(client, args)


def pixel(text: str) -> tuple[float, float]:
    """`U,V` -> (u, v), for argparse."""
    try:
        u, v = (float(x) for x in text.split(","))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected a pixel as U,V (two numbers), got {text!r}") from exc
    return u, v


def _target_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--left", type=pixel, required=True, metavar="U,V", help="target pixel in the left image")
    p.add_argument("--right", type=pixel, required=True, metavar="U,V", help="target pixel in the right image")
    p.add_argument("--angle-deg", type=float, help="desired in-image gripper angle [deg]")
    p.add_argument("--queue", action="store_true", help="append to the queue instead of replacing it")
    p.add_argument("--on-arrival", choices=("close", "open"), help="gripper action once reached")
    p.add_argument("--tolerance-px", type=float, default=2.0, help="reached within this many pixels (default 2)")
    p.add_argument("--id", help="target id (default: random)")
    p.add_argument("--wait", type=float, metavar="S", help="wait up to S seconds until reached; exit 1 otherwise")


def _errors_after(client: ServoClient, since: int, settle_s: float = 0.3) -> list[dict[str, Any]]:
    time.sleep(settle_s)
    return client.errors()[since:]


def _send_target(client: ServoClient, args: argparse.Namespace) -> int:
    time.sleep(0.2)  # let the error subscription reach the router
    before = len(client.errors())
    target_id = client.send_target(args.left, args.right, args.angle_deg, "queue" if args.queue else "replace",
                                   args.on_arrival, args.tolerance_px, args.id)
    refused = [e for e in _errors_after(client, before) if e.get("key", "").endswith("/target")]
    if refused:
        print(f"qpservo target: refused by the service: {refused[0].get('reason')}", file=sys.stderr)
        return 1
    print(target_id)
    if args.wait is None:
        return 0
    try:
        status = client.wait_until(
            lambda s: s.target_id == target_id and s.state in ("converged", "halted"), args.wait
        )
    except ServoTimeoutError as exc:
        print(f"qpservo target: {exc}", file=sys.stderr)
        return 1
    print(json.dumps(status.to_dict()))
    return 0 if status.state == "converged" else 1


def _gripper(client: ServoClient, args: argparse.Namespace) -> int:
    client.gripper(args.action)
    return 0


def _trigger(method: str) -> Callable[[ServoClient, argparse.Namespace], int]:
    def action(client: ServoClient, args: argparse.Namespace) -> int:
        getattr(client, method)()
        time.sleep(0.1)  # a put from a session closed at once may not leave
        return 0

    return action


def _status_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--follow", action="store_true", help="keep printing every status until Ctrl-C")
    p.add_argument("--json", action="store_true", help="print the raw JSON status")
    p.add_argument("--timeout", type=float, default=3.0, help="wait this long for a status (default 3 s)")


def format_status(s: ServiceStatus) -> str:
    reason = f" ({s.reason})" if s.reason else ""
    return (f"{s.state}{reason} target={s.target_id} queue={s.queue} "
            f"[{','.join(s.queue_ids)}] "
            f"|e|={s.error_norm_px:.2f}px (start {s.initial_error_norm_px:.1f}) "
            f"frame={s.frame_seq} qp={s.qp.solver} {s.qp.solve_us:.0f}us "
            f"active={','.join(s.qp.active) or '-'}")


def _status(client: ServoClient, args: argparse.Namespace) -> int:
    show = (lambda s: json.dumps(s.to_dict())) if args.json else format_status
    try:
        status = client.wait_until(lambda s: True, args.timeout)
    except ServoTimeoutError:
        print(f"qpservo status: no status from {client.ns}/status within {args.timeout} s "
              "(is `qpservo serve` running and connected to the same router?)", file=sys.stderr)
        return 1
    print(show(status), flush=True)
    if not args.follow:
        return 0
    seen = [status]
    try:
        while True:
            seen.append(client.wait_until(lambda s: s is not seen[-1], 3600.0))
            del seen[0]
            print(show(seen[-1]), flush=True)
    except KeyboardInterrupt:
        return 0


def _gripper_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("action", choices=("open", "close"), help="open or close the gripper")


TARGET = Verb("send one target (a pixel in each image, optional angle)", _target_options, _send_target)
GRIPPER = Verb("open or close the gripper now", _gripper_options, _gripper)
STOP = Verb("halt the robot (targets are kept)", lambda p: None, _trigger("stop"))
RESUME = Verb("resume after stop (or retry a target that stalled)", lambda p: None, _trigger("resume"))
STATUS = Verb("print the service status", _status_options, _status, role="viewer")


