"""`itcm demo`: the whole pipeline on small defaults, with outputs a person can look at.

record (a short seeded sweep through the chain) → build (the ITCM) → plan (the
paper's pick-and-place) → replay (the best and worst base pose tried in the scene
of the scenario's `[scene]`, the task placed by its `[task.world]`: each picks and
places the cup, filmed from the head camera). Each step runs the same subcommand a
user would type; every file lands in one output folder, marked as the demo's
(`itcm.outputs.MANIFEST`): an existing one is replaced only with `--overwrite`.
"""

from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path
from typing import Any

from itcm import outputs
from itcm.atomic import atomic_path
from itcm.cli import main as itcm
from itcm.commands.flags import positive_float
from itcm.errors import ItcmError
from itcm.mapfile import load_map
from itcm.merge import plan
from itcm.resources import SCENARIOS
from itcm.scenario import load_task_settings
from sim.commands.scene import render_scene, scene_settings
from sim.film import film_pick_place
from sim.reach import ReachCheck, reach_position


def _run(*args: str) -> None:
    print(f"\n$ itcm {' '.join(args)}", flush=True)
    if itcm(list(args)) != 0:
        raise ItcmError(f"`itcm {' '.join(args)}` failed (see above)")


def run_demo(
    out: Path, minutes: float, scenario: Path, shards: int, overwrite: bool = False
) -> dict[str, Any]:
    """Run the pipeline into `out`; returns the summary also written to `demo.json`.

    `overwrite` replaces an earlier demo's folder (and, inside it, its outputs).
    """
    with outputs.claimed(
        [(out, outputs.output_folder("demo"))], overwrite=overwrite, inputs=[scenario]
    ):
        return _run_demo(out, minutes, scenario, shards, ["--overwrite"] if overwrite else [])


def _run_demo(
    out: Path, minutes: float, scenario: Path, shards: int, overwrite: list[str]
) -> dict[str, Any]:
    out.mkdir(parents=True, exist_ok=True)
    outputs.write_manifest(out, "demo")
    files: dict[str, Any] = {"scene": render_scene(scene_settings(str(scenario)), out / "scene")}
    sweep, itcm_map = out / "sweep", out / "map.itcm.npz"
    _run(
        "record",
        "--minutes",
        f"{minutes:g}",
        "--shards",
        str(shards),
        "--out",
        str(sweep),
        *overwrite,
    )
    _run(
        "build",
        *overwrite,
        str(sweep),
        "--out",
        str(itcm_map),
        "--png",
        str(out / "map.png"),
        "--text",
        str(out / "map.txt"),
    )
    _run(
        "plan",
        *overwrite,
        str(scenario),
        "--map",
        str(itcm_map),
        "--png",
        str(out / "plan.png"),
        "--json",
        str(out / "plan.json"),
    )
    task_settings = load_task_settings(scenario)
    task, task_map = plan(load_map(itcm_map), task_settings)
    scene, T_world_task = scene_settings(str(scenario)), task_settings.world.matrix()
    check = ReachCheck(scene)
    try:
        reaches = {
            name: reach_position(base, task, 0, T_world_task, pick=True, check=check)
            for name, base in (("best", task_map.best), ("worst", task_map.worst))
        }
    finally:
        check.close()
    replays = {}
    for name, base in (("best", task_map.best), ("worst", task_map.worst)):
        d, tries = base.as_dict(), reaches[name]
        k = max(range(len(tries)), key=lambda i: (tries[i].cup_rise, -tries[i].position_error))
        video, overview = out / f"{name}_head_camera.mp4", out / f"{name}_overview.png"
        film = film_pick_place(base, task, k, video, overview, scene, T_world_task)
        placed = film.placement
        replays[name] = {
            "base_pose_task": d,
            "reach_per_grasp_yaw_deg": {
                f"{math.degrees(r.yaw):+.0f}": {
                    "position_error_m": r.position_error,
                    "orientation_error_deg": math.degrees(r.orientation_error),
                    "cup_rise_m": r.cup_rise,
                }
                for r in tries
            },
            "filmed_grasp_yaw_deg": math.degrees(tries[k].yaw),
            "video": film.video,
            "overview": film.overview,
            "cup_rise_m": placed.reach.cup_rise,
            "cup_distance_from_place_m": placed.cup_distance,
            "cup_placed_inside": placed.inside,
        }
        print(
            f"\n{name}: base ({d['x']:+.2f}, {d['y']:+.2f}) m, yaw {d['yaw_deg']:+.1f}°, "
            f"score {d['score']:.3f}; grasp yaw {math.degrees(tries[k].yaw):+.0f}° "
            f"reached to {tries[k].position_error * 1e3:.1f} mm, "
            f"{math.degrees(tries[k].orientation_error):.1f}°; cup lifted "
            f"{placed.reach.cup_rise * 100:.1f} cm, placed {placed.cup_distance * 100:.1f} cm "
            f"from the place centre ({'inside' if placed.inside else 'outside'}) → {film.video}"
        )
    files["replay"] = replays
    with atomic_path(out / "demo.json", ".json") as tmp:
        tmp.write_text(json.dumps(files, indent=1) + "\n")
    return files


def _demo(args: argparse.Namespace) -> int:
    run_demo(Path(args.out), args.minutes, Path(args.scenario), args.shards, args.overwrite)
    return 0


def add_demo_command(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "demo",
        help="the whole pipeline on small defaults (what `make demo` runs)",
        description="record → build → plan → replay on small defaults: a short sweep, "
        "its ITCM, the paper's pick-and-place planned, and the best and worst base "
        "pose filmed from the head camera. Writes PNGs, MP4s and JSON to --out.",
    )
    p.add_argument(
        "--minutes", type=positive_float, default=4.0, help="sweep duration [min] (default 4)"
    )
    p.add_argument(
        "--scenario",
        default=str(SCENARIOS / "pick_and_place.toml"),
        help="task scenario (default: the paper's pick-and-place)",
    )
    p.add_argument(
        "--shards",
        type=int,
        default=os.cpu_count() or 1,
        help="parallel recording shards (default: all cores)",
    )
    p.add_argument("--out", default="out/demo", help="output folder (default: out/demo)")
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace an earlier demo's output folder (never other files)",
    )
    p.set_defaults(func=_demo)
