"""`itcm plan`: a scenario's task and a map file → where the robot should stand.

    itcm plan SCENARIO --map MAP [--png PATH] [--json PATH] [--lift-limits LO HI]

Reads the scenario's `[task]` table (with its `[task.world]` pose of the task frame),
the map with `itcm.mapfile.load_map` (refused if it belongs to another robot than the
scenario's `[robot]`), merges the TS-ITCM, prints the best and worst
base pose in the task frame and in the world, and also as the task frame seen from
the base (x forward, y left, θ: the thesis' Table 1) with the distance and turn of
each from the Expert pose (`[task.expert]`, SPEC §6), and writes a top-down PNG and
a JSON of the result (both atomically; by default beside the map, named after the
map and the scenario).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from itcm.atomic import atomic_path
from itcm.commands.build import load_robot
from itcm.map import ItcmMap
from itcm.mapfile import load_map
from itcm.merge import LIFT_LIMITS, plan
from itcm.plot import plot_task_map
from itcm.robot import TiagoKinematics
from itcm.task import Task, load_task_settings
from itcm.task_settings import TaskSettings
from itcm.taskmap import BasePose, TaskMap, base_from_frame_in_base


def _pose_line(name: str, pose: BasePose) -> str:
    return (
        f"{name:<14} x {pose.x:+.3f} m  y {pose.y:+.3f} m  yaw {math.degrees(pose.yaw):+7.2f} deg"
        f"  lift {pose.lift:.3f} m  score {pose.score:.3f}"
    )


def expert_pose(settings: TaskSettings) -> BasePose:
    """The Expert condition's base pose in the task frame (lift and score 0: unknown)."""
    e = settings.expert
    return base_from_frame_in_base(e.x, e.y, math.radians(e.theta_deg))


def table1(pose: BasePose, expert: BasePose) -> dict[str, float]:
    """`pose` as the thesis' Table 1 has it: the task frame seen from the base (x
    forward, y left [m], theta_deg), and distance [m] and turn [deg] from the Expert."""
    x, y, theta = pose.frame_in_base()
    distance, turn = pose.offset_from(expert)
    return {
        "x": x,
        "y": y,
        "theta_deg": math.degrees(theta),
        "from_expert_m": distance,
        "from_expert_deg": math.degrees(turn),
    }


def _table1_line(name: str, row: dict[str, float]) -> str:
    return (
        f"{name:<14} task frame from the base: x {row['x']:+.3f} m  y {row['y']:+.3f} m  "
        f"θ {row['theta_deg']:+7.2f} deg;  from Expert {row['from_expert_m']:.3f} m, "
        f"{row['from_expert_deg']:+.1f} deg"
    )


def summary(itcm_map: ItcmMap, task: Task, tm: TaskMap, settings: TaskSettings) -> str:
    """Lines for a person: the map, the task, the TS-ITCM and its best and worst pose."""
    lo, hi = itcm_map.extent()
    dxyz, dyaw = task.max_snap_error()
    expert = expert_pose(settings)
    lifts = ", ".join(f"{v:.3f}" for v in np.unique(tm.lift.round(6)))
    return "\n".join(
        [
            f"map: {len(itcm_map)} cells ({itcm_map.meta.kind}, TCP height "
            f"{itcm_map.meta.reference_height:g} m, lift {itcm_map.meta.lift:.3f} m), extent "
            + ", ".join(f"{a} {lo[i]:+.2f} … {hi[i]:+.2f} m" for i, a in enumerate("xyz")),
            f"task: {task.kind}, {len(task.positions)} positions, {task.n_poses} TCP poses, "
            f"snapped by at most {dxyz * 100:.1f} cm and {math.degrees(dyaw):.1f} deg",
            *[
                f"  position {i}: grasp yaws left out "
                + ", ".join(f"{math.degrees(a):+.0f}" for a in p.left_out_yaws)
                + " deg (they would hit the door or put the wrist on a table)"
                for i, p in enumerate(task.positions)
                if p.left_out_yaws.size
            ],
            f"TS-ITCM: {len(tm)} base cells, lifts {lifts} m",
            _pose_line("best (task)", tm.best),
            _pose_line("best (world)", tm.best_world),
            _table1_line("best", table1(tm.best, expert)),
            _pose_line("worst (task)", tm.worst),
            _pose_line("worst (world)", tm.worst_world),
            _table1_line("worst", table1(tm.worst, expert)),
            f"{'Expert (task)':<14} x {expert.x:+.3f} m  y {expert.y:+.3f} m  yaw "
            f"{math.degrees(expert.yaw):+7.2f} deg  (task frame from the base: x "
            f"{settings.expert.x:+.3f} m  y {settings.expert.y:+.3f} m  θ "
            f"{settings.expert.theta_deg:+.2f} deg)",
        ]
    )


def _poses_json(T: np.ndarray) -> list[list[float]]:
    """Rows x, y, z [m], yaw [deg] of level poses T (K, 4, 4)."""
    yaw = np.degrees(np.arctan2(T[:, 1, 0], T[:, 0, 0]))
    return np.column_stack([T[:, :3, 3], yaw]).round(9).tolist()


def _task_json(task: Task, settings: TaskSettings) -> dict[str, Any]:
    positions = []
    for p in task.positions:
        positions.append(
            {
                "target": p.target.tolist(),
                "grasps_xyz_yawdeg": _poses_json(p.T_task_tcp),
                "pre_grasps_xyz_yawdeg": None
                if p.T_task_pre is None
                else _poses_json(p.T_task_pre),
                "snap_error_xyz_yaw": p.snap_error.tolist(),
                "pre_snap_error_xyz_yaw": (
                    None if p.pre_snap_error is None else p.pre_snap_error.tolist()
                ),
                "left_out_yaws_deg": np.degrees(p.left_out_yaws).tolist(),
            }
        )
    return {
        "kind": task.kind,
        "height": settings.height,
        "pre_grasp_steps": task.pre_grasp_steps,
        "n_poses": task.n_poses,
        "positions": positions,
    }


def result_json(
    scenario: Path,
    map_path: Path,
    itcm_map: ItcmMap,
    task: Task,
    settings: TaskSettings,
    tm: TaskMap,
) -> dict[str, Any]:
    """The plan as plain JSON values (frames named, lengths [m], angles [rad] unless _deg)."""
    lo, hi = itcm_map.extent()
    expert = expert_pose(settings)
    return {
        "scenario": str(scenario),
        "map": {
            "path": str(map_path),
            "cells": len(itcm_map),
            "kind": itcm_map.meta.kind,
            "reference_height": itcm_map.meta.reference_height,
            "lift": itcm_map.meta.lift,
            "extent_min": lo.tolist(),
            "extent_max": hi.tolist(),
        },
        "task": _task_json(task, settings),
        "T_world_task": tm.T_world_task.tolist(),
        "ts_itcm": {
            "cells": len(tm),
            "best": {
                "task": tm.best.as_dict(),
                "world": tm.best_world.as_dict(),
                "table1": table1(tm.best, expert),
            },
            "worst": {
                "task": tm.worst.as_dict(),
                "world": tm.worst_world.as_dict(),
                "table1": table1(tm.worst, expert),
            },
            "expert": {
                "task": {k: v for k, v in expert.as_dict().items() if k not in ("lift", "score")},
                "table1": {
                    "x": settings.expert.x,
                    "y": settings.expert.y,
                    "theta_deg": settings.expert.theta_deg,
                },
            },
            "base_poses_task_frame": {
                "x": tm.x.round(9).tolist(),
                "y": tm.y.round(9).tolist(),
                "yaw": tm.yaw.round(9).tolist(),
                "lift": tm.lift.round(9).tolist(),
                "score": tm.score.tolist(),
            },
        },
    }


def run_plan(args: argparse.Namespace) -> int:
    scenario, map_path = Path(args.scenario), Path(args.map)
    settings = load_task_settings(scenario)
    robot = TiagoKinematics(load_robot(scenario))
    itcm_map = load_map(map_path, robot_hash=robot.model_hash)
    task, tm = plan(itcm_map, settings, tuple(args.lift_limits))
    stem = f"{map_path.stem}.{scenario.stem}.plan"
    png = Path(args.png) if args.png else map_path.with_name(stem + ".png")
    out = Path(args.json) if args.json else map_path.with_name(stem + ".json")
    plot_task_map(tm, task, png, keep_out=settings.keep_out)
    data = result_json(scenario, map_path, itcm_map, task, settings, tm)
    data["png"] = str(png)
    with atomic_path(out, suffix=".json") as tmp:
        tmp.write_text(json.dumps(data, indent=1) + "\n")
    print(summary(itcm_map, task, tm, settings))
    print(f"wrote {png} and {out}")
    return 0


def add_plan_command(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "plan",
        help="where to stand for a task: the TS-ITCM of a scenario's task from a map",
        description="Merge a map into the task-specific map of a scenario's [task] and "
        "print the best and worst base pose.",
    )
    p.add_argument("scenario", metavar="SCENARIO", help="scenario TOML with a [task] table")
    p.add_argument("--map", required=True, metavar="MAP", help="map file written by `itcm build`")
    p.add_argument("--png", metavar="PATH", help="picture to write (default: beside the map)")
    p.add_argument("--json", metavar="PATH", help="result to write (default: beside the map)")
    p.add_argument(
        "--lift-limits",
        nargs=2,
        type=float,
        default=list(LIFT_LIMITS),
        metavar=("LO", "HI"),
        help="lift range [m] a base pose may use (default: TIAGo's %(default)s)",
    )
    p.set_defaults(func=run_plan)
