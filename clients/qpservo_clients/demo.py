"""`qpservo demo SCENARIO`: one of the paper's experiments in one command.

Starts a router on a free loopback port, the sim (lockstep by default, so the run is
the same on any machine), the service and a scripted user that clicks the scene's
marker in both images; shows progress; ends with a report folder (`--out`).
`--realistic` (the shipped profile, `qpservo_sim/perturbations/realistic.toml`) or
`--perturb FILE` runs it in a world that is not the controller's model.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tqdm import tqdm

from qpservo.messages import ServiceStatus
from qpservo_clients.atlas_eval import report_section, run_atlas_trial
from qpservo_clients.report import TABLE_HEADER, table_rows, write_report
from qpservo_clients.scenarios import SCENARIOS
from qpservo_clients.scripted import run_scenario
from qpservo_clients.secure_run import add_secure_argument, secure_environment
from qpservo_clients.world_args import add_world_arguments, perturb_args

HELP = "run one of the paper's experiments end to end (router + sim + service + scripted client) with a report"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", choices=sorted(SCENARIOS), metavar="SCENARIO",
                        help=f"one of: {', '.join(sorted(SCENARIOS))}")
    parser.add_argument("--out", type=Path, help="report folder (default: reports/SCENARIO)")
    parser.add_argument("--seed", type=int, default=0, help="click-noise seed (default 0)")
    parser.add_argument("--realtime", action="store_true", help="run the sim in real time instead of lockstep")
    parser.add_argument("--timeout", type=float, default=240.0, help="give up after this many seconds (default 240)")
    add_world_arguments(parser)
    add_secure_argument(parser)


def run(args: argparse.Namespace) -> int:
    with secure_environment(args.secure):  # --secure: every process of the run as its role, over mutual TLS
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    scenario = SCENARIOS[args.scenario]
    out = args.out or Path("reports") / scenario.name
    bar = tqdm(total=None, bar_format="{desc} [{elapsed}]", file=sys.stderr, mininterval=0.5)

    def progress(status: ServiceStatus) -> None:
        bar.set_description_str(f"{scenario.name}: {status.state} {status.target_id or ''} "
                                f"|e| = {status.error_norm_px:6.1f} px", refresh=False)
        bar.update(0)

    if scenario.robot == "atlas":  # Table V: the error over the hold, measured and true
        trial = run_atlas_trial(args.seed, out, scenario=scenario, progress=progress, timeout_s=args.timeout,
                                lockstep=not args.realtime, sim_args=perturb_args(args))
        bar.close()
        section = report_section([trial], [])
        with (out / "report.md").open("a") as report:
            report.write("\n" + "\n".join(section) + "\n")
        print("\n".join(section[2:]))
        print(f"report: {out / 'report.md'}")
        if not trial["passed"]:
            print(f"demo did not succeed: {'; '.join(trial['failures'])}", file=sys.stderr)
        return 0 if trial["passed"] else 1
    record = run_scenario(scenario, seed=args.seed, timeout_s=args.timeout, lockstep=not args.realtime,
                          sim_args=perturb_args(args), log_dir=out / "logs", progress=progress)
    bar.close()
    summary = write_report(record, out)
    print("\n".join([*TABLE_HEADER, *table_rows(summary)]))
    lift = summary["lift"]
    if lift is not None:
        print(f"lift: {lift['object']} rose {lift['rise_m'] * 100:.1f} cm ({'held' if lift['held'] else 'NOT held'})")
    print(f"report: {out / 'report.md'}")
    ok = record.finished and all(t["reached"] for t in summary["targets"]) and (lift is None or lift["held"])
    if not ok:
        print(f"demo did not succeed: {record.failure or 'a target was not reached or the object not held'}",
              file=sys.stderr)
    return 0 if ok else 1
