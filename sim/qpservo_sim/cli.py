"""`qpservo sim {panda,atlas}`: the headless MuJoCo world on Zenoh.

Examples:
    qpservo sim panda                                  # ball-1, real time, 30 Hz
    qpservo sim panda --scene pitcher-1 --lockstep
    qpservo sim panda --scene my_scene.toml --calib-error-mm 20 --calib-error-deg 2 --seed 3
    qpservo sim panda --scene ball-2 --perturb realistic   # the shipped realistic world
    qpservo sim panda --perturb my_world.toml              # see qpservo_sim/perturbation.py
    qpservo sim panda --scene all --snapshot shots/    # PNGs of both views, no Zenoh
    qpservo sim panda --record run1/                   # also left.mkv, right.mkv, cameras.yaml
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path

from qpservo.errors import InvalidConfigError
from qpservo.transport import add_zenoh_arguments, open_session
from qpservo_sim.node import NodeConfig, SimNode
from qpservo_sim.perturbation import Perturbation, load_perturbation
from qpservo_sim.scene import list_scenes, load_scene
from qpservo_sim.snapshot import save_snapshot
from qpservo_sim.world import World

HELP = "headless MuJoCo sim: renders the stereo cameras, publishes images and state, obeys commands"
DEFAULT_SCENES = {"panda": "ball-1", "atlas": "atlas-walk"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `qpservo sim`."""
    parser.add_argument("robot", choices=sorted(DEFAULT_SCENES), help="which robot to simulate")
    parser.add_argument("--scene", metavar="NAME|FILE",
                        help=f"built-in scene ({', '.join(list_scenes())}) or a scene .toml "
                             "(default: ball-1 for panda, atlas-walk for atlas); "
                             "'all' with --snapshot")
    parser.add_argument("--lockstep", action="store_true",
                        help="wait (<= 1 s) for the command of each frame: repeatable runs")
    parser.add_argument("--rate", type=float, default=30.0, metavar="HZ",
                        help="camera frame rate (default 30)")
    parser.add_argument("--name", metavar="ID", help="namespace qpservo/ID (default: the robot)")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the perturbation (unless its file gives one), joint-state noise "
                             "and scripted walk")
    parser.add_argument("--perturb", metavar="FILE",
                        help="a world that is not the controller's model: a TOML file (kinematics, cameras, "
                             "images, joint_state, transport; INTERFACE.md section 5) or 'realistic' (the "
                             "shipped profile); the controller is never told")
    parser.add_argument("--calib-error-mm", type=float, default=0.0, metavar="MM",
                        help="publish camera poses off by this translation (rendering stays true); shorthand "
                             "for [cameras] position_error_m, added to --perturb's")
    parser.add_argument("--calib-error-deg", type=float, default=0.0, metavar="DEG",
                        help="publish camera poses off by this rotation ([cameras] rotation_error_deg)")
    parser.add_argument("--hold-timeout", type=float, default=0.1, metavar="S",
                        help="hold still when no command arrived for this long (default 0.1 s)")
    parser.add_argument("--record", type=Path, metavar="DIR",
                        help="also write the published images as DIR/left.mkv and DIR/right.mkv (lossless), with "
                             "their camera info (cameras.json, cameras.yaml) and per-frame truth (frames.jsonl)")
    parser.add_argument("--snapshot", type=Path, metavar="DIR",
                        help="write both views of the start pose as PNGs into DIR and exit")
    add_zenoh_arguments(parser, "sim")


def _snapshot(robot: str, scene: str, out_dir: Path) -> int:
    names = [s for s in list_scenes() if load_scene(s).robot.name == robot] if scene == "all" \
        else [scene]
    for name in names:
        world = World(name)
        try:
            for path in save_snapshot(world, out_dir):
                print(path)
        finally:
            world.close()
    return 0


def run(args: argparse.Namespace) -> int:
    """Run the sim until SIGINT/SIGTERM."""
    scene_arg = args.scene or DEFAULT_SCENES[args.robot]
    if args.snapshot is not None:
        return _snapshot(args.robot, scene_arg, args.snapshot)
    scene = load_scene(scene_arg)
    if scene.robot.name != args.robot:
        raise InvalidConfigError(f"scene {scene.name} is for robot {scene.robot.name}, "
                                 f"not {args.robot}")
    config = NodeConfig(
        name=args.name or args.robot, rate_hz=args.rate, lockstep=args.lockstep,
        hold_timeout_s=args.hold_timeout, calib_error_mm=args.calib_error_mm,
        calib_error_deg=args.calib_error_deg, seed=args.seed,
    )
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    perturbation = load_perturbation(args.perturb) if args.perturb else Perturbation()
    world = World(scene, seed=args.seed, perturbation=perturbation)
    session = open_session(args)
    node = SimNode(session, world, config, record=args.record)
    mode = "lockstep" if config.lockstep else "real time"
    world_kind = "" if perturbation.ideal else f", perturbed by {args.perturb}"
    print(f"qpservo sim: scene {scene.name} on {node.ns}/, {config.rate_hz:g} Hz, {mode}{world_kind}",
          file=sys.stderr, flush=True)
    try:
        node.run(stop)
    finally:
        node.close()
        session.close()
        world.close()
    return 0
