"""`itcm record`: a scripted sweep through the telemanipulation chain into ROS 2 bags."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from itcm.settings import from_dict, load_toml
from sim.commands.scene import scene_settings
from sim.recorder import RecordSettings, record


def record_settings(scenario: str | None, **overrides: object) -> RecordSettings:
    """`[record]` table of a scenario (or the defaults), with command-line overrides."""
    table = {} if scenario is None else dict(load_toml(scenario).get("record", {}))
    sweep = dict(table.get("sweep", {}))
    for key in ("seed", "strategy"):
        if overrides.get(key) is not None:
            sweep[key] = overrides.pop(key)
    table["sweep"] = sweep
    if overrides.pop("no_filter", False):
        table["master"] = {**table.get("master", {}), "filter": False}
    table.update({k: v for k, v in overrides.items() if v is not None})
    return from_dict(RecordSettings, table, f"{scenario or 'defaults'}: [record]")


def _record(args: argparse.Namespace) -> int:
    settings = record_settings(
        args.scenario,
        minutes=args.minutes,
        shards=args.shards,
        workers=args.workers,
        seed=args.seed,
        strategy=args.strategy,
        no_filter=args.no_filter,
        lift=args.lift,
    )
    results = record(scene_settings(args.scenario), settings, Path(args.out))
    sim = sum(r.sim_seconds for r in results)
    wall = max(r.wall_seconds for r in results)
    print(
        json.dumps(
            {
                "bags": [r.path for r in results],
                "joint_states": sum(r.joint_states for r in results),
                "master_samples": sum(r.master_samples for r in results),
                "sim_seconds": sim,
                "real_time_factor": sim / wall,
            },
            indent=2,
        )
    )
    return 0


def add_record_command(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "record",
        help="sweep the workspace through the telemanipulation chain into ROS 2 bags",
        description="A scripted virtual master sweeps its workspace; the whole-body "
        "controller drives the simulated arm; /joint_states (50 Hz) and the master's "
        "pose stream are written to a ROS 2 bag (one per shard). Interrupting keeps "
        "what was recorded so far.",
    )
    p.add_argument("scenario", nargs="?", help="scenario TOML with a [record] table")
    p.add_argument("--minutes", type=float, help="sweep duration [min]")
    p.add_argument("--out", required=True, help="bag path (a folder of shard bags if --shards > 1)")
    p.add_argument("--seed", type=int, help="sweep seed")
    p.add_argument("--strategy", choices=("raster", "random"), help="sweep strategy")
    p.add_argument("--shards", type=int, help="independent time slices (parallel processes)")
    p.add_argument("--workers", type=int, help="processes (default: all cores)")
    p.add_argument("--lift", type=float, help="torso lift [m], fixed during the sweep")
    p.add_argument("--no-filter", action="store_true", help="record without the height filter")
    p.set_defaults(func=_record)
