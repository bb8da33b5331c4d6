"""Recording with the level-holding chain: real-time factor per core.

Simulated seconds per wall second of a recording through the whole chain (the
edge-feeling operator, the whole-body controller holding the TCP level, the
physics, the bag): one process with `/joint_states` only and with the 1 kHz master
stream too, and one shard per local core. The figure per CPU second (model compile
and process start included) is printed beside the wall-clock one: on a shared
machine it is the figure of one core. The steady state is that of the recording's
further minutes: a recording three times as long less the first (simulated and CPU
seconds), so that the start-up (the models' compile, ≈ 0.25 s, and the unrecorded
approach) drops out. Target: ≥ 50× per CPU second in the steady state with `/joint_states` only.
The coverage of the sweep (level cells per minute, the reachable region) is
`bench_fidelity.py`'s.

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


def real_time_factor(settings: RecordSettings, out: Path) -> tuple[float, float, float, float]:
    """Simulated s per wall s per process, and per CPU s (what a core does when the
    machine is shared: the wall figure then counts other programs' time too); then
    the simulated and the CPU seconds [s]."""
    wall, cpu = time.perf_counter(), _cpu_seconds()
    results = record(SCENE, settings, out, show_progress=False)
    wall, cpu = time.perf_counter() - wall, _cpu_seconds() - cpu
    processes = min(len(results), settings.workers or os.cpu_count() or 1)
    sim = sum(r.sim_seconds for r in results)
    return sim / wall / processes, sim / cpu, sim, cpu


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=1.0, help="simulated minutes per core")
    args = parser.parse_args()
    cores = os.cpu_count() or 1
    base = RecordSettings(minutes=args.minutes, master_log=False)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        quiet = real_time_factor(base, tmp / "quiet")
        longer = real_time_factor(dataclasses.replace(base, minutes=3 * args.minutes), tmp / "long")
        logged = real_time_factor(dataclasses.replace(base, master_log=True), tmp / "logged")
        many = real_time_factor(
            dataclasses.replace(base, minutes=args.minutes * cores, shards=cores), tmp / "many"
        )
    steady = (longer[2] - quiet[2]) / (longer[3] - quiet[3])
    print(f"load average {os.getloadavg()[0]:.1f} on {cores} cores")
    print("real-time factor per core (wall clock; per CPU second):")
    print(f"  1 process, /joint_states only:        {quiet[0]:5.1f}x  {quiet[1]:5.1f}x")
    less = f"{3 * args.minutes:g} min less {args.minutes:g}"
    print(f"    steady state ({less}):{' ' * (29 - len(less))}{steady:5.1f}x  (≥ 50x)")
    print(f"  1 process, + master stream at 1 kHz:  {logged[0]:5.1f}x  {logged[1]:5.1f}x")
    print(f"  {cores} processes, /joint_states only:     {many[0]:5.1f}x  {many[1]:5.1f}x")
    print(f"  53 min 17 s of sweep take {53.283 / (many[0] * cores):.1f} min on {cores} cores")
    return 0 if steady >= TARGET else 1


if __name__ == "__main__":
    sys.exit(main())
