"""Base cells around a task, for the baselines that propose base poses themselves.

The reachability index and ARPlace score base positions on the floor rather than
merging maps; both draw their candidates here (grid positions within a radius of
the task's first TCP position, the base footprint off the keep-out areas) and
hand their scored cells back as a `TaskMap`, so they are drawn and compared like a
TS-ITCM.
"""

from __future__ import annotations

import math

import numpy as np

from itcm.cellset import task_keys
from itcm.grid import Grid
from itcm.task import Task
from itcm.task_settings import TaskSettings
from itcm.taskmap import TaskMap


def floor_cells(task: Task, settings: TaskSettings, radius: float) -> np.ndarray:
    """(K, 2) int64 grid positions (ix, iy) of bases within `radius` [m] of the task's
    first TCP position (its snapped grasp pose) whose footprint clears every keep-out
    area by `settings.base_radius`."""
    grid = task.grid
    first = task.positions[0].T_task_tcp[0, :2, 3]
    n = math.ceil(radius / grid.step)
    ix, iy = np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1), indexing="ij")
    ix = ix.ravel() + round(first[0] / grid.step)
    iy = iy.ravel() + round(first[1] / grid.step)
    x, y = ix * grid.step, iy * grid.step
    ok = np.hypot(x - first[0], y - first[1]) <= radius
    for box in settings.keep_out:
        ok &= box.clearance(x, y) >= settings.base_radius
    return np.stack([ix[ok], iy[ok]], axis=1).astype(np.int64)


def scored_task_map(
    cells: np.ndarray,
    score: np.ndarray,
    grid: Grid,
    lift: float,
    settings: TaskSettings,
    map_cells: int,
) -> TaskMap:
    """A `TaskMap` of level base cells (K, 3) (ix, iy, iyaw) at `lift` [m] with
    scores (K,), sorted as a TaskMap keeps its cells."""
    cells = np.column_stack([cells, np.zeros(len(cells), np.int64)])
    order = np.argsort(task_keys(cells), kind="stable")
    return TaskMap(
        step=grid.step,
        rot_step=grid.rot_step,
        lift_origin=lift,
        cells=cells[order],
        score=np.asarray(score)[order],
        T_world_task=settings.world.matrix(),
        map_cells=map_cells,
    )
