"""Local process pool vs Ray on the same cores: overhead, identity, expected scaling.

1. A sharded recording (one shard per core) and a kinematic map (method
   "samples"), each run on the local process pool and as Ray tasks on a local Ray
   instance of the same cores: wall times, their ratio (Ray / local), and whether the
   results are identical (bag messages, map arrays). A difference is a failure.
2. From the per-task times measured on Ray, the wall time to expect on N nodes of
   the same cores for the thesis' sweep (53 min 17 s, one shard per core of the
   cluster) and the default kinematic map (2 000 000 samples in batches of 50 000):
   waves of tasks × per-task time + the driver's overhead measured here. It assumes
   equal nodes and a shared filesystem as fast as the local disk.

Run: `.venv/bin/python benchmarks/bench_cluster.py [--minutes 2] [--samples 200000]`.
Exit status 1 only when a result differs between the two backends.
"""

from __future__ import annotations

import argparse
import math
import os
import sqlite3
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from itcm.kinematic_map import KinematicMapSettings, build_kinematic_map
from sim.recorder import RecordSettings, record, shard_paths
from sim.scene import SceneSettings

SCENE = SceneSettings()
THESIS_MINUTES = 53.283  # the thesis' sweep, 53 min 17 s
DEFAULT_MAP = KinematicMapSettings(method="samples")  # 2 000 000 samples, batches of 50 000
NODES = (1, 2, 4, 8, 16)


def messages(bag: Path) -> list[tuple]:
    """(topic id, timestamp, bytes) of every message of a bag, in write order."""
    (db,) = bag.glob("*.db3")
    con = sqlite3.connect(db)
    try:
        return con.execute("SELECT topic_id, timestamp, data FROM messages ORDER BY id").fetchall()
    finally:
        con.close()


def timed(fn, *args, **kwargs):
    start = time.perf_counter()
    result = fn(*args, **kwargs)
    return result, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=2.0, help="recording [min]")
    parser.add_argument("--samples", type=int, default=200_000, help="kinematic map draws")
    args = parser.parse_args()
    try:
        import ray
    except ImportError:
        print("Ray is not installed (pip install '.[cluster]'): nothing to compare")
        return
    cores = os.cpu_count() or 1
    start = time.perf_counter()
    ray.init(num_cpus=cores, log_to_driver=False, include_dashboard=False)
    print(f"Ray started on {cores} CPUs in {time.perf_counter() - start:.1f} s (once per run)")
    failed = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        rec = RecordSettings(minutes=args.minutes, shards=cores, workers=cores, master_log=False)
        _, t_local = timed(record, SCENE, rec, tmp / "local", show_progress=False)
        remote, t_ray = timed(record, SCENE, rec, tmp / "ray", show_progress=False, cluster="ray")
        same = all(
            messages(a) == messages(b)
            for a, b in zip(
                shard_paths(tmp / "local", cores), shard_paths(tmp / "ray", cores), strict=True
            )
        )
        print(f"\nrecording, {args.minutes:g} min in {cores} shards:")
        print(f"  local pool {t_local:6.1f} s   Ray {t_ray:6.1f} s   ratio {t_ray / t_local:.2f}")
        print(f"  bags identical: {same}")
        if not same:
            failed.append("recording")
        shard_wall = max(r.wall_seconds for r in remote)
        shard_sim = remote[0].sim_seconds
        rec_overhead = max(t_ray - shard_wall, 0.0)

        kmap = KinematicMapSettings(method="samples", samples=args.samples)
        a, k_local = timed(build_kinematic_map, "ihcm", kmap, workers=cores)
        b, k_ray = timed(build_kinematic_map, "ihcm", kmap, cluster="ray")
        same_map = all(
            np.array_equal(getattr(a, n), getattr(b, n))
            for n in ("cells", "score", "manip", "visib", "T_tcp_base")
        )
        print(f"\nkinematic map, {args.samples} samples in {kmap.n_batches} batches:")
        print(f"  local pool {k_local:6.1f} s   Ray {k_ray:6.1f} s   ratio {k_ray / k_local:.2f}")
        print(f"  maps identical: {same_map}")
        if not same_map:
            failed.append("kinematic map")
        waves_here = math.ceil(kmap.n_batches / cores)
        batch_s = k_ray / waves_here  # per batch, overhead included (an upper bound)

    thesis_s = 60 * THESIS_MINUTES
    per_sim_s = shard_wall / shard_sim  # wall per simulated second of one shard
    print(
        f"\nper task on Ray: a shard {per_sim_s * 1000:.1f} ms per simulated s "
        f"({shard_sim:.0f} sim s in {shard_wall:.1f} s), a batch of {kmap.batch} "
        f"samples ≤ {batch_s:.1f} s; driver overhead of a recording {rec_overhead:.1f} s"
    )
    print(f"\nexpected wall time on N nodes of {cores} CPUs (one task per CPU):")
    print("   N  CPUs   thesis sweep (one shard per CPU)   default kinematic map (40 batches)")
    for n in NODES:
        cpus = n * cores
        sweep = thesis_s / cpus * per_sim_s + rec_overhead
        kin = math.ceil(DEFAULT_MAP.n_batches / cpus) * batch_s
        print(f"  {n:2d}  {cpus:4d}   {sweep / 60:8.1f} min{'':20s}{kin:8.1f} s")
    if failed:
        print(
            f"results differ between the local pool and Ray: {', '.join(failed)}", file=sys.stderr
        )
        sys.exit(1)


if __name__ == "__main__":
    main()
