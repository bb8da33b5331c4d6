"""`itcm scene`: the MuJoCo scene rendered offscreen (PNG) and written as MJCF."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from itcm.atomic import atomic_path
from itcm.errors import InvalidSetting
from itcm.settings import from_dict, load_toml
from sim.physics import Physics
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
        "scenario's [scene] settings and render it offscreen (EGL, else OSMesa, unless "
        "MUJOCO_GL is set).",
    )
    p.add_argument("scenario", nargs="?", help="scenario TOML file (default: built-in)")
    p.add_argument("--out", default="out/scene", help="output folder (default: out/scene)")
    p.set_defaults(func=_scene)
