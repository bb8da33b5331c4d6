"""The same trial in several processes at once, each under other process settings:
byte-identical records and bags, or where they first part.

Each run is a fresh interpreter doing `run_trial` (a scenario, the Expert pose,
participant 0, repetition 1, one seed) with its own Python hash seed, BLAS / OpenMP
/ llvmpipe thread counts and glibc `MALLOC_PERTURB_` (which fills fresh and freed
heap memory with a byte, so a read of memory never written would change the
trial). `--parallel` runs share the cores, so every run also competes with the
others, as a trial does on a loaded machine. Per head-camera frame each run logs a
hash of the physics state (MuJoCo's integration state) and one of the segmentation
image; a run that differs from the first is reported with the first frame whose
state or image differs, which tells the simulation's divergence (state first) from
a rendering one (image first). Exits non-zero when any run differs.

Run: `.venv/bin/python benchmarks/bench_determinism.py [--runs 6] [--parallel 3]
[--seconds 40] [--scenario scenarios/operator.toml] [--seed 1]`.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SETTINGS = (
    {"PYTHONHASHSEED": "0", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"},
    {"PYTHONHASHSEED": "1", "LP_NUM_THREADS": "1", "MALLOC_PERTURB_": "165"},
    {"PYTHONHASHSEED": "2", "OPENBLAS_NUM_THREADS": "4", "LP_NUM_THREADS": "4"},
    {"PYTHONHASHSEED": "3", "MALLOC_PERTURB_": "1"},
    {"PYTHONHASHSEED": "4", "OMP_NUM_THREADS": "2", "LP_NUM_THREADS": "2"},
    {"PYTHONHASHSEED": "5", "MALLOC_PERTURB_": "255"},
)
"""Process settings, run k taking `SETTINGS[k % len(SETTINGS)]`."""


def child(scenario_path: Path, seconds: float, seed: int, out: Path) -> None:
    """One run: the trial with a bag into `out`, its record as trial.json and the
    per-frame trace (simulated time [s], state hash, segmentation hash) as trace.json."""
    import numpy as np

    from sim.commands.trial import resolve_base, trial_scenario
    from sim.operator import trial as trial_module

    trace: list[tuple[float, str, str]] = []
    camera = trial_module.SegmentationLoop.camera

    def traced(loop: trial_module.SegmentationLoop) -> trial_module.CameraFrame:
        frame = camera(loop)
        state = loop.physics.get_state().tobytes()
        image = np.ascontiguousarray(frame.segmentation).tobytes()
        trace.append((loop.time, _digest(state), _digest(image)))
        return frame

    trial_module.SegmentationLoop.camera = traced  # type: ignore[method-assign]
    scenario = trial_scenario(str(scenario_path))
    limit = dataclasses.replace(scenario.trial, max_seconds=seconds)
    scenario = dataclasses.replace(scenario, trial=limit)
    pose = resolve_base("expert", str(scenario_path), scenario, None)
    record = trial_module.run_trial(scenario, pose, 0, 1, seed, out / "bag")
    (out / "trial.json").write_text(json.dumps(record, indent=1) + "\n")
    (out / "trace.json").write_text(json.dumps(trace))


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:16]


def _bytes_of(out: Path) -> dict[str, str]:
    """Digest of trial.json and of every bag file."""
    files = [out / "trial.json", *sorted((out / "bag").iterdir())]
    return {f.name: _digest(f.read_bytes()) for f in files}


def _run(k: int, args: argparse.Namespace, folder: Path) -> Path:
    out = folder / f"run{k}"
    out.mkdir()
    env = {**os.environ, **SETTINGS[k % len(SETTINGS)], "PYTHONPATH": str(ROOT)}
    command = [sys.executable, __file__, "--child", str(out), "--scenario", str(args.scenario)]
    command += ["--seconds", str(args.seconds), "--seed", str(args.seed)]
    subprocess.run(command, cwd=ROOT, env=env, check=True)
    return out


def first_difference(a: list, b: list) -> str:
    """Where trace `b` first parts from `a`: the frame, and state or image first."""
    for (t, state_a, image_a), (_, state_b, image_b) in zip(a, b, strict=False):
        if state_a != state_b:
            return f"physics state first differs at t = {t:.2f} s"
        if image_a != image_b:
            return f"segmentation image first differs at t = {t:.2f} s (state equal)"
    return f"traces equal over {min(len(a), len(b))} frames, lengths {len(a)} and {len(b)}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=6)
    parser.add_argument("--parallel", type=int, default=3, help="runs at once")
    parser.add_argument("--seconds", type=float, default=40.0, help="trial time limit [s]")
    parser.add_argument("--scenario", type=Path, default=ROOT / "scenarios" / "operator.toml")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child is not None:
        child(args.scenario, args.seconds, args.seed, args.child)
        return 0
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    with tempfile.TemporaryDirectory(prefix="bench-determinism-") as tmp:
        with ThreadPoolExecutor(args.parallel) as pool:
            outs = list(pool.map(lambda k: _run(k, args, Path(tmp)), range(args.runs)))
        reference = _bytes_of(outs[0])
        trace0 = json.loads((outs[0] / "trace.json").read_text())
        record = json.loads((outs[0] / "trial.json").read_text())
        print(
            f"run 0 {SETTINGS[0]}: {record['sim_seconds']:.1f} s simulated, "
            f"{record['failure'] or 'success'}, TCP path {record['metrics']['tcp_path_m']:.4f} m"
        )
        differing = 0
        for k, out in enumerate(outs[1:], start=1):
            same = _bytes_of(out) == reference
            differing += not same
            trace = json.loads((out / "trace.json").read_text())
            where = "" if same else "; " + first_difference(trace0, trace)
            verdict = "same bytes" if same else "DIFFERS"
            print(f"run {k} {SETTINGS[k % len(SETTINGS)]}: {verdict}{where}")
    print(f"{args.runs - differing} of {args.runs} runs byte-identical to run 0")
    return 1 if differing else 0


if __name__ == "__main__":
    sys.exit(main())
