"""The default experiment (6 participants × 3 conditions × (7 practice + 7 recorded)
trials, failures retried) on 2 cores: wall time (target ≤ 10 min), simulated time,
real-time factor, and its Table 2 as measured; and the CPU seconds (this process and
its workers) per simulated second, the figure that does not depend on the machine's
other load (on 2 idle cores the wall time is about their sum over 2).

Without `--map` a map is made first as the tests make one: a 6-minute recording
(`itcm record --minutes 6 --shards 2`) and `itcm build` (its time is not counted).
Smaller runs for a quick look: `--participants 4 --practice 1 --reps 1`.

Run: `.venv/bin/python benchmarks/bench_experiment.py [--map MAP] [--out DIR] [--workers 2]`.
Exits non-zero when the wall time exceeds the target.
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
import tempfile
import time
from pathlib import Path

from itcm.cli import main

TARGET_S = 600.0  # issue 10's Bench: ≤ 10 min on 2 cores


def make_map(folder: Path) -> Path:
    """A map as the tests make one: a 6-minute recording and `itcm build` of it."""
    rec, built = folder / "rec", folder / "map.itcm.npz"
    assert main(["record", "--minutes", "6", "--shards", "2", "--out", str(rec)]) == 0
    assert main(["build", str(rec), "--out", str(built)]) == 0
    return built


def timed_experiment(
    map_path: str, out: Path, args: argparse.Namespace, *extra: str
) -> tuple[int, float]:
    """`itcm experiment` on `map_path` into `out` at the size of `args` (workers,
    participants, practice, reps) with `extra` flags: its exit code and wall time [s]."""
    wall = time.perf_counter()
    size = ["--workers", args.workers, "--participants", args.participants]
    size += ["--practice", args.practice, "--reps", args.reps]
    code = main(["experiment", "--map", map_path, "--out", str(out), *extra, *size])
    return code, time.perf_counter() - wall


def cpu_seconds() -> float:
    """User and system CPU time [s] of this process and of its finished children (the
    worker processes of the runs so far)."""
    usage = [resource.getrusage(r) for r in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)]
    return sum(u.ru_utime + u.ru_stime for u in usage)


def size_parser(doc: str, out: str, practice: int, reps: int) -> argparse.ArgumentParser:
    """The flags of an experiment benchmark: the map, the `out` folder, workers and the
    protocol's size (6 participants, `practice` and `reps` per condition by default)."""
    p = argparse.ArgumentParser(description=doc.splitlines()[0])
    p.add_argument("--map", help="ITCM to plan the conditions on (default: record and build)")
    p.add_argument("--out", help=f"{out} (default: a temporary one)")
    sizes = {"workers": 2, "participants": 6, "practice": practice, "reps": reps}
    for flag, default in sizes.items():
        p.add_argument(f"--{flag}", default=str(default))
    return p


def run() -> int:
    args = size_parser(__doc__, "experiment folder", practice=7, reps=7).parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        map_path = args.map or str(make_map(Path(tmp)))
        out = Path(args.out or Path(tmp) / "experiment")
        cpu = cpu_seconds()  # the map's making not counted
        code, wall = timed_experiment(map_path, out, args, "--no-films")
        if code != 0:
            return code
        table = out / "table.md"
        print(table.read_text() if table.exists() else "no table (see the line above)")
        simulated = sum(
            json.loads(p.read_text())["sim_seconds"] for p in out.glob("trials/*/trial.json")
        )
    print(f"wall {wall:.0f} s (target ≤ {TARGET_S:.0f} s) with {args.workers} workers")
    cpu = cpu_seconds() - cpu
    print(f"CPU {cpu:.0f} s, {cpu / simulated:.4f} CPU s per simulated second")
    return 0 if wall <= TARGET_S else 1


if __name__ == "__main__":
    sys.exit(run())
