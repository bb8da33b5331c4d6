"""`itcm compare`: the task maps of several capability maps side by side.

    itcm compare SCENARIO --maps MAP [MAP ...] --out DIR [--overwrite]

Merges each map (ITCM, ICM, IHCM, ...) for the scenario's `[task]` and writes
`DIR/compare.png` (one panel per map, same axes, like the thesis' Fig. 5) and
`DIR/compare.json` (per map: its kind, cell counts, extents, best and worst pose).
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from itcm.atomic import atomic_path
from itcm.commands.build import load_robot
from itcm.compare import compare_maps, plot_compare
from itcm.errors import InvalidSetting
from itcm.mapfile import load_map
from itcm.robot import TiagoKinematics
from itcm.task import load_task_settings


def run_compare(args: argparse.Namespace) -> int:
    scenario, out = Path(args.scenario), Path(args.out)
    names = [Path(m).name for m in args.maps]
    if len(set(names)) != len(names):
        raise InvalidSetting(f"--maps names a map twice (or two with one file name): {names}")
    files = [out / "compare.png", out / "compare.json"]
    taken = [str(f) for f in files if os.path.lexists(f)]
    if taken and not args.overwrite:
        raise InvalidSetting(f"{', '.join(taken)} exist; give --overwrite to replace them")
    settings = load_task_settings(scenario)
    robot_hash = TiagoKinematics(load_robot(scenario)).model_hash
    maps = {Path(m).name: load_map(m, robot_hash=robot_hash) for m in args.maps}
    task, compared = compare_maps(maps, settings)
    out.mkdir(parents=True, exist_ok=True)
    plot_compare(compared, task, settings, files[0])
    result = {"scenario": str(scenario), "maps": [c.as_dict() for c in compared]}
    with atomic_path(files[1], ".json") as tmp:
        tmp.write_text(json.dumps(result, indent=1) + "\n")
    for c in compared:
        d = c.as_dict()
        line = f"{c.name:<24} {c.kind:<6} map {c.map_cells:>7} cells → task map {d['cells']:>5}"
        if c.task_map is not None:
            b = c.task_map.best
            line += f", best ({b.x:+.2f}, {b.y:+.2f}) m {b.score:.3f}"
        print(line)
    print(f"wrote {files[0]} and {files[1]}")
    return 0


def add_compare_command(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "compare",
        help="task maps of several capability maps side by side (PNG + JSON)",
        description="Merge each map for the scenario's task and show the task maps "
        "side by side: counts, extents, best and worst base poses.",
    )
    p.add_argument("scenario", metavar="SCENARIO", help="scenario TOML with a [task] table")
    p.add_argument("--maps", nargs="+", required=True, metavar="MAP", help="map files")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--overwrite", action="store_true", help="replace an earlier comparison")
    p.set_defaults(func=run_compare)
