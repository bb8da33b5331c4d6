"""The thesis' argument, run: do kinematic maps offer base poses that telemanipulation fails from?

    python benchmarks/check_telemanipulation.py --itcm MAP --kinematic MAP
        [--scenario SCENARIO] [--k K] [--seed S] [--out FILE.json]

Merges both maps for the scenario's task, draws K base cells that the kinematic
map's task map (TS-IHCM) offers and the TS-ITCM does not, and K cells of the
TS-ITCM (seeded), and lets the simulated operator (`itcm trial`'s participant 0)
do the pick-and-place from each. Prints and writes (--out, a new JSON file) per group the
success rate with its 95 % Wilson interval and the task completion times of the
successes with a 95 % t interval of their mean, as measured. Exits 0 whatever the
outcome (a finding, not a target); 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path

import numpy as np
from scipy import stats

from itcm import outputs
from itcm.atomic import atomic_path
from itcm.cellset import task_keys
from itcm.errors import ItcmError
from itcm.mapfile import load_map
from itcm.merge import plan
from itcm.resources import SCENARIOS
from itcm.scenario import load_task_settings
from itcm.taskmap import TaskMap
from sim.commands.trial import trial_scenario
from sim.operator.trial import run_trial


def wilson(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """95 % Wilson score interval of a binomial proportion."""
    if n == 0:
        return (math.nan, math.nan)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (centre - half, centre + half)


def mean_interval(values: list[float]) -> dict[str, float | None]:
    """Mean and 95 % t interval of `values` (None where undefined)."""
    if not values:
        return {"mean": None, "low": None, "high": None}
    m = float(np.mean(values))
    if len(values) < 2:
        return {"mean": m, "low": None, "high": None}
    half = float(stats.t.ppf(0.975, len(values) - 1) * stats.sem(values))
    return {"mean": m, "low": m - half, "high": m + half}


def pick(tm: TaskMap, rows: np.ndarray, k: int, rng: np.random.Generator) -> list[int]:
    """Up to `k` of the cell indices `rows`, drawn without replacement."""
    return sorted(rng.choice(rows, size=min(k, rows.size), replace=False).tolist())


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--itcm", required=True, type=Path)
    p.add_argument("--kinematic", required=True, type=Path, help="an IHCM (or ICM) map")
    p.add_argument("--scenario", type=Path, default=SCENARIOS / "operator.toml")
    p.add_argument("--k", type=int, default=5)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path)
    args = p.parse_args()
    try:
        settings = load_task_settings(args.scenario)
        scenario = trial_scenario(str(args.scenario))
        _, ts_itcm = plan(load_map(args.itcm), settings)
        _, ts_kin = plan(load_map(args.kinematic), settings)
    except ItcmError as err:
        print(f"check_telemanipulation: error: {err}", file=sys.stderr)
        return 2
    if abs(ts_itcm.lift_origin - ts_kin.lift_origin) > ts_itcm.step / 2:  # other lift layers
        print("check_telemanipulation: the two maps have other lifts", file=sys.stderr)
        return 2
    only_kin = np.flatnonzero(~np.isin(task_keys(ts_kin.cells), task_keys(ts_itcm.cells)))
    rng = np.random.default_rng(args.seed)
    groups = {
        "kinematic only": (ts_kin, pick(ts_kin, only_kin, args.k, rng)),
        "ts-itcm": (ts_itcm, pick(ts_itcm, np.arange(len(ts_itcm)), args.k, rng)),
    }
    result: dict[str, object] = {
        "itcm": str(args.itcm),
        "kinematic": str(args.kinematic),
        "ts_itcm_cells": len(ts_itcm),
        "ts_kinematic_cells": len(ts_kin),
        "kinematic_only_cells": int(only_kin.size),
    }
    with tempfile.TemporaryDirectory(prefix="itcm-check-") as scratch:
        for name, (tm, rows) in groups.items():
            trials = []
            for j, i in enumerate(rows):
                base = tm.pose(i).expressed_in(tm.T_world_task)
                bag = Path(scratch) / f"{name.replace(' ', '_')}_{j}"
                record = run_trial(scenario, base, 0, 1, args.seed + j, bag)
                trials.append(
                    {
                        "base_task": tm.pose(i).as_dict(),
                        "success": bool(record["success"]),
                        "failure": record["failure"],
                        "tct_s": record["tct_s"],
                    }
                )
                print(f"{name}: {tm.pose(i)} → {record['success']} {record['failure'] or ''}")
            ok = sum(t["success"] for t in trials)
            low, high = wilson(ok, len(trials))
            tct = [t["tct_s"] for t in trials if t["success"] and t["tct_s"] is not None]
            result[name] = {
                "trials": trials,
                "success_rate": ok / len(trials) if trials else None,
                "success_ci95": [low, high],
                "tct_s": mean_interval(tct),
            }
    print(json.dumps(result, indent=1, default=str))
    if args.out:
        with (
            outputs.claimed([(args.out, outputs.JSON)], overwrite=False),
            atomic_path(args.out, ".json") as tmp,
        ):
            tmp.write_text(json.dumps(result, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
