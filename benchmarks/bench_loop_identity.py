"""The one loop changes nothing it replaced: bags and reaches against a reference revision.

The same short recordings (a raster and a seeded random sweep, one process; a raster
in two shards) and the same reach check (pick from the plan's best, worst and the
Expert pose, every grasp yaw) are run by this tree and by a reference revision of the
repository (extracted with `git archive`, run in its own process). Reported: whether
every bag file is byte-identical, and the largest difference of the reach results.
Exit 1 if a bag differs or a grasp is reached (1 cm, 2°) by one tree and not the other.

Run: `.venv/bin/python benchmarks/bench_loop_identity.py [--ref REV] [--map MAP]`
(default: the revision before the loop, `39335dd`; without `--map` a 4-minute sweep
is recorded by this tree and built into the map both trees plan with).
"""

from __future__ import annotations

import argparse
import filecmp
import json
import math
import os
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RECORDINGS = {
    "raster": {},
    "random": {"strategy": "random", "seed": 7},
    "raster_2_shards": {"shards": 2},
}


def worker(out: Path, itcm_map: Path, scenario: Path) -> None:
    """Record the recordings and run the reach check with the tree on `sys.path`."""
    from itcm.mapfile import load_map
    from itcm.merge import BasePose, plan

    try:
        from itcm.scenario import load_task_settings
    except ImportError:  # a reference revision from before itcm/scenario.py
        from itcm.task import load_task_settings
    from sim.reach import reach_position
    from sim.recorder import RecordSettings, record
    from sim.scene import SceneSettings, base_pose_from_task
    from sim.sweep import SweepSettings

    for name, opts in RECORDINGS.items():
        shards = opts.get("shards", 1)
        sweep = SweepSettings(**{k: v for k, v in opts.items() if k != "shards"})
        settings = RecordSettings(minutes=0.1, shards=shards, workers=1, sweep=sweep)
        record(SceneSettings(), settings, out / name / "bag", show_progress=False)
    task, task_map = plan(load_map(itcm_map), load_task_settings(scenario))
    s = SceneSettings()
    poses = {
        "best": task_map.best,
        "worst": task_map.worst,
        "expert": BasePose(*base_pose_from_task(s.expert_task), s.lift, math.nan),
    }
    reaches = {}
    for name, base in poses.items():
        reaches[name] = [
            {
                "base": [base.x, base.y, base.yaw, base.lift],
                "yaw": r.yaw,
                "position_error": r.position_error,
                "orientation_error": r.orientation_error,
                "cup_rise": r.cup_rise,
                "reached": r.reached(),
            }
            for r in reach_position(base, task, 0, pick=True)
        ]
    (out / "reach.json").write_text(json.dumps(reaches, indent=1))


def _run_tree(tree: Path, out: Path, itcm_map: Path, scenario: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(tree), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", str(out)]
    cmd += ["--map", str(itcm_map), "--scenario", str(scenario)]
    subprocess.run(cmd, env=env, cwd=tree, check=True)


def _record_map(out: Path) -> Path:
    from itcm.builder import build_map
    from itcm.mapfile import save_map
    from itcm.recording import load_recording
    from itcm.robot import TiagoKinematics
    from sim.recorder import RecordSettings, record
    from sim.scene import SceneSettings

    record(SceneSettings(), RecordSettings(minutes=4.0, shards=2, master_log=False), out / "b")
    rec = load_recording([out / "b"])
    path = out / "map.itcm.npz"
    save_map(build_map(rec.arm(), rec.lift(), TiagoKinematics(), sources=rec.sources), path)
    return path


def _same_files(a: Path, b: Path) -> list[str]:
    """Paths (relative) that differ or exist on one side only."""
    fa = {p.relative_to(a) for p in a.rglob("*") if p.is_file()}
    fb = {p.relative_to(b) for p in b.rglob("*") if p.is_file()}
    diff = sorted(str(p) for p in fa ^ fb)
    diff += [str(p) for p in sorted(fa & fb) if not filecmp.cmp(a / p, b / p, shallow=False)]
    return diff


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ref", default="39335dd", help="reference git revision")
    ap.add_argument("--map", help="map to plan the reach check with")
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "pick_and_place.toml"))
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        worker(Path(args.worker), Path(args.map), Path(args.scenario))
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        ref_tree = tmp / "ref"
        ref_tree.mkdir()
        archive = subprocess.run(
            ["git", "-C", str(ROOT), "archive", args.ref], check=True, capture_output=True
        ).stdout
        (tmp / "ref.tar").write_bytes(archive)
        with tarfile.open(tmp / "ref.tar") as tar:
            tar.extractall(ref_tree, filter="data")
        itcm_map = Path(args.map) if args.map else _record_map(tmp)
        for tree, out in ((ref_tree, tmp / "out_ref"), (ROOT, tmp / "out_new")):
            _run_tree(tree, out, itcm_map, Path(args.scenario))
        bags_ref = [tmp / "out_ref" / n for n in RECORDINGS]
        differing = [d for b in bags_ref for d in _same_files(b, tmp / "out_new" / b.name)]
        print(
            f"bags ({', '.join(RECORDINGS)}; 6 s each): "
            + ("byte-identical" if not differing else f"DIFFER: {differing}")
        )
        ref = json.loads((tmp / "out_ref" / "reach.json").read_text())
        new = json.loads((tmp / "out_new" / "reach.json").read_text())
    same_verdict = True
    for name in ref:
        for a, b in zip(ref[name], new[name], strict=True):
            dp = abs(a["position_error"] - b["position_error"])
            da = abs(a["orientation_error"] - b["orientation_error"])
            dr = abs(a["cup_rise"] - b["cup_rise"])
            same_verdict &= a["reached"] == b["reached"] and a["base"] == b["base"]
            print(
                f"reach {name:6s} grasp {math.degrees(a['yaw']):+4.0f}°: reached "
                f"{a['reached']}/{b['reached']} (ref/loop); |Δ| position {dp:.1e} m, "
                f"angle {da:.1e} rad, cup rise {dr:.1e} m"
            )
    return 0 if not differing and same_verdict else 1


if __name__ == "__main__":
    sys.exit(main())
