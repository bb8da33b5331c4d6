"""Issue 9's trial checks: 20 seeded Expert trials of one participant, and a base
pose outside the TS-ITCM.

1. From the Expert pose (SPEC.md §6) participant 0 does 20 trials (seeds 0…19,
   repetition 1 each, so no learning): success count (target ≥ 18), tct, the cup's
   final distance from the place circle's centre, failure reasons.
2. From a base pose outside the map's reach (`--far`: the task 1.3 m ahead, beyond
   the arm), the same participant: fails or takes far longer.

`--indexing` runs them with the master's indexing clutch (`MasterSettings.indexing`;
the operator clutches where a move meets the pen's edge) and prints the clutches per
trial; `--scale S` sets the pen's scale (default the trial master's 15).

Trials run in `--workers` processes. Exits non-zero when fewer than 18 succeed.

Run: `.venv/bin/python benchmarks/bench_expert_trials.py [--trials 20] [--workers 2]
[--indexing] [--scale S]`.
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from itcm.taskmap import BasePose
from sim.master import MasterSettings
from sim.operator.trial import TRIAL_MASTER, TrialScenario, run_trial
from sim.scene import SceneSettings, base_pose_from_task

EXPERT = BasePose(*base_pose_from_task(SceneSettings().expert_task), 0.03, 0.0)
FAR = BasePose(*base_pose_from_task((1.30, 0.20, 0.05)), 0.03, 0.0)


def _one(args: tuple[str, int, MasterSettings]) -> dict:
    name, seed, master = args
    start = time.perf_counter()
    scenario = dataclasses.replace(TrialScenario(), master=master)
    record = run_trial(scenario, EXPERT if name == "expert" else FAR, 0, 1, seed)
    record["wall_seconds"] = time.perf_counter() - start
    record["condition"] = name
    return record


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--far-trials", type=int, default=1)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", help="write every trial's record here")
    parser.add_argument("--indexing", action="store_true", help="the master's indexing clutch")
    parser.add_argument("--scale", type=float, default=TRIAL_MASTER.scale, help="pen scale")
    args = parser.parse_args()
    master = dataclasses.replace(TRIAL_MASTER, indexing=args.indexing, scale=args.scale)
    print(f"master: scale {master.scale:g}, indexing {'on' if master.indexing else 'off'}")
    jobs = [("expert", s, master) for s in range(args.trials)] + [
        ("far", s, master) for s in range(args.far_trials)
    ]
    with ProcessPoolExecutor(args.workers) as pool:
        records = list(pool.map(_one, jobs))
    for name in ("expert", "far"):
        rs = [r for r in records if r["condition"] == name]
        if not rs:
            continue
        ok = [r for r in rs if r["success"]]
        tct = [r["tct_s"] for r in ok if r["tct_s"] is not None]
        dist = [r["cup_distance_m"] for r in rs]
        reasons = collections.Counter(r["failure"] for r in rs if not r["success"])
        print(f"\n{name}: {len(ok)}/{len(rs)} succeeded")
        if tct:
            print(
                f"  tct {np.mean(tct):.1f} ± {np.std(tct):.1f} s "
                f"(min {min(tct):.1f}, max {max(tct):.1f})"
            )
        print(
            f"  cup's final distance from the place centre {np.mean(dist) * 100:.1f} ± "
            f"{np.std(dist) * 100:.1f} cm (max {max(dist) * 100:.1f})"
        )
        print(
            f"  simulated {np.mean([r['sim_seconds'] for r in rs]):.1f} s per trial, "
            f"wall {np.mean([r['wall_seconds'] for r in rs]):.1f} s"
        )
        if master.indexing:
            clutches = [r["clutches"] for r in rs]
            print(
                f"  clutches per trial {np.mean(clutches):.1f} ± {np.std(clutches):.1f} "
                f"(max {max(clutches)}; in {sum(c > 0 for c in clutches)} trials); "
                f"edge hits {np.mean([r['edge_hits'] for r in rs]):.1f}"
            )
        for reason, n in reasons.most_common():
            print(f"  failed ×{n}: {reason}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(records, f, indent=1)
    print(f"load average {os.getloadavg()[0]:.1f}")
    expert_ok = sum(r["success"] for r in records if r["condition"] == "expert")
    return 0 if expert_ok >= 0.9 * args.trials else 1  # ≥ 18 of 20


if __name__ == "__main__":
    sys.exit(main())
