"""Recording with the level-holding chain: real-time factor per core.

Simulated seconds per wall second of a recording through the whole chain (the
edge-feeling operator, the whole-body controller holding the TCP level, the
physics, the bag): one process with `/joint_states` only and with the 1 kHz master
stream too, and one shard per local core. Target: ≥ 50× per core with
`/joint_states` only. The figure per CPU second (model compile and process start
included) is printed beside the wall-clock one: on a shared machine it is the
figure of one core. The coverage of
the sweep (level cells per minute, the reachable region) is `bench_fidelity.py`'s.

Run: `.venv/bin/python benchmarks/bench_record.py [--minutes 1]`; exits non-zero
when the target is missed.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

from sim.recorder import RecordSettings, record
from sim.scene import SceneSettings

SCENE = SceneSettings()
TARGET = 50.0


def _cpu_seconds() -> float:
    """CPU time [s] of this process and its finished children (user + system)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def real_time_factor(settings: RecordSettings, out: Path) -> tuple[float, float]:
    """Simulated s per wall s per process, and per CPU s (what a core does when the
    machine is shared: the wall figure then counts other programs' time too)."""
    wall, cpu = time.perf_counter(), _cpu_seconds()
    results = record(SCENE, settings, out, show_progress=False)
    wall, cpu = time.perf_counter() - wall, _cpu_seconds() - cpu
    processes = min(len(results), settings.workers or os.cpu_count() or 1)
    sim = sum(r.sim_seconds for r in results)
    return sim / wall / processes, sim / cpu


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=1.0, help="simulated minutes per core")
    args = parser.parse_args()
    cores = os.cpu_count() or 1
    base = RecordSettings(minutes=args.minutes, master_log=False)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        quiet = real_time_factor(base, tmp / "quiet")
        logged = real_time_factor(dataclasses.replace(base, master_log=True), tmp / "logged")
        many = real_time_factor(
            dataclasses.replace(base, minutes=args.minutes * cores, shards=cores), tmp / "many"
        )
    print("real-time factor per core (wall clock; per CPU second):")
    print(f"  1 process, /joint_states only:        {quiet[0]:5.1f}x  {quiet[1]:5.1f}x  (≥ 50x)")
    print(f"  1 process, + master stream at 1 kHz:  {logged[0]:5.1f}x  {logged[1]:5.1f}x")
    print(f"  {cores} processes, /joint_states only:     {many[0]:5.1f}x  {many[1]:5.1f}x")
    print(f"  53 min 17 s of sweep take {53.283 / (many[0] * cores):.1f} min on {cores} cores")
    return 0 if quiet[1] >= TARGET else 1


if __name__ == "__main__":
    sys.exit(main())
