"""`itcm build` of the thesis' sweep, end to end: wall time and peak memory.

The recording is `itcm record scenarios/workspace_sweep.toml` (53 min 17 s, 8 shards,
159,849 `/joint_states` messages beside the 1 kHz master stream). It is recorded
once into `--bags` (default /tmp/sweep53, about 1–2 min on 8 cores) and reused.

1. End to end: `python -m itcm.cli build BAGS --out MAP` as a fresh process, `--repeat`
   times; the median wall time and the peak resident memory of each run.
2. The stages of one build in this process: reading the recording
   (`load_recording`), building the map (`build_map`), writing it (`save_map`), and
   the start-up of the command: `itcm build --help` as a fresh process (the
   interpreter and the imports of the build command).

Target: median end to end ≤ 2 s (issue 8; it was 10.0 s with 6.7 s of reading, and
18.7 s on a loaded machine with 10 s of imports).
The script exits 1 when the target is missed. The machine's load average is printed
beside the figures: on a shared machine they are that much slower.

Run: `.venv/bin/python benchmarks/bench_build_sweep.py [--bags PATH] [--repeat 5]`.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from itcm.build_settings import BuildSettings
from itcm.builder import build_map
from itcm.mapfile import save_map
from itcm.recording import expand_paths, load_recording
from itcm.robot import TiagoKinematics

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "workspace_sweep.toml"
TARGET_S = 2.0  # issue 8's target for the end-to-end build


def _env() -> dict[str, str]:
    path = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p)
    return {**os.environ, "PYTHONPATH": path}


def _run(argv: list[str]) -> tuple[float, float, float]:
    """Wall time [s], CPU time [s] and peak resident memory [MiB] of one child process."""
    start = time.perf_counter()
    child = subprocess.Popen(
        argv, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
    )
    _, status, usage = os.wait4(child.pid, 0)
    seconds = time.perf_counter() - start
    child.returncode = os.waitstatus_to_exitcode(status)
    err = child.stderr.read() if child.stderr else ""
    if child.returncode != 0:
        sys.exit(f"{' '.join(argv)} failed ({child.returncode}):\n{err}")
    return seconds, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024  # KiB on Linux


def ensure_sweep(bags: Path) -> None:
    """Record the thesis' sweep into `bags` unless a recording is there."""
    if bags.exists():
        return
    print(f"recording the thesis' sweep into {bags} (once) ...", flush=True)
    seconds, _, _ = _run(
        [sys.executable, "-m", "itcm.cli", "record", str(SCENARIO), "--out", str(bags)]
    )
    print(f"  recorded in {seconds:.0f} s")


def rosbags_read(bags: Path) -> float:
    """Seconds to read `/joint_states` the way `itcm build` did before: rosbags'
    reader and its per-message deserialiser (the reference for the read stage)."""
    start = time.perf_counter()
    typestore = get_typestore(Stores.ROS2_HUMBLE)
    for bag in expand_paths([bags]):
        with AnyReader([bag], default_typestore=typestore) as reader:
            conns = [c for c in reader.connections if c.topic == "/joint_states"]
            for conn, _, raw in reader.messages(connections=conns):
                reader.deserialize(raw, conn.msgtype)
    return time.perf_counter() - start


def stages(bags: Path, out: Path) -> dict[str, float]:
    """Seconds of each stage of one build in this process."""
    kinematics, settings = TiagoKinematics(), BuildSettings()
    start = time.perf_counter()
    recording = load_recording([bags])
    read = time.perf_counter()
    itcm_map = build_map(recording.arm(), recording.lift(), kinematics, settings, recording.sources)
    built = time.perf_counter()
    save_map(itcm_map, out)
    written = time.perf_counter()
    return {
        "samples": len(recording),
        "read": read - start,
        "build": built - read,
        "write": written - built,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bags", type=Path, default=Path("/tmp/sweep53"))
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    ensure_sweep(args.bags)
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "map.npz"
        startup = _run([sys.executable, "-m", "itcm.cli", "build", "--help"])[0]
        part = stages(args.bags, out)
        reference = rosbags_read(args.bags)
        runs = []
        for i in range(args.repeat):
            argv = [sys.executable, "-m", "itcm.cli", "build", str(args.bags)]
            runs.append(_run([*argv, "--out", str(Path(tmp) / f"e2e{i}.npz")]))
    wall = statistics.median(s for s, _, _ in runs)
    cpu = statistics.median(c for _, c, _ in runs)
    peak = max(m for _, _, m in runs)
    load = os.getloadavg()[0]
    print(f"itcm build of {args.bags}: {part['samples']:,} samples")
    print(
        f"  end to end: median {wall:.2f} s of {args.repeat} runs "
        f"({', '.join(f'{s:.2f}' for s, _, _ in runs)} s), CPU {cpu:.2f} s, "
        f"peak memory {peak:.0f} MiB"
    )
    print(
        f"  stages: start-up (`itcm build --help`) {startup:.2f} s, read {part['read']:.2f} s, "
        f"build {part['build']:.2f} s, write {part['write']:.2f} s"
    )
    print(f"  reference: reading with rosbags' deserialiser {reference:.2f} s")
    print(
        f"  load average (1 min) {load_before:.1f} before, {load:.1f} after, "
        f"on {os.cpu_count()} cores"
    )
    if wall > TARGET_S:
        print(f"MISSED: end to end {wall:.2f} s > target {TARGET_S} s")
        return 1
    print(f"met: end to end {wall:.2f} s ≤ target {TARGET_S} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
