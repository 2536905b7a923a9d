"""`qpservo eval [--out DIR] [--trials N] [--seed S] [--quick] [--config FILE]`: the paper's section IV (B-D)
as trials through the real service, sim and Zenoh path, plus the calibration-error study,
plus Atlas walk-then-reach (IV-E, Table V: `atlas-walk` per seed and 20 random starts).

    DIR/results.json             every trial and study run (see clients/evaluation.py)
    DIR/report.md                paper tables side by side with ours, figures, study, checks
    DIR/trials/NAME-sSEED/       per-trial report folder (error-over-time PNG, start/end views)
    DIR/calibration/...          per-run folders of the study; DIR/calibration_study.png
    DIR/atlas.json, DIR/atlas/   Atlas trials (qpservo_clients.atlas_eval), report section appended

`--quick` (CI size): one trial per scene, study levels 0 and 2 cm / 2 deg, one seed.
`--realistic` / `--perturb FILE` run the paper trials and Atlas in that world, `--realtime`
with the sim in real time instead of lockstep. `--study robustness` runs only the
robustness study (qpservo_clients.robustness_study: DIR/robustness/, its report).
Exit code 0 when every paper trial passes its thresholds.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from tqdm import tqdm

from qpservo.messages import ServiceStatus
from qpservo_clients import atlas_eval, calibration_study, eval_report, robustness_study
from qpservo_clients.evaluation import PAPER_SCENARIOS, paper_trials
from qpservo_clients.secure_run import add_secure_argument, secure_environment
from qpservo_clients.world_args import add_world_arguments, perturb_args, world_label

HELP = "reproduce the paper's Panda experiments (Tables I-IV) and a calibration-error study, with a report"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, default=Path("reports/eval"), help="output folder (default reports/eval)")
    parser.add_argument("--trials", type=int, default=3, metavar="N",
                        help="click-noise seeds per paper scene and calibration seeds per error level (default 3)")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="first seed (default 0)")
    parser.add_argument("--quick", action="store_true",
                        help="CI size: 1 trial per scene, calibration levels 0 and 2 cm/2 deg, 1 seed")
    parser.add_argument("--no-calibration", action="store_true", help="skip the calibration-error study")
    parser.add_argument("--scenarios", nargs="+", choices=PAPER_SCENARIOS, default=list(PAPER_SCENARIOS),
                        metavar="NAME", help=f"paper scenes to run (default all: {', '.join(PAPER_SCENARIOS)})")
    parser.add_argument("--atlas-starts", type=int, default=20, metavar="N",
                        help="Atlas (Table V) random starting arm configurations and walk ends (default 20, "
                             "--quick: 2; 0 skips the random starts; the atlas-walk trials run --trials times)")
    parser.add_argument("--no-atlas", action="store_true", help="skip the Atlas walk-then-reach trials")
    parser.add_argument("--config", type=Path, metavar="FILE",
                        help="serve the paper trials with this configuration TOML (e.g. [controller] mode = "
                             '"pinv" or gain_schedule = "adaptive"; default: the robot\'s own)')
    parser.add_argument("--realtime", action="store_true", help="the sim in real time instead of lockstep")
    add_world_arguments(parser)
    parser.add_argument("--study", choices=("robustness",),
                        help="robustness: stereo IBVS vs PBVS vs pinv across each perturbation axis, lockstep and "
                             "real time (alone: no paper trials)")
    add_secure_argument(parser)


def run(args: argparse.Namespace) -> int:
    with secure_environment(args.secure):  # --secure: every process of the run as its role, over mutual TLS
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    n = 1 if args.quick else args.trials
    if n < 1:
        print("qpservo eval: --trials must be >= 1", file=sys.stderr)
        return 2
    if args.study == "robustness":
        return robustness_study.run_cli(args.out, quick=args.quick, seeds=list(range(args.seed, args.seed + n)))
    world = perturb_args(args)
    seeds = list(range(args.seed, args.seed + n))
    levels = calibration_study.QUICK_LEVELS if args.quick else calibration_study.FULL_LEVELS
    scenarios = tuple(args.scenarios)
    n_study = 0 if args.no_calibration else len(levels) * len(seeds) * len(calibration_study.METHODS)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    bar = tqdm(total=len(scenarios) * len(seeds) + n_study, unit="run", file=sys.stderr, mininterval=0.5,
               bar_format="{l_bar}{bar:20}| {n_fmt}/{total_fmt} [{elapsed}<{remaining}] {postfix}")

    def status(label: str, s: ServiceStatus) -> None:
        bar.set_description_str(label, refresh=False)
        bar.set_postfix_str(f"{s.state} |e| = {s.error_norm_px:6.1f} px", refresh=False)
        bar.update(0)

    def done(_: dict[str, Any]) -> None:
        bar.update(1)

    started = time.monotonic()
    serve_args = ("--config", str(args.config)) if args.config else ()
    trials = paper_trials(out, seeds, scenarios, on_status=status, on_done=done, serve_args=serve_args,
                          sim_args=world, lockstep=not args.realtime)
    paper_s = time.monotonic() - started
    study = [] if args.no_calibration else calibration_study.run_study(out, levels, seeds, on_status=status,
                                                                       on_done=done)
    bar.close()
    if study:
        calibration_study.plot(study, out / "calibration_study.png")
    figures = {t["folder"]: sorted(str(p.relative_to(out)) for p in Path(t["folder"]).glob("*.png")) for t in trials}
    settings = {"trials": n, "seeds": seeds, "quick": bool(args.quick), "calibration_levels_mm_deg": list(levels),
                "config": str(args.config) if args.config else None,
                "world": world_label(args), "sim": "real time" if args.realtime else "lockstep"}
    timing = {"paper_trials_s": paper_s, "total_s": time.monotonic() - started}
    (out / "results.json").write_text(json.dumps(
        {"settings": settings, "timing": timing, "trials": trials, "calibration_study": study,
         "calibration_summary": calibration_study.aggregate(study) if study else []}, indent=2))
    report = eval_report.write(out, trials, study, {**settings, "wall time [s]": round(timing["total_s"])}, figures)
    atlas_ok = True
    if not args.no_atlas:
        atlas_ok = _atlas(out, seeds, 2 if args.quick else args.atlas_starts, report, world, not args.realtime)
    for t in trials:
        print(f"{t['scenario']} s{t['seed']}: {'PASS' if t['passed'] else 'FAIL ' + '; '.join(t['failures'])}")
    if study:
        print("\n".join(calibration_study.markdown_table(calibration_study.aggregate(study))))
    print(f"report: {report}  ({timing['total_s']:.0f} s)")
    return 0 if all(t["passed"] for t in trials) and atlas_ok else 1


def _atlas(out: Path, seeds: list[int], n_starts: int, report: Path, sim_args: tuple[str, ...] = (),
           lockstep: bool = True) -> bool:
    """Atlas trials (qpservo_clients.atlas_eval): `atlas-walk` once per seed, then `n_starts`
    random starts; appends the Table V section to `report` and writes `out/atlas.json`.
    Passes when every fixed-start trial passes and >= 95 % of the random starts converge,
    all in view and within the joint ranges."""
    started = time.monotonic()
    fixed = [atlas_eval.run_atlas_trial(s, out / "atlas" / f"atlas-walk-s{s}", sim_args=sim_args, lockstep=lockstep)
             for s in seeds]
    random = atlas_eval.random_starts(out / "atlas", n=n_starts) if n_starts > 0 else []
    summary = atlas_eval.random_starts_summary(random) if random else {}
    (out / "atlas.json").write_text(json.dumps({"trials": fixed, "random_starts": random, "summary": summary,
                                                "wall_s": time.monotonic() - started}, indent=2))
    with report.open("a") as f:
        f.write("\n" + "\n".join(atlas_eval.report_section(fixed, random)) + "\n")
    for r in fixed:
        print(f"atlas-walk s{r['seed']}: {'PASS' if r['passed'] else 'FAIL ' + '; '.join(r['failures'])}")
    if random:
        print(f"atlas random starts: {summary}")
    ok_random = not random or (summary["passed"] >= len(random) - max(1, len(random) // 20)
                               and summary["always_in_view"] == len(random)
                               and summary["within_joint_ranges"] == len(random))
    return all(r["passed"] for r in fixed) and ok_random
