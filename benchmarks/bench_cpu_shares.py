"""Where a trial's CPU time goes, and what issue 10's wall-time target asks of it.

Runs a small experiment (`--participants 1 --practice 1 --reps 2`: 10 trials,
`--no-films`) in this process with one worker, and times (CPU of the whole process,
software GL's rasteriser threads included) each call of the parts below. Prints their
CPU seconds per simulated second and their shares, and the CPU seconds per simulated
second that the default experiment (`SIMULATED_S` of its trials on 2 cores, about the
sum of their CPU over 2) may cost to run in `TARGET_S` of wall time, with the cut from
this run's figure that asks. The machine's speed drifts from day to day; the shares
do much less.

Run: `.venv/bin/python benchmarks/bench_cpu_shares.py [--map out/demo/map.itcm.npz]`.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from bench_experiment import TARGET_S

from itcm.cli import main
from sim import physics, sinks
from sim.controller import WholeBodyController
from sim.experiment import trials
from sim.operator.human import HumanOperator

SIMULATED_S = 12_616.0  # the default experiment's simulated time (bench_experiment.py)
CORES = 2

PARTS: dict[str, tuple[object, str]] = {
    "head-camera segmentation frames": (physics.Physics, "render_segmentation"),
    "physics (mj_step)": (physics.Physics, "step"),
    "whole-body controller": (WholeBodyController, "step"),
    "bag (BagSink)": (sinks.BagSink, "period"),
    "simulated operator": (HumanOperator, "act"),
    "scoring (metrics from the bag)": (trials, "score_trial"),
}


def timed(function: Callable, name: str, spent: dict[str, float]) -> Callable:
    """`function`, adding the process's CPU time of each call to `spent[name]` [s]."""

    def wrapper(*args, **kwargs):
        start = time.process_time()
        try:
            return function(*args, **kwargs)
        finally:
            spent[name] += time.process_time() - start

    return wrapper


def run() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--map", default="out/demo/map.itcm.npz", help="ITCM of the conditions")
    args = p.parse_args()
    spent = dict.fromkeys(PARTS, 0.0)
    for name, (owner, attribute) in PARTS.items():
        setattr(owner, attribute, timed(getattr(owner, attribute), name, spent))
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "experiment"
        size = ["--participants", "1", "--practice", "1", "--reps", "2", "--workers", "1"]
        cpu = time.process_time()
        code = main(["experiment", "--map", args.map, "--out", str(out), "--no-films", *size])
        cpu = time.process_time() - cpu
        if code != 0:
            return code
        records = [json.loads(f.read_text()) for f in out.glob("trials/*/trial.json")]
    simulated = sum(r["sim_seconds"] for r in records)
    print(f"{len(records)} trials, {simulated:.0f} s simulated, {cpu:.1f} CPU s")
    print("| part | CPU s per simulated s | share |")
    print("|---|---|---|")
    for name, seconds in [
        *spent.items(),
        ("rest (start-up, the loop's other work, positioning)", cpu - sum(spent.values())),
    ]:
        print(f"| {name} | {seconds / simulated:.4f} | {seconds / cpu:.0%} |")
    per_second = cpu / simulated
    allowed = TARGET_S * CORES / SIMULATED_S
    print(
        f"all: {per_second:.4f} CPU s per simulated s; {TARGET_S:.0f} s wall for "
        f"{SIMULATED_S:.0f} simulated s on {CORES} cores allows {allowed:.4f}: "
        f"a cut of {max(0.0, 1 - allowed / per_second):.0%}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(run())
