"""`itcm metrics`: the thesis' metrics of one trial's bag, as JSON.

    itcm metrics BAG [--place X Y Z] [--scenario TOML]

BAG is a ROS 2 bag folder or a ROS 1 `.bag` file with `/master/pose`,
`/master/buttons` and, with `--place`, `/joint_states` (ours or a real robot's).
`--place` is the place position in `base_footprint` [m]; without it there is no end
of the trial, so no tct and no retreat time. `--scenario` reads the `[metrics]`
table (`itcm.metrics.MetricSettings`) and the `[robot]` table of a scenario file.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from itcm.commands.build import load_robot
from itcm.errors import InvalidSetting
from itcm.metrics import MetricSettings, bag_metrics
from itcm.robot import TiagoKinematics
from itcm.settings import from_dict, load_toml


def run_metrics(args: argparse.Namespace) -> int:
    settings = MetricSettings()
    if args.scenario is not None:
        table = load_toml(args.scenario).get("metrics", {})
        if not isinstance(table, dict):
            raise InvalidSetting(f"{args.scenario}: [metrics] must be a table")
        settings = from_dict(MetricSettings, table, f"{args.scenario} [metrics]")
    kinematics = TiagoKinematics(load_robot(args.scenario)) if args.place is not None else None
    place = None if args.place is None else np.array(args.place, dtype=float)
    metrics = bag_metrics(args.bag, place, settings, kinematics)
    print(json.dumps({"bag": str(args.bag), **metrics.as_dict()}, indent=2))
    return 0


def add_metrics_command(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "metrics",
        help="tct, csa, cst, SPARC, LDLJ, segments and gripper actions of a trial's bag",
        description="Compute the thesis' metrics of one trial from its bag and print them as JSON.",
    )
    p.add_argument("bag", metavar="BAG", help="ROS 2 bag folder or ROS 1 .bag file")
    p.add_argument(
        "--place",
        nargs=3,
        type=float,
        metavar=("X", "Y", "Z"),
        help="place position in base_footprint [m]; needed for tct and the retreat",
    )
    p.add_argument("--scenario", metavar="TOML", help="scenario with [metrics] and [robot]")
    p.set_defaults(func=run_metrics)
