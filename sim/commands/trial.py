"""`itcm trial`: one pick-and-place trial by a simulated participant, headless.

Writes DIR/trial.json (success, failure reason, tct, phase times, the pose used),
DIR/bag/ (`/joint_states`, `/master/pose`, `/master/buttons` and the truth topics)
and with --video DIR/head_camera.mp4 and DIR/overview.png.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

from itcm import outputs
from itcm.atomic import atomic_path
from itcm.commands.flags import natural_int
from itcm.errors import InvalidSetting
from itcm.mapfile import load_map
from itcm.merge import plan
from itcm.scenario import load_task_settings, settings, table
from itcm.settings import from_dict, load_toml
from itcm.taskmap import BasePose
from sim.commands.scene import scene_settings
from sim.controller import ControllerSettings
from sim.master import MasterSettings
from sim.operator.human import OperatorSettings
from sim.operator.trial import TRIAL_MASTER, TrialScenario, TrialSettings, run_trial
from sim.scene import base_pose_from_task

POSES = ("expert", "itcm-high", "itcm-low")


def trial_scenario(path: str) -> TrialScenario:
    """The `[scene]`, `[master]`, `[controller]`, `[operator]` and `[trial]` tables of a
    scenario TOML (each optional; the master defaults to `TRIAL_MASTER`)."""
    data = load_toml(path)
    master = {**TRIAL_MASTER.__dict__, **table(path, "master", data)}
    return TrialScenario(
        scene=scene_settings(path),
        master=from_dict(MasterSettings, master, f"{path} [master]"),
        controller=settings(ControllerSettings, path, "controller", data),
        operator=settings(OperatorSettings, path, "operator", data),
        trial=settings(TrialSettings, path, "trial", data),
    )


def resolve_base(
    pose: str, scenario_path: str, scenario: TrialScenario, map_path: str | None
) -> BasePose:
    """The base pose in the world (= task) frame with its lift, from `--pose`."""
    lift = scenario.trial.lift
    if pose == "expert":
        x, y, yaw = base_pose_from_task(scenario.scene.expert_task)
        return BasePose(x, y, yaw, lift, float("nan"))
    if pose in ("itcm-high", "itcm-low"):
        if map_path is None:
            raise InvalidSetting(f"--pose {pose} needs --map (the ITCM to plan on)")
        _, task_map = plan(load_map(map_path), load_task_settings(scenario_path))
        return task_map.best_world if pose == "itcm-high" else task_map.worst_world
    try:
        x, y, yaw_deg = (float(v) for v in pose.split(","))
    except ValueError:
        raise InvalidSetting(
            f"--pose must be one of {POSES} or X,Y,YAW_DEG (metres, degrees), got {pose!r}"
        ) from None
    if not all(math.isfinite(v) for v in (x, y, yaw_deg)):
        raise InvalidSetting(f"--pose {pose!r}: values must be finite")
    return BasePose(x, y, math.radians(yaw_deg), lift, float("nan"))


def _trial(args: argparse.Namespace) -> int:
    scenario = trial_scenario(args.scenario)
    base = resolve_base(args.pose, args.scenario, scenario, args.map)
    if args.participant < 0 or args.repetition < 1:
        raise InvalidSetting("--participant must be ≥ 0 and --repetition ≥ 1")
    out = Path(args.out)
    inputs = [args.scenario, *([args.map] if args.map else [])]
    with outputs.claimed(
        [(out, outputs.output_folder("trial"))], overwrite=args.overwrite, inputs=inputs
    ):
        wall = time.perf_counter()
        # the folder is written whole: an interrupted trial leaves no half folder
        with atomic_path(out) as folder:
            folder.mkdir()
            video, overview = (
                (folder / "head_camera.mp4", folder / "overview.png")
                if args.video
                else (None, None)
            )
            record = run_trial(
                scenario,
                base,
                args.participant,
                args.repetition,
                args.seed,
                folder / "bag",
                video,
                overview,
            )
            record["pose"] = args.pose
            (folder / "trial.json").write_text(json.dumps(record, indent=1, allow_nan=False) + "\n")
            outputs.write_manifest(folder, "trial")
    wall = time.perf_counter() - wall
    tct = "—" if record["tct_s"] is None else f"{record['tct_s']:.1f} s"
    print(
        f"{'success' if record['success'] else 'failed: ' + record['failure']}; tct {tct}; "
        f"cup {record['cup_distance_m'] * 100:.1f} cm from the place centre; "
        f"{record['sim_seconds']:.1f} s simulated in {wall:.1f} s → {out}"
    )
    return 0


def add_trial_command(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "trial",
        help="one pick-and-place trial by a simulated participant (headless)",
        description="A simulated participant does the pick-and-place through the "
        "teleoperation loop from a base pose; writes trial.json, bag/ and with "
        "--video head_camera.mp4 and overview.png into --out.",
    )
    p.add_argument("scenario", help="scenario TOML ([task], [operator], [trial], …)")
    p.add_argument("--map", help="ITCM (.itcm.npz) for --pose itcm-high / itcm-low")
    p.add_argument(
        "--pose",
        default="expert",
        help="expert, itcm-high, itcm-low, or X,Y,YAW_DEG of the base in the task frame",
    )
    p.add_argument("--participant", type=int, default=0, help="participant k (default 0)")
    p.add_argument("--repetition", type=int, default=1, help="repetition n ≥ 1 (default 1)")
    p.add_argument("--seed", type=natural_int, default=0, help="seed ≥ 0 (default 0)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--video", action="store_true", help="also write the MP4 and overview PNG")
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace an earlier trial at --out (never other files)",
    )
    p.set_defaults(func=_trial)
