"""`itcm scene`: the MuJoCo scene rendered offscreen (PNG) and written as MJCF."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from itcm import outputs
from itcm.atomic import atomic_path
from itcm.errors import InvalidSetting
from itcm.scenario import robot_table, table
from itcm.settings import from_dict, load_toml
from sim.physics import Physics
from sim.scene import SceneSettings
from sim.views import overview_camera, write_png


def scene_settings(scenario: str | None) -> SceneSettings:
    """`[scene]` table of a scenario TOML file (the robot from its `[robot]`), or defaults."""
    if scenario is None:
        return SceneSettings()
    data = load_toml(scenario)
    scene = table(scenario, "scene", data)
    if "robot" in data:
        if "robot" in scene:
            raise InvalidSetting(f"{scenario}: give the robot in [robot] only, not in [scene]")
        scene["robot"] = robot_table(scenario, data)
    return from_dict(SceneSettings, scene, f"{scenario} [scene]")


def render_scene(settings: SceneSettings, out: Path) -> dict[str, str]:
    """Write the folder `out`: `head_camera.png`, `overview.png`, the compiled `scene.xml`.

    The folder is written whole and atomically, marked as `itcm scene`'s output
    (`itcm.outputs.MANIFEST`); an existing `out` must have been claimed.
    """
    out = Path(out)
    names = {"head_camera": "head_camera.png", "overview": "overview.png", "mjcf": "scene.xml"}
    physics = Physics(settings)
    try:
        with atomic_path(out) as tmp:
            tmp.mkdir()
            write_png(tmp / names["head_camera"], physics.render())
            write_png(tmp / names["overview"], physics.render(overview_camera(physics), 960, 720))
            (tmp / names["mjcf"]).write_text(physics.spec.to_xml())
            outputs.write_manifest(tmp, "scene")
    finally:
        physics.close()
    return {k: str(out / v) for k, v in names.items()}


def _scene(args: argparse.Namespace) -> int:
    inputs = [args.scenario] if args.scenario else []
    with outputs.claimed(
        [(args.out, outputs.output_folder("scene"))], overwrite=args.overwrite, inputs=inputs
    ):
        files = render_scene(scene_settings(args.scenario), Path(args.out))
    print(json.dumps(files, indent=2))
    return 0


def add_scene_command(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "scene",
        help="render the scene: head-camera PNG, overview PNG, compiled MJCF",
        description="Build the MuJoCo scene (TIAGo, gripper, table, cup, lamp) from a "
        "scenario's [scene] settings and render it offscreen (EGL, else OSMesa, unless "
        "MUJOCO_GL is set).",
    )
    p.add_argument("scenario", nargs="?", help="scenario TOML file (default: built-in)")
    p.add_argument("--out", default="out/scene", help="output folder (default: out/scene)")
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace an earlier output folder of `itcm scene` (never other files)",
    )
    p.set_defaults(func=_scene)
