"""`itcm kinematic-map`: the ICM or IHCM of the robot, built without a recording.

    itcm kinematic-map --kind {icm,ihcm} --out MAP [--method {ik,samples}]
                       [--samples N] [--seed S] [--workers W] [--cluster C] [--scenario FILE]
                       [--overwrite]

A scenario's `[kinematic]` table sets `KinematicMapSettings` (its `build` sub-table
the grid and scoring), its `[robot]` table the robot. The map file has the ITCM's
format, so `itcm plan --map` and `itcm compare` take it.
"""

from __future__ import annotations

import argparse
import os
import time

from tqdm import tqdm

from itcm import outputs
from itcm.commands import flags
from itcm.commands.build import summary
from itcm.errors import InvalidSetting
from itcm.kinematic_map import KinematicMapSettings, build_kinematic_map
from itcm.mapfile import save_map
from itcm.scenario import load_robot, table
from itcm.settings import from_dict


def kinematic_settings(scenario: str | None, **overrides: object) -> KinematicMapSettings:
    """`[kinematic]` table of a scenario (or the defaults), with command-line overrides."""
    values = {} if scenario is None else table(scenario, "kinematic")
    values.update({k: v for k, v in overrides.items() if v is not None})
    return from_dict(KinematicMapSettings, values, f"{scenario or 'defaults'}: [kinematic]")


def run_kinematic_map(args: argparse.Namespace) -> int:
    settings = kinematic_settings(
        args.scenario, method=args.method, samples=args.samples, seed=args.seed
    )
    if args.samples is not None and settings.method == "ik":
        raise InvalidSetting("--samples sets the draws of --method samples; ik tests every cell")
    inputs = [args.scenario] if args.scenario else []
    with outputs.claimed([(args.out, outputs.MAP)], overwrite=args.overwrite, inputs=inputs):
        start = time.perf_counter()
        total = settings.samples if settings.method == "samples" else None
        with tqdm(total=total, unit="target", unit_scale=True, desc=args.kind) as bar:
            itcm_map = build_kinematic_map(
                args.kind,
                settings,
                load_robot(args.scenario),
                args.workers,
                bar.update,
                args.cluster,
            )
        seconds = time.perf_counter() - start
        save_map(itcm_map, args.out)
    print(summary(itcm_map, seconds))
    print(f"{itcm_map.meta.n_samples / seconds:,.0f} samples/s; wrote {args.out}")
    return 0


def add_kinematic_map_command(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "kinematic-map",
        help="the ICM or IHCM of the robot, by IK per cell or joint-space draws (no recording)",
        description="Find the reachable cells of the ITCM's grid without a recording: "
        "by IK for every level cell at the reference height (default), or by arm "
        "configurations drawn inside the joint limits (all orientations); joint limits and "
        "self-collision respected; scored like the ITCM: ICM = penalised manipulability, "
        "IHCM = that plus visibility.",
    )
    p.add_argument("--kind", required=True, choices=("icm", "ihcm"), help="which map")
    p.add_argument("--out", required=True, metavar="MAP", help="map file to write (.npz)")
    p.add_argument(
        "--method",
        choices=("ik", "samples"),
        help="ik: IK for every level cell (default); samples: joint-space draws, all orientations",
    )
    p.add_argument(
        "--samples", type=flags.positive_int, help="arm configurations to draw (--method samples)"
    )
    p.add_argument("--seed", type=flags.natural_int, help="seed of the draws")
    p.add_argument(
        "--workers", type=flags.positive_int, default=os.cpu_count() or 1, help="local processes"
    )
    p.add_argument("--cluster", type=flags.cluster, help=flags.CLUSTER_HELP)
    p.add_argument("--scenario", metavar="FILE", help="scenario TOML ([kinematic], [robot])")
    p.add_argument("--overwrite", action="store_true", help="replace an earlier map at --out")
    p.set_defaults(func=run_kinematic_map)
