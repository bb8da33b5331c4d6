"""`itcm experiment`: the experiment of SPEC.md §6 with simulated participants.

Writes into --out: experiment.json, trials/ID/ (one `itcm trial` folder per
trial), trials.csv, table.md + table.csv + fig_*.png (Table 2, Fig. 9/11),
poses.png (the three poses on the TS-ITCM) and films/ (per condition an MP4 of
the head camera and snapshots at start, pick and place). A rerun into the same
folder resumes. --ablation NAME runs it with one operator model part off;
--ablations runs the full model and each ablation into --out/<variant>/ and
writes --out/ablations.md.
"""

from __future__ import annotations

import argparse
import hashlib
import time
from pathlib import Path

from itcm import outputs
from itcm.commands import flags
from itcm.errors import InvalidSetting
from itcm.mapfile import load_map
from itcm.scenario import settings, table
from itcm.settings import from_dict
from itcm.stats import CONDITIONS
from sim.commands.trial import trial_scenario
from sim.experiment.ablations import (
    ABLATIONS,
    ABLATIONS_FOLDER,
    FULL,
    TABLE_FILE,
    ablate,
    write_ablation_table,
)
from sim.experiment.conditions import pipeline_conditions
from sim.experiment.films import film_condition, film_record, plot_poses
from sim.experiment.protocol import ProtocolSettings
from sim.experiment.runner import Outcome, run_experiment
from sim.experiment.trials import Setup
from sim.laser import LaserSettings

DEFAULT_SCENARIO = str(Path(__file__).resolve().parents[2] / "scenarios" / "experiment.toml")


def protocol_settings(path: str, args: argparse.Namespace) -> ProtocolSettings:
    """The scenario's `[experiment]` table with the command line's overrides."""
    data = table(path, "experiment")
    for key, value in (
        ("participants", args.participants),
        ("repetitions", args.reps),
        ("practice", args.practice),
        ("seed", args.seed),
    ):
        if value is not None:
            data[key] = value
    return from_dict(ProtocolSettings, data, f"{path} [experiment]")


def run_variant(
    args: argparse.Namespace, out: Path, variant: str, films: bool
) -> tuple[Outcome, float]:
    """One experiment (the full model or an ablation) into `out`; (outcome, wall [s])."""
    scenario = ablate(trial_scenario(args.scenario), variant)
    laser = settings(LaserSettings, args.scenario, "laser")
    itcm_map = load_map(args.map)
    _task, task_map, conditions = pipeline_conditions(args.scenario, scenario, itcm_map)
    setup = Setup(scenario, protocol_settings(args.scenario, args), laser, conditions, out)
    digest = hashlib.sha256(Path(args.map).read_bytes()).hexdigest()
    wall = time.perf_counter()
    outcome = run_experiment(
        setup,
        {"map_sha256": digest, "ablation": variant},
        workers=args.workers,
        overwrite=args.overwrite,
        progress=not args.quiet,
        cluster=args.cluster,
    )
    s = scenario.scene
    plot_poses(task_map, conditions, {"pick": s.pick_xy, "place": s.place_xy}, out / "poses.png")
    if films:
        for c in conditions:
            if not (out / "films" / f"{c.slug}.mp4").exists():
                film_condition(film_record(outcome.records, c.name), out / "films", c.slug)
    return outcome, time.perf_counter() - wall


def _summary(out: Path, outcome: Outcome, wall: float) -> str:
    recorded = [r for r in outcome.rows if not r.practice]
    failed = sum(not r.success for r in recorded)
    table = "table.md" if not outcome.table_error else f"no table ({outcome.table_error})"
    per_condition = ", ".join(
        f"{c} {sum(r.success for r in recorded if r.condition == c)}/"
        f"{sum(r.condition == c for r in recorded)}"
        for c in CONDITIONS
    )
    return (
        f"{out}: {len(outcome.rows)} trials ({len(recorded)} recorded, {failed} of them "
        f"failed; recorded successes {per_condition}); "
        f"{outcome.sim_seconds:.0f} s simulated in {wall:.0f} s "
        f"(real-time factor {outcome.sim_seconds / max(wall, 1e-9):.2f}); {table}"
    )


def _experiment(args: argparse.Namespace) -> int:
    if args.workers < 1:
        raise InvalidSetting(f"--workers must be ≥ 1, got {args.workers}")
    out = Path(args.out)
    if args.ablations:
        variants = [FULL, *ABLATIONS]
        table_path = out / TABLE_FILE
        with outputs.claimed([(out, ABLATIONS_FOLDER)], overwrite=True):
            for v in variants:
                outcome, wall = run_variant(args, out / v, v, films=False)
                print(_summary(out / v, outcome, wall))
            write_ablation_table([(v, out / v / "trials.csv") for v in variants], table_path)
        print(f"ablations → {table_path}")
        return 0
    outcome, wall = run_variant(args, out, args.ablation, films=not args.no_films)
    print(_summary(out, outcome, wall))
    return 0


def add_experiment_command(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "experiment",
        help="the Expert / ITCM-high / ITCM-low experiment with simulated participants",
        description="Simulated participants do the pick-and-place from the three base "
        "poses (Expert, and the best and worst of `itcm plan` on --map); writes "
        "trials.csv, Table 2, figures, the poses' picture, films and one folder per "
        "trial into --out. A rerun into --out resumes.",
    )
    p.add_argument(
        "scenario",
        nargs="?",
        default=DEFAULT_SCENARIO,
        help="scenario TOML ([task], [operator], [trial], [laser], [experiment]; "
        "default scenarios/experiment.toml)",
    )
    p.add_argument("--map", required=True, help="ITCM (.itcm.npz) that gives ITCM-high/low")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--participants", type=int, help="participants N (default: scenario's, 6)")
    p.add_argument("--reps", type=int, help="successful recorded repetitions per condition")
    p.add_argument("--practice", type=int, help="practice repetitions per condition")
    p.add_argument("--seed", type=int, help="experiment seed")
    p.add_argument("--workers", type=int, default=2, help="local processes (default 2)")
    p.add_argument("--cluster", type=flags.cluster, help=flags.CLUSTER_HELP + " (the trials)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument(
        "--ablation",
        choices=[FULL, *ABLATIONS],
        default=FULL,
        help="switch one operator model part off (default: full)",
    )
    mode.add_argument(
        "--ablations",
        action="store_true",
        help="the full model and each ablation into --out/<variant>/, and ablations.md",
    )
    p.add_argument("--no-films", action="store_true", help="skip the MP4s and snapshots")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument(
        "--overwrite", action="store_true", help="replace an experiment of other settings"
    )
    p.set_defaults(func=_experiment)
