"""Pick and place from the plan's best, worst and the Expert pose (SPEC.md §6).

record (a seeded raster sweep through the loop) → build → plan the scenario's task →
from each pose and each grasp yaw of the pick, the reach check's scripted operator
grasps the cup, lifts it, carries it along the table edge to the place position
(15 cm in the paper's task), lowers and releases it. Printed per pose and grasp: the
TCP error at the grasp, the cup's rise, its final distance from the place circle's
centre and whether it stands inside the circle. The Expert pose uses the scene's lift.
Target: from the best pose some grasp places the cup inside the circle (exit 1 if not).

Run: `.venv/bin/python benchmarks/bench_pick_place.py [--minutes 4] [--map MAP]
[--scenario scenarios/pick_and_place.toml] [--lift LIFT]`.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import tempfile
import time
from pathlib import Path

from itcm.builder import build_map
from itcm.mapfile import load_map
from itcm.merge import plan
from itcm.recording import load_recording
from itcm.robot import TiagoKinematics
from itcm.scenario import load_task_settings
from itcm.taskmap import BasePose
from sim.commands.scene import scene_settings
from sim.reach import ReachCheck, pick_and_place
from sim.recorder import RecordSettings, record
from sim.scene import base_pose_from_task

ROOT = Path(__file__).resolve().parent.parent


def _map(minutes: float, shards: int, out: Path):
    settings = RecordSettings(minutes=minutes, shards=shards, master_log=False)
    record(scene_settings(None), settings, out, show_progress=False)
    rec = load_recording([out])
    return build_map(rec.arm(), rec.lift(), TiagoKinematics(), sources=rec.sources)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--minutes", type=float, default=4.0, help="sweep length [min]")
    ap.add_argument("--shards", type=int, default=2)
    ap.add_argument("--map", help="use this map instead of recording one")
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "pick_and_place.toml"))
    ap.add_argument("--lift", type=float, help="lift [m] for every pose (default: the plan's)")
    args = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        itcm = load_map(args.map) if args.map else _map(args.minutes, args.shards, Path(tmp) / "b")
    task_settings = load_task_settings(args.scenario)
    task, task_map = plan(itcm, task_settings)
    scene = scene_settings(args.scenario)
    # the Expert's pose in the task frame (SPEC.md §6: the task frame seen from the base)
    expert = BasePose(*base_pose_from_task(scene.expert_task), scene.lift, math.nan)
    poses = {"best": task_map.best, "worst": task_map.worst, "expert": expert}
    if args.lift is not None:
        poses = {n: dataclasses.replace(b, lift=args.lift) for n, b in poses.items()}
    print(f"map: {len(itcm)} cells; TS-ITCM: {len(task_map)} cells; task {args.scenario}")
    print(
        "pose     base x, y [m], yaw [°], lift [m]     grasp   grasp err [mm, °]   "
        "cup rise [cm]  cup to centre [cm]  inside"
    )
    check = ReachCheck(scene)
    placed_from = {}
    try:
        for name, base in poses.items():
            placed_from[name] = False
            for k, yaw in enumerate(task.positions[0].yaws):
                wall = time.perf_counter()
                p = pick_and_place(check, base, task, k, task_settings.world.matrix())
                placed_from[name] |= p.inside
                r = p.reach
                print(
                    f"{name:7s}  ({base.x:+.3f}, {base.y:+.3f}), {math.degrees(base.yaw):+6.1f}, "
                    f"{base.lift:.3f}   {math.degrees(yaw):+5.0f}°  "
                    f"{r.position_error * 1e3:6.1f}, {math.degrees(r.orientation_error):4.1f}"
                    f"        {r.cup_rise * 100:5.1f}          {p.cup_distance * 100:5.1f}"
                    f"           {'yes' if p.inside else 'no '}"
                    f"   ({time.perf_counter() - wall:.1f} s)",
                    flush=True,
                )
    finally:
        check.close()
    print("placed inside the circle from: " + ", ".join(n for n, ok in placed_from.items() if ok))
    return 0 if placed_from["best"] else 1


if __name__ == "__main__":
    sys.exit(main())
