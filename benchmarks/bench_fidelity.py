"""How faithfully the chain records the thesis' sweep: a level TCP at the task height.

Records a sweep (the default 4-minute one of `itcm demo` and the tests, or the
thesis' 53 min 17 s of `scenarios/workspace_sweep.toml`), or reads one given with
`--bags`, and prints:

1. fidelity: share of samples within 5° of level (target ≥ 90 %), the map's mean
   |roll| and |pitch| offset of kept samples from their cell centres (target
   ≤ 0.03 rad), the TCP height's standard deviation (target ≤ 1 cm), the number of
   level cells (roll = pitch = 0);
2. the swept area: TCP x/y extents in `base_footprint` (min…max, 5th–95th pct);
3. the coverage curve: level cells of the map of the first N minutes;
4. per grasp yaw, the share of the kinematically reachable level region (IK on a
   2.5 cm grid at the task height, the recorded lift: `benchmarks/reach.py`) that the
   sweep covers (target ≥ 90 % for the thesis-length sweep). A reachable point
   (x, y, ψ) is covered when a level sample (tilt ≤ 5°, TCP within the build's
   ± 2.5 cm height band) lies within half a map cell of it: |Δx|, |Δy| ≤ 2.5 cm and
   |Δψ| ≤ π/16, i.e. a map cell centred there would hold it. The stricter share on
   the 2.5 cm grid itself (± 1.25 cm) is printed beside it.

Samples past a joint limit by over 1 mrad are counted and left out; the deepest is
printed, and a recording `itcm build` would refuse (past its `limit_tolerance`) is a
missed target. Exits non-zero when a target is missed. Run:
`.venv/bin/python benchmarks/bench_fidelity.py [--thesis [--scenario TOML]] [--bags DIR]
[--skip-reach]`.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from reach import ReachSettings, grasp_yaws, load_region, reachable_region
from scipy.spatial import cKDTree

from itcm.build_settings import BuildSettings
from itcm.builder import build_map
from itcm.grid import rpy_from_matrix
from itcm.recording import load_recording
from itcm.robot import ARM_JOINTS, TCP_FRAME, TiagoKinematics
from sim.commands.record import record_settings
from sim.recorder import record
from sim.scene import SceneSettings

SCENARIO = "scenarios/workspace_sweep.toml"
LEVEL_DEG = 5.0  # the "within 5° of level"
TARGETS = {"level share": 0.90, "roll/pitch offset": 0.03, "height std": 0.01, "coverage": 0.90}


def tilt(T: np.ndarray) -> np.ndarray:
    """Angle (N,) [rad] between the TCP's z axis and the base's, of poses (N, 4, 4)."""
    return np.arccos(np.clip(T[:, 2, 2], -1.0, 1.0))


def fidelity(rec, kin: TiagoKinematics, height: float) -> dict[str, float]:
    """The four figures of one recording."""
    T = kin.fk(TCP_FRAME, rec.arm(), rec.lift())
    m = build_map(rec.arm(), rec.lift(), kin)
    rpy = rpy_from_matrix(m.T_tcp_base[:, :3, :3])
    centre = m.cells[:, 3:5] * m.grid.rot_step
    offset = np.abs((rpy[:, :2] - centre + math.pi) % (2 * math.pi) - math.pi)
    level = (m.cells[:, 3] == 0) & (m.cells[:, 4] == 0)
    return {
        "samples": len(rec),
        "level share": float(np.mean(tilt(T) <= math.radians(LEVEL_DEG))),
        "roll offset": float(offset[:, 0].mean()),
        "pitch offset": float(offset[:, 1].mean()),
        "height mean": float(T[:, 2, 3].mean() - height),
        "height std": float(T[:, 2, 3].std()),
        "cells": len(m),
        "level cells": int(level.sum()),
    }


def coverage(
    T: np.ndarray, region: dict[float, np.ndarray], height: float, half: float, half_yaw: float
) -> dict[float, float]:
    """Share of each yaw's reachable points (M, 2) with a level sample near them."""
    ok = (tilt(T) <= math.radians(LEVEL_DEG)) & (np.abs(T[:, 2, 3] - height) <= 0.025)
    p = T[ok, :2, 3]
    yaw = np.arctan2(T[ok, 1, 0], T[ok, 0, 0])
    out = {}
    for psi, points in region.items():
        near = np.abs((yaw - psi + math.pi) % (2 * math.pi) - math.pi) <= half_yaw
        if len(points) == 0:
            out[psi] = float("nan")
            continue
        tree = cKDTree(p[near]) if near.any() else None
        if tree is None:
            out[psi] = 0.0
            continue
        d, _ = tree.query(points, p=np.inf, distance_upper_bound=half + 1e-9)
        out[psi] = float(np.mean(np.isfinite(d)))
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--thesis", action="store_true", help="the 53 min 17 s sweep")
    parser.add_argument("--scenario", default=SCENARIO, help="with --thesis: this scenario")
    parser.add_argument("--minutes", type=float, default=4.0, help="else this many minutes")
    parser.add_argument("--shards", type=int, default=2)
    parser.add_argument("--bags", type=Path, help="read this recording instead of recording")
    parser.add_argument("--out", type=Path, help="keep the recording here (a new folder)")
    parser.add_argument("--skip-reach", action="store_true")
    parser.add_argument("--region", help="the reachable region saved by reach.py --save")
    args = parser.parse_args()
    settings = (
        record_settings(args.scenario)
        if args.thesis
        else record_settings(None, minutes=args.minutes, shards=args.shards, master_log=False)
    )
    height = settings.master.filter_height
    kin = TiagoKinematics()
    with tempfile.TemporaryDirectory() as tmp:
        bags = args.bags
        if bags is None:
            bags = args.out or Path(tmp) / "sweep"
            start = time.perf_counter()
            record(SceneSettings(), settings, bags, show_progress=False)
            wall = time.perf_counter() - start
            print(f"recorded {settings.minutes:.2f} min in {settings.shards} shards: {wall:.0f} s")
        rec = load_recording([bags])
    q = rec.arm()
    beyond = np.maximum(q - kin.arm_upper, kin.arm_lower - q).max(axis=0)  # (7,) [rad]
    tolerance = BuildSettings().limit_tolerance
    outside = np.any((q < kin.arm_lower - 1e-3) | (q > kin.arm_upper + 1e-3), axis=1)
    if outside.any():  # the figures are of the others
        print(f"{outside.sum()} samples past a joint limit (> 1 mrad) left out")
        counts = tuple(int((~outside[rows]).sum()) for _, rows in rec.parts())
        rec = dataclasses.replace(
            rec,
            positions=rec.positions[~outside],
            stamps=rec.stamps[~outside],
            counts=counts if rec.counts else (),
        )
    worst = int(np.argmax(beyond))
    print(
        f"deepest past a limit: {max(beyond[worst], 0.0):.4f} rad ({ARM_JOINTS[worst]}; "
        f"`itcm build` refuses > {tolerance:g})"
    )
    f = fidelity(rec, kin, height)
    print(f"{f['samples']} samples, {f['cells']} cells")
    print(f"  within {LEVEL_DEG:g}° of level:      {f['level share']:.1%}   (target ≥ 90 %)")
    print(f"  mean |roll| offset from centre:  {f['roll offset']:.4f} rad (target ≤ 0.03)")
    print(f"  mean |pitch| offset from centre: {f['pitch offset']:.4f} rad (target ≤ 0.03)")
    print(
        f"  TCP height: mean {f['height mean'] * 1e3:+.1f} mm, std {f['height std'] * 1e3:.1f} mm"
    )
    print(f"  level cells:                     {f['level cells']}")
    T = kin.fk(TCP_FRAME, rec.arm(), rec.lift())
    x, y = T[:, 0, 3], T[:, 1, 3]
    for name, v in (("x", x), ("y", y)):
        lo, hi = np.percentile(v, [5, 95])
        print(f"  swept {name}: {v.min():+.3f}…{v.max():+.3f} m (5–95 %: {lo:+.3f}…{hi:+.3f})")
    minutes = (rec.stamps - rec.stamps[0]) / 60e9
    print("coverage curve: minutes, level cells")
    for n in [n for n in (1, 2, 3, 5, 10, 20, 30, 40, 50) if n < minutes[-1]] + [minutes[-1]]:
        keep = minutes <= n
        m = build_map(rec.arm()[keep], rec.lift()[keep], kin)
        level = int(np.sum((m.cells[:, 3] == 0) & (m.cells[:, 4] == 0)))
        print(f"  {n:5.1f}  {level:6d}")
    missed = [
        beyond.max() > tolerance,
        f["level share"] < TARGETS["level share"],
        max(f["roll offset"], f["pitch offset"]) > TARGETS["roll/pitch offset"],
        f["height std"] > TARGETS["height std"],
    ]
    if not args.skip_reach:
        lift = float(np.median(rec.lift()))
        start = time.perf_counter()
        if args.region:
            region_lift, region = load_region(args.region)
            if abs(region_lift - lift) > 1e-3:
                raise SystemExit(f"{args.region} is for lift {region_lift} m, not {lift:.3f} m")
        else:
            region = reachable_region(
                lift, grasp_yaws(settings.master.yaw_limits), starts=(SceneSettings().arm_home,)
            )
        step = ReachSettings().step
        print(f"reachable level region at lift {lift:.3f} m: {time.perf_counter() - start:.0f} s")
        wide = coverage(T, region, height, 0.025, math.pi / 16)
        strict = coverage(T, region, height, step / 2, math.pi / 16)
        print("  yaw [deg]  reachable [m²]  covered (±2.5 cm)  covered (±1.25 cm)")
        for psi, points in region.items():
            area = len(points) * step**2
            print(
                f"  {math.degrees(psi):9.1f}  {area:14.3f}  {wide[psi]:17.1%}  {strict[psi]:18.1%}"
            )
        total = sum(len(p) for p in region.values())
        share = sum(wide[k] * len(p) for k, p in region.items() if len(p)) / total
        print(f"  all yaws: {share:.1%} of {total} reachable points")
        if args.thesis:
            missed.append(share < TARGETS["coverage"])
    return 1 if any(missed) else 0


if __name__ == "__main__":
    sys.exit(main())
