"""Subcommands of `itcm` that need the simulator (registered via entry points)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from itcm.atomic import atomic_path
from itcm.errors import InvalidSetting
from itcm.settings import from_dict, load_toml
from sim.physics import Physics
from sim.recorder import RecordSettings, record
from sim.scene import SceneSettings
from sim.views import overview_camera, write_png


def scene_settings(scenario: str | None) -> SceneSettings:
    """`[scene]` table of a scenario TOML file (the robot from its `[robot]`), or defaults."""
    if scenario is None:
        return SceneSettings()
    data = load_toml(scenario)
    table = dict(data.get("scene", {}))
    if "robot" in data:
        if "robot" in table:
            raise InvalidSetting(f"{scenario}: give the robot in [robot] only, not in [scene]")
        table["robot"] = data["robot"]
    return from_dict(SceneSettings, table, f"{scenario}: [scene]")


def render_scene(settings: SceneSettings, out: Path) -> dict[str, str]:
    """Write `head_camera.png`, `overview.png` and the compiled `scene.xml` to `out`."""
    physics = Physics(settings)
    try:
        files = {"head_camera": out / "head_camera.png", "overview": out / "overview.png"}
        write_png(files["head_camera"], physics.render())
        write_png(files["overview"], physics.render(overview_camera(physics), 960, 720))
        files["mjcf"] = out / "scene.xml"
        with atomic_path(files["mjcf"], ".xml") as tmp:
            tmp.write_text(physics.spec.to_xml())
    finally:
        physics.close()
    return {k: str(v) for k, v in files.items()}


def _scene(args: argparse.Namespace) -> int:
    files = render_scene(scene_settings(args.scenario), Path(args.out))
    print(json.dumps(files, indent=2))
    return 0


def add_scene_command(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "scene",
        help="render the scene: head-camera PNG, overview PNG, compiled MJCF",
        description="Build the MuJoCo scene (TIAGo, gripper, table, cup, lamp) from a "
        "scenario's [scene] settings and render it offscreen (set MUJOCO_GL=egl).",
    )
    p.add_argument("scenario", nargs="?", help="scenario TOML file (default: built-in)")
    p.add_argument("--out", default="out/scene", help="output folder (default: out/scene)")
    p.set_defaults(func=_scene)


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
    p.add_argument("--no-filter", action="store_true", help="record without the height filter")
    p.set_defaults(func=_record)
