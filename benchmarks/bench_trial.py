"""One trial's wall and simulated time, head-camera rendering on and off.

With perception on the head camera is rendered (segmentation, `[trial] camera`
pixels) at the operator's update rate; off, the loop and controller run alone and
the operator sees nothing (it then waits, blind, until the time limit: the same
simulated time is run both ways). Target: a trial at ≥ 5× real time on one core
with perception on, taken per CPU second of the process (all its threads: software
GL renders in several; the machine may be shared, so the wall-clock figure, printed
beside it, counts other programs' time too). Exits non-zero when the target is missed.

Run: `.venv/bin/python benchmarks/bench_trial.py [--seconds 30] [--seed 1]`.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time

from itcm.taskmap import BasePose
from sim.operator.trial import TrialScenario, TrialSettings, run_trial
from sim.scene import SceneSettings, base_pose_from_task

TARGET = 5.0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=30.0, help="simulated seconds")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    expert = BasePose(*base_pose_from_task(SceneSettings().expert_task), 0.03, 0.0)
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    factors = {}
    for perception in (True, False):
        trial = TrialSettings(max_seconds=args.seconds, perception=perception)
        scenario = dataclasses.replace(TrialScenario(), trial=trial)
        start, cpu = time.perf_counter(), time.process_time()
        record = run_trial(scenario, expert, 0, 1, args.seed)
        wall, cpu = time.perf_counter() - start, time.process_time() - cpu
        sim = record["sim_seconds"]
        factors[perception] = sim / cpu
        print(
            f"perception {'on ' if perception else 'off'}: {sim:.1f} s simulated in "
            f"{wall:.1f} s wall, {cpu:.1f} CPU s → {sim / wall:.1f}× real time wall, "
            f"{factors[perception]:.1f}× per CPU second ({record['failure'] or 'success'})"
        )
    ok = factors[True] >= TARGET
    print(f"target ≥ {TARGET:.0f}× per CPU second with perception on: {'met' if ok else 'MISSED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
