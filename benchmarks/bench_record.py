"""Recording through the whole chain: real-time factor and workspace coverage.

1. Real-time factor (simulated s per wall s) of one process with the controller in
   the loop, with and without the 1 kHz master stream written to the bag, and of
   all local cores (one shard per core). Target: ≥ 30× on one process, i.e. the
   thesis' 53 min of sweep in under 2 minutes.
2. Coverage: distinct cells (5 cm, π/8) of the map that the first N minutes of one
   seeded raster sweep fill, for N = 1, 5, 15, 53, and how many of them are level
   (roll = pitch = 0: the ones a task on the floor can use) — the curve that tells a
   user how long to sweep.

Run: `.venv/bin/python benchmarks/bench_record.py [--minutes-rtf 1] [--skip-coverage]`.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import tempfile
import time
from pathlib import Path

import numpy as np
from targets import check, finish

from itcm.builder import build_map
from itcm.recording import load_recording
from itcm.robot import TiagoKinematics
from sim.recorder import RecordSettings, record
from sim.scene import SceneSettings

SCENE = SceneSettings()
TARGET_RTF = 30.0  # real-time factor of 1 process, /joint_states only (README)
TARGET_SWEEP_S = 120.0  # the thesis' 53 min 17 s of sweep on all cores [s] (README)


def real_time_factor(settings: RecordSettings, out: Path) -> float:
    start = time.perf_counter()
    results = record(SCENE, settings, out, show_progress=False)
    return sum(r.sim_seconds for r in results) / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes-rtf", type=float, default=1.0)
    parser.add_argument("--coverage-minutes", type=float, default=53.283)
    parser.add_argument("--skip-coverage", action="store_true")
    args = parser.parse_args()
    cores = os.cpu_count() or 1
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        base = RecordSettings(minutes=args.minutes_rtf)
        one = real_time_factor(base, tmp / "one")
        quiet = real_time_factor(dataclasses.replace(base, master_log=False), tmp / "quiet")
        many = real_time_factor(
            dataclasses.replace(base, minutes=args.minutes_rtf * cores, shards=cores),
            tmp / "many",
        )
        print(f"real-time factor, 1 process, master stream at 1 kHz: {one:5.1f}x")
        print(f"real-time factor, 1 process, /joint_states only:     {quiet:5.1f}x")
        print(f"real-time factor, {cores} processes (all cores):         {many:5.1f}x")
        print(f"  53 min 17 s of sweep take {53.283 * 60 / many / 60:.1f} min on {cores} cores")
        check(
            "real-time factor, 1 process, /joint_states only", quiet, TARGET_RTF, "x", at_most=False
        )
        if args.skip_coverage:
            finish()
            return
        sweep = dataclasses.replace(
            base, minutes=args.coverage_minutes, shards=cores, master_log=False
        )
        start = time.perf_counter()
        record(SCENE, sweep, tmp / "sweep", show_progress=True)
        seconds = time.perf_counter() - start
        print(f"recorded {args.coverage_minutes:.1f} min in {seconds:.0f} s")
        if args.coverage_minutes == parser.get_default("coverage_minutes"):
            check(f"the thesis' sweep on {cores} cores", seconds, TARGET_SWEEP_S, "s", at_most=True)
        rec = load_recording([tmp / "sweep"])
        kin = TiagoKinematics()
        t_min = (rec.stamps - rec.stamps[0]) / 60e9
        print("minutes  samples   cells  level cells")
        for minutes in (1, 5, 15, 53):
            keep = t_min < minutes
            m = build_map(rec.arm()[keep], rec.lift()[keep], kin)
            level = int(np.sum((m.cells[:, 3] == 0) & (m.cells[:, 4] == 0)))
            print(f"{minutes:7d}  {keep.sum():7d}  {len(m):6d}  {level:11d}")
    finish()


if __name__ == "__main__":
    main()
