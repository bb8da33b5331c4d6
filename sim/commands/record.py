"""`itcm record`: a scripted sweep through the telemanipulation chain into ROS 2 bags."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from itcm.commands.flags import (
    CLUSTER_HELP,
    cluster,
    finite_float,
    natural_int,
    positive_float,
    positive_int,
)
from itcm.interrupts import signal_name
from itcm.outputs import partial_path
from itcm.scenario import table
from itcm.settings import from_dict, load_toml
from sim.commands.scene import scene_settings
from sim.recorder import RecordSettings, kept_joint_states, record


def record_settings(scenario: str | None, **overrides: object) -> RecordSettings:
    """`[record]` table of a scenario (or the defaults), with command-line overrides."""
    data = {} if scenario is None else load_toml(scenario)
    values = table(scenario or "defaults", "record", data)
    sweep = table(scenario or "defaults", "record.sweep", data)
    for key in ("seed", "strategy"):
        if overrides.get(key) is not None:
            sweep[key] = overrides.pop(key)
    values["sweep"] = sweep
    if overrides.pop("no_filter", False):
        master = table(scenario or "defaults", "record.master", data)
        values["master"] = {**master, "filter": False}
    values.update({k: v for k, v in overrides.items() if v is not None})
    return from_dict(RecordSettings, values, f"{scenario or 'defaults'} [record]")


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
    out = Path(args.out)
    try:
        results = record(
            scene_settings(args.scenario),
            settings,
            out,
            overwrite=args.overwrite,
            cluster=args.cluster,
        )
    except KeyboardInterrupt as err:
        print(f"itcm record: {signal_name(err)}: {_kept(out, settings)}", file=sys.stderr)
        raise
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


def _kept(out: Path, settings: RecordSettings) -> str:
    """What an interrupted recording kept, for a person."""
    partial = partial_path(out)
    if partial.exists():
        return f"nothing moved to {out}; what was committed is in {partial}"
    if not out.exists():
        return "nothing was recorded"
    n = kept_joint_states(out)
    return (
        f"the recording at {out} is closed and keeps {n} joint states "
        f"({n / settings.joint_state_hz:.1f} s of the sweep)"
    )


def add_record_command(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "record",
        help="sweep the workspace through the telemanipulation chain into ROS 2 bags",
        description="A scripted virtual master sweeps its workspace; the whole-body "
        "controller drives the simulated arm; /joint_states (50 Hz) and the master's "
        "pose stream are written to a ROS 2 bag (one per shard). The bag is written in "
        "OUT.partial/ and moved to OUT when closed; Ctrl-C or SIGTERM keeps what was "
        "recorded so far, a killed recording leaves OUT.partial/ (itcm build reads it).",
    )
    p.add_argument("scenario", nargs="?", help="scenario TOML with a [record] table")
    p.add_argument("--minutes", type=positive_float, help="sweep duration [min]")
    p.add_argument("--out", required=True, help="bag path (a folder of shard bags if --shards > 1)")
    p.add_argument("--seed", type=natural_int, help="sweep seed (≥ 0)")
    p.add_argument("--strategy", choices=("raster", "random"), help="sweep strategy")
    p.add_argument(
        "--shards", type=positive_int, help="independent time slices (parallel processes)"
    )
    p.add_argument("--workers", type=natural_int, help="processes (default 0: all cores)")
    p.add_argument("--lift", type=finite_float, help="torso lift [m], fixed during the sweep")
    p.add_argument("--cluster", type=cluster, help=CLUSTER_HELP + " (the shards)")
    p.add_argument("--no-filter", action="store_true", help="record without the height filter")
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace an earlier recording at --out (never other files)",
    )
    p.set_defaults(func=_record)
