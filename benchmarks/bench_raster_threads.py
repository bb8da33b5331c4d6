"""Software GL's rasteriser threads in the experiment's workers: one per core or none.

Runs the same small experiment (`--participants 1 --practice 1 --reps 2`, 10 trials,
`--no-films`) with `LP_NUM_THREADS` set to the number of cores (llvmpipe's default,
which `itcm experiment` keeps) and to 0 (no rasteriser threads), alternately
`--rounds` times, each in a fresh process, and prints each run's wall and CPU
seconds (its workers included) and the means. Exits non-zero when the two settings
give different `trials.csv` bytes.

Run: `.venv/bin/python benchmarks/bench_raster_threads.py [--map out/demo/map.itcm.npz]
[--workers 2] [--rounds 3]`.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def one_run(map_path: str, workers: str, threads: str, out: Path) -> tuple[float, float, str]:
    """Wall [s], CPU [s] and the md5 of `trials.csv` of one experiment in a new process."""
    env = {**os.environ, "LP_NUM_THREADS": threads}
    size = ["--participants", "1", "--practice", "1", "--reps", "2", "--workers", workers]
    command = [sys.executable, "-m", "itcm.cli", "experiment", "--map", map_path]
    command += ["--out", str(out), "--no-films", *size]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall = time.perf_counter()
    subprocess.run(command, env=env, check=True, capture_output=True)
    wall = time.perf_counter() - wall
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, hashlib.md5((out / "trials.csv").read_bytes()).hexdigest()


def run() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--map", default="out/demo/map.itcm.npz", help="ITCM of the conditions")
    p.add_argument("--workers", default="2")
    p.add_argument("--rounds", type=int, default=3)
    args = p.parse_args()
    settings = {f"{os.cpu_count()} (one per core)": str(os.cpu_count()), "0 (none)": "0"}
    runs: dict[str, list[tuple[float, float]]] = {name: [] for name in settings}
    digests = set()
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.rounds):
            for name, threads in settings.items():
                out = Path(tmp) / f"{r}-{threads}"
                wall, cpu, digest = one_run(args.map, args.workers, threads, out)
                digests.add(digest)
                runs[name].append((wall, cpu))
                print(f"LP_NUM_THREADS={name}: {wall:.1f} s wall, {cpu:.1f} CPU s")
    print(f"{args.workers} workers, 10 trials, {args.rounds} rounds alternated; means:")
    for name, values in runs.items():
        walls, cpus = zip(*values, strict=True)
        print(
            f"  LP_NUM_THREADS={name}: {sum(walls) / len(walls):.1f} s wall, "
            f"{sum(cpus) / len(cpus):.1f} CPU s"
        )
    print("trials.csv the same bytes" if len(digests) == 1 else f"trials.csv differ: {digests}")
    return 0 if len(digests) == 1 else 1


if __name__ == "__main__":
    sys.exit(run())
