"""`itcm compare`: the task maps of several capability maps side by side.

    itcm compare SCENARIO --maps MAP [MAP ...] --out DIR [--overwrite]

Merges each map (ITCM, ICM, IHCM, ...) for the scenario's `[task]` and writes
`DIR/compare.png` (one panel per map, same axes, like the thesis' Fig. 5) and
`DIR/compare.json` (per map: its kind, cell counts, extents, best and worst pose).
The folder is written whole and atomically; an existing one is replaced only with
`--overwrite` and only if it is an earlier comparison (`itcm.outputs`).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from itcm import outputs
from itcm.atomic import atomic_path
from itcm.compare import compare_maps, plot_compare
from itcm.errors import InvalidSetting
from itcm.mapfile import load_map
from itcm.robot import TiagoKinematics
from itcm.scenario import load_robot, load_task_settings


def run_compare(args: argparse.Namespace) -> int:
    scenario, out = Path(args.scenario), Path(args.out)
    names = [Path(m).name for m in args.maps]
    if len(set(names)) != len(names):
        raise InvalidSetting(f"--maps names a map twice (or two with one file name): {names}")
    with outputs.claimed(
        [(out, outputs.output_folder("compare"))],
        overwrite=args.overwrite,
        inputs=[scenario, *args.maps],
    ):
        settings = load_task_settings(scenario)
        robot_hash = TiagoKinematics(load_robot(scenario)).model_hash
        maps = {Path(m).name: load_map(m, robot_hash=robot_hash) for m in args.maps}
        task, compared = compare_maps(maps, settings)
        result = {"scenario": str(scenario), "maps": [c.as_dict() for c in compared]}
        with atomic_path(out) as tmp:
            tmp.mkdir()
            plot_compare(compared, task, settings, tmp / "compare.png")
            (tmp / "compare.json").write_text(json.dumps(result, indent=1) + "\n")
            outputs.write_manifest(tmp, "compare")
    for c in compared:
        d = c.as_dict()
        line = f"{c.name:<24} {c.kind:<6} map {c.map_cells:>7} cells → task map {d['cells']:>5}"
        if c.task_map is not None:
            b = c.task_map.best
            line += f", best ({b.x:+.2f}, {b.y:+.2f}) m {b.score:.3f}"
        print(line)
    print(f"wrote {out / 'compare.png'} and {out / 'compare.json'}")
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
    p.add_argument(
        "--overwrite", action="store_true", help="replace an earlier comparison (never other files)"
    )
    p.set_defaults(func=run_compare)
