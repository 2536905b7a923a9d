"""The one `qpservo` command line.

Each subcommand lives in its own module exposing `HELP: str`,
`add_arguments(parser)` and `run(args) -> int`; this file only lists them and
dispatches, importing a module when its subcommand runs. It is the composition
root, the one place allowed to reach the sim and the clients.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from types import ModuleType

from qpservo.errors import QPServoError

# subcommand -> module implementing it. Later issues add rows here.
SUBCOMMANDS: dict[str, str] = {
    "router": "qpservo.router",
    "serve": "qpservo.serve",
    "demo": "qpservo_clients.demo",
    "bench": "qpservo.bench",
    "perception-snapshot": "qpservo.perception.snapshot_cli",
    "sim": "qpservo_sim.cli",
    "ui": "qpservo_clients.ui.cli",
}


def _load(module_name: str) -> ModuleType:
    return importlib.import_module(module_name)


def build_parser() -> argparse.ArgumentParser:
    """The argparse tree of every subcommand (imports each module for its options)."""
    parser = argparse.ArgumentParser(
        prog="qpservo",
        description="QP-constrained stereo image-based visual servoing over Zenoh.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, module_name in SUBCOMMANDS.items():
        module = _load(module_name)
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_module=module)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Parse `argv`, run the subcommand, turn `QPServoError` into a clear message."""
    parser = build_parser()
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
