"""Kinematic maps: sampling rate with self-collision, memory, build time, IK agreement.

    python benchmarks/bench_kinematic.py [--samples N] [--queries Q] [--workers W]
                                         [--itcm MAP]

Prints, for the ICM/IHCM on the 5 cm / π/8 grid:
- the joint-space path (`method = "samples"`): samples per second with
  self-collision on `workers` processes, peak memory (this process and its
  workers), build time;
- the IK path (`method = "ik"`, level cells): build time and cell count;
- agreement with the IK ground truth on `queries` random level TCP poses in the
  height band (RM4D's protocol): the confusion matrix of each map, and of `--itcm`
  if given (it is not meant to hold every reachable pose: its recall says how
  much it leaves out);
- with `--itcm`, the task-map cell counts of the paper's task for each map.

Targets (issue 11, against sampled_reachability_maps' 81,000 samples/s on 2
threads): ≥ 162,000 samples/s with self-collision, ≤ 1 GiB peak, ≥ 95 % agreement
of the IK map with the ground truth. Exits 1 when one is missed.
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
import time
from pathlib import Path

from itcm.collision import SelfCollision
from itcm.errors import NoFeasibleBase
from itcm.groundtruth import Confusion, decide, draw_poses, map_says
from itcm.kinematic_map import KinematicMapSettings, build_kinematic_map
from itcm.mapfile import load_map
from itcm.merge import plan
from itcm.robot import TiagoKinematics
from itcm.scenario import load_task_settings

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "pick_and_place.toml"
RATE_TARGET = 162_000.0
MEMORY_TARGET_MIB = 1024.0
AGREEMENT_TARGET = 0.95


def peak_mib() -> float:
    """Peak resident memory [MiB] of this process and of its finished children."""
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    children = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return (own + children) / 1024.0


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--samples", type=int, default=4_000_000)
    p.add_argument("--queries", type=int, default=100_000)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--itcm", type=Path, help="an ITCM file to compare with")
    args = p.parse_args()
    kin = TiagoKinematics()
    out: dict[str, object] = {}

    s = KinematicMapSettings(method="samples", samples=args.samples)
    start = time.perf_counter()
    ihcm_samples = build_kinematic_map("ihcm", s, workers=args.workers)
    t = time.perf_counter() - start
    rate = args.samples / t
    out["samples"] = {
        "samples": args.samples,
        "seconds": round(t, 2),
        "samples_per_s": round(rate),
        "cells": len(ihcm_samples),
        "free_in_band": ihcm_samples.meta.n_kept,
    }
    start = time.perf_counter()
    ihcm = build_kinematic_map("ihcm", KinematicMapSettings(method="ik"), workers=args.workers)
    t_ik = time.perf_counter() - start
    out["ik"] = {"seconds": round(t_ik, 2), "cells": len(ihcm), "targets": ihcm.meta.n_samples}
    out["peak_mib"] = round(peak_mib(), 1)

    start = time.perf_counter()
    T = draw_poses(kin, args.queries, 7, s.lift, s.build.reference_height, s.build.grid.step)
    truth = decide(kin, T, s.lift, collision=SelfCollision(kin)).reachable
    out["ground_truth"] = {
        "queries": args.queries,
        "reachable_share": round(float(truth.mean()), 4),
        "seconds": round(time.perf_counter() - start, 1),
    }
    maps = {"ihcm (ik)": ihcm, "ihcm (samples)": ihcm_samples}
    if args.itcm:
        maps["itcm"] = load_map(args.itcm, robot_hash=kin.model_hash)
    settings = load_task_settings(SCENARIO)
    for name, m in maps.items():
        c = Confusion.of(map_says(m, T), truth)
        entry: dict[str, object] = {k: round(v, 4) for k, v in c.as_dict().items()}
        try:
            entry["task_map_cells"] = len(plan(m, settings)[1])
        except NoFeasibleBase:
            entry["task_map_cells"] = 0
        out[name] = entry
    print(json.dumps(out, indent=1))

    agreement = out["ihcm (ik)"]["accuracy"]  # type: ignore[index]
    misses = []
    if rate < RATE_TARGET:
        misses.append(f"rate {rate:,.0f} < {RATE_TARGET:,.0f} samples/s")
    if out["peak_mib"] > MEMORY_TARGET_MIB:  # type: ignore[operator]
        misses.append(f"peak {out['peak_mib']} MiB > {MEMORY_TARGET_MIB} MiB")
    if agreement < AGREEMENT_TARGET:
        misses.append(f"agreement {agreement} < {AGREEMENT_TARGET}")
    for m in misses:
        print(f"target missed: {m}", file=sys.stderr)
    return 1 if misses else 0


if __name__ == "__main__":
    sys.exit(main())
