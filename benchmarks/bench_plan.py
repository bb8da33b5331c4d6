"""TS-ITCM merge time: the paper's task, and its growth with task poses and map size.

Run: .venv/bin/python benchmarks/bench_plan.py

The map is made by construction (no recording needed): base poses around a level TCP
from which a TIAGo-like arm reaches it — the TCP 0.30–0.90 m from the base, at a bearing
within ±150° of the base's forward axis, the approach within ±112.5° of that bearing —
on the 5 cm / π/8 grid, plus a quarter as many slightly tilted cells (roll or pitch
one bin), as the slave's wobble leaves in a recorded map. `layers` stacks copies at
further heights (as an ICM over a lift range would have), all within the lift margin.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable

import numpy as np

from itcm.grid import Grid
from itcm.map import ItcmMap, MapMeta
from itcm.merge import merge_task
from itcm.task import Task, make_task, task_from_targets
from itcm.task_settings import TaskSettings

GRID = Grid(step=0.05, rot_step=math.pi / 8, z_origin=-0.41)
LIFT = 0.15


def synthetic_map(layers: int = 1, seed: int = 0) -> ItcmMap:
    """A map of base poses in the TCP frame by construction (see the module docstring)."""
    rng = np.random.default_rng(seed)
    n = round(1.0 / GRID.step)
    ix, iy, iyaw = (a.ravel() for a in np.meshgrid(range(-n, n + 1), range(-n, n + 1), range(16)))
    x, y, yaw = ix * GRID.step, iy * GRID.step, iyaw * GRID.rot_step
    c, s = np.cos(yaw), np.sin(yaw)
    px, py = -(c * x + s * y), -(-s * x + c * y)  # TCP in the base frame
    r, bearing = np.hypot(px, py), np.arctan2(py, px)
    approach = np.abs(np.remainder(-yaw - bearing + math.pi, 2 * math.pi) - math.pi)
    ok = (r >= 0.30) & (r <= 0.90) & (np.abs(bearing) <= math.radians(150))
    ok &= approach <= math.radians(112.5) + 1e-9
    score = np.exp(-(((r - 0.6) / 0.25) ** 2)) * np.cos(bearing / 2) ** 2 * np.cos(approach / 3)
    level = np.column_stack([ix, iy, np.zeros_like(ix), 0 * ix, 0 * ix, iyaw])[ok]
    score = score[ok]
    tilt_rows = rng.random(len(level)) < 0.25
    tilted = level[tilt_rows].copy()
    axis = rng.integers(3, 5, len(tilted))
    tilted[np.arange(len(tilted)), axis] = rng.choice([-1, 1], len(tilted))
    tilted[:, 3] %= 16
    one = np.vstack([level, tilted])
    one_score = np.concatenate([score, 0.8 * score[tilt_rows]])
    cells, scores = [], []
    for k, iz in enumerate(np.arange(layers) - layers // 2):
        layer = one.copy()
        layer[:, 2] = iz
        cells.append(layer)
        scores.append(one_score * (1 - 0.05 * abs(iz)) + 1e-3 * k)
    cells, scores = np.vstack(cells), np.clip(np.concatenate(scores), 0, 1)
    meta = MapMeta(reference_height=0.41, lift=LIFT, kind="synthetic")
    return ItcmMap(GRID, cells, scores, scores, scores, GRID.centres(cells), meta)


def median_ms(f: Callable[[], object], runs: int) -> float:
    f()
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def scaling_task(n_poses: int) -> Task:
    """A task of n_poses poses: positions within 10 cm, orientations differing per position."""
    pre = 1 if n_poses > 1 else 0
    per = n_poses // (2 if pre else 1)
    n_orient = min(4, per)
    n_pos = per // n_orient
    xy = [(0.05 * (i % 3), -0.05 * (i // 3)) for i in range(n_pos)]
    targets = np.column_stack([np.array(xy, float).reshape(-1, 2), np.full(n_pos, 0.41)])
    yaws = [(i + 4 * np.arange(n_orient)) * GRID.rot_step for i in range(n_pos)]
    task = task_from_targets(targets, yaws, GRID, 0.41, pre_grasp_steps=pre)
    assert task.n_poses == n_poses
    return task


def main() -> None:
    itcm = synthetic_map()
    level = int(np.sum((itcm.cells[:, 3] == 0) & (itcm.cells[:, 4] == 0)))
    paper = make_task(TaskSettings(), itcm.grid)
    tm = merge_task(itcm, paper)
    t_paper = median_ms(lambda: merge_task(itcm, paper), 100)
    print(f"synthetic ITCM: {len(itcm)} cells ({level} level)")
    print(
        f"paper's task ({paper.n_poses} TCP poses): TS-ITCM {len(tm)} cells, "
        f"merge median {t_paper:.2f} ms over 100 runs (target < 10 ms)"
    )
    b = tm.best
    print(
        f"  best base pose (task frame): x {b.x:+.2f} m, y {b.y:+.2f} m, "
        f"yaw {math.degrees(b.yaw):+.1f} deg, lift {b.lift:.2f} m, score {b.score:.3f}"
    )

    print("\ngrowth with the number of task poses (same map; median of 20 runs)")
    print(f"{'poses':>6} {'ms':>8} {'ms/pose':>8} {'time ratio':>11} {'pose ratio':>11}")
    base = None
    for n in (1, 2, 4, 8, 16, 32, 64):
        task = scaling_task(n)
        t = median_ms(lambda task=task: merge_task(itcm, task), 20)
        base = base or t
        print(f"{n:>6} {t:>8.2f} {t / n:>8.3f} {t / base:>11.2f} {n:>11}")

    print("\ngrowth with the map size (the paper's task; median of 20 runs)")
    print(f"{'cells':>8} {'ms':>8} {'us/cell':>8} {'time ratio':>11} {'size ratio':>11}")
    base_t = base_n = None
    for layers in (1, 2, 4, 8):
        m = synthetic_map(layers)
        t = median_ms(lambda m=m: merge_task(m, paper), 20)
        base_t, base_n = base_t or t, base_n or len(m)
        print(
            f"{len(m):>8} {t:>8.2f} {1e3 * t / len(m):>8.3f} {t / base_t:>11.2f} "
            f"{len(m) / base_n:>11.2f}"
        )


if __name__ == "__main__":
    main()
