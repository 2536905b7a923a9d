"""`--realistic` / `--perturb FILE`: which world `qpservo demo` and `qpservo eval` run in.

Both become the sim's `--perturb` (`qpservo_sim.perturbation`: a world that is not the
controller's model, the controller never told); neither: the ideal world.
"""

from __future__ import annotations

import argparse
from pathlib import Path


def add_world_arguments(parser: argparse.ArgumentParser) -> None:
    """The mutually exclusive `--realistic` and `--perturb FILE`."""
    world = parser.add_mutually_exclusive_group()
    world.add_argument("--realistic", action="store_true",
                       help="the shipped realistic world (qpservo_sim/perturbations/realistic.toml): calibration, "
                            "kinematic, image, joint-state and transport errors the controller is not told about")
    world.add_argument("--perturb", metavar="FILE", help="a perturbation TOML for the sim (`qpservo sim --perturb`)")


def perturb_args(args: argparse.Namespace) -> tuple[str, ...]:
    """The sim's arguments for the chosen world (none: ideal)."""
    if args.realistic:
        return ("--perturb", "realistic")
    return ("--perturb", str(Path(args.perturb).resolve())) if args.perturb else ()


def world_label(args: argparse.Namespace) -> str:
    """`ideal`, `realistic` or the perturbation file."""
    return "realistic" if args.realistic else (str(args.perturb) if args.perturb else "ideal")
