"""The one `qpservo` command line.

Each subcommand lives in its own module exposing `HELP: str`, `add_arguments(parser)`
and `run(args) -> int` (or names such an object in a module, `module:NAME`); this file
only lists them and dispatches, importing only the module of the subcommand that runs
(all of them for `qpservo --help`). It is the composition root: it lives with the
clients because it reaches every part (the service in `qpservo`, the worlds in
`qpservo_sim`, the clients here), and `qpservo` itself imports neither of the others.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from types import ModuleType
from typing import Any

from qpservo.errors import QPServoError

# subcommand -> module implementing it. Later issues add rows here.
SUBCOMMANDS: dict[str, str] = {
    "router": "qpservo.router",
    "serve": "qpservo.service.serve",
    "target": "qpservo_clients.verbs:TARGET",
    "gripper": "qpservo_clients.verbs:GRIPPER",
    "stop": "qpservo_clients.verbs:STOP",
    "resume": "qpservo_clients.verbs:RESUME",
    "status": "qpservo_clients.verbs:STATUS",
    "demo": "qpservo_clients.demo",
    "eval": "qpservo_clients.eval_cli",
    "bench": "qpservo_clients.bench.cli",
    "perception-snapshot": "qpservo_clients.perception_snapshot",
    "sim": "qpservo_sim.cli",
    "ui": "qpservo_clients.ui.cli",
    "camera": "qpservo_clients.camera.cli",
    "calibrate": "qpservo_clients.calibrate.cli",
    "secure": "qpservo.security.init",
    "soak": "qpservo_clients.soak",
}


def _load(target: str) -> Any:
    """`package.module` or `package.module:ATTRIBUTE` (an object with HELP, add_arguments, run)."""
    module_name, _, attribute = target.partition(":")
    module: ModuleType = importlib.import_module(module_name)
    return getattr(module, attribute) if attribute else module


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The argparse tree of every subcommand, or of subcommand `only` (imports each
    module it holds for its options: `qpservo serve` need not import the plots)."""
    parser = argparse.ArgumentParser(
        prog="qpservo",
        description="QP-constrained stereo image-based visual servoing over Zenoh.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, module_name in SUBCOMMANDS.items():
        if only is not None and name != only:
            continue
        module = _load(module_name)
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_module=module)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Parse `argv`, run the subcommand, turn `QPServoError` into a clear message."""
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser(argv[0] if argv and argv[0] in SUBCOMMANDS else None)
    args = parser.parse_args(argv)
    try:
        return int(args._module.run(args))
    except QPServoError as exc:
        print(f"qpservo {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
