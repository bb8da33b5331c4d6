"""Zacharias' reachability index and the base positions it proposes (SPEC §4).

The reachability map of Zacharias et al. (2007) gives, per TCP position around the
robot, the share of orientations the arm reaches there. Here it is filled from
the joint-space draws of the ICM (`KinematicSampler`: joint limits, self-collision,
the reference height band): per position cell of the TCP in `base_footprint`,
the number of distinct rotation cells reached over the number the grid has.

It knows positions only, so for a task it proposes base poses by position: a base
pose (x, y, yaw) in the task frame scores the smallest index over the task's TCP
positions, seen from it; the result is a `TaskMap` on the same cells as the
TS-ITCM (level base cells at the map's lift), so `itcm compare` shows it beside
the others.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from itcm.candidates import floor_cells, scored_task_map
from itcm.errors import NoFeasibleBase
from itcm.grid import Grid
from itcm.kinematic_map import KinematicMapSettings, KinematicSampler
from itcm.robot import TCP_FRAME, RobotSettings
from itcm.task import Task
from itcm.task_settings import TaskSettings
from itcm.taskmap import TaskMap


@dataclass(frozen=True)
class ReachabilityIndex:
    """Per TCP position cell in `base_footprint`, the share of orientations reached.

    Attributes:
        grid: the grid (its z origin at the reference height: layer 0).
        cells: (P, 2) int64 (ix, iy) of the TCP positions in layer 0.
        index: (P,) share in (0, 1] of the grid's distinct rotation cells reached.
        lift: the lift [m] of the draws.
    """

    grid: Grid
    cells: np.ndarray
    index: np.ndarray
    lift: float

    def at(self, xy: np.ndarray) -> np.ndarray:
        """Index (N,) at TCP positions (N, 2) [m] in `base_footprint`; 0 off the map."""
        ij = np.rint(np.asarray(xy, float) / self.grid.step).astype(np.int64)
        table = dict(zip(map(tuple, self.cells.tolist()), self.index.tolist(), strict=True))
        return np.array([table.get(tuple(c), 0.0) for c in ij.tolist()])


def rotation_cells(grid: Grid) -> int:
    """How many distinct rotation cells the grid has (gimbal-lock cells counted once)."""
    b = grid.rot_bins
    r, p, y = np.meshgrid(np.arange(b), np.arange(-(b // 4), b // 4 + 1), np.arange(b))
    cells = np.zeros((r.size, 6), np.int64)
    cells[:, 3], cells[:, 4], cells[:, 5] = r.ravel(), p.ravel(), y.ravel()
    return int(np.unique(Grid.keys(grid.canonical(cells))).size)


def reachability_index(
    settings: KinematicMapSettings, robot: RobotSettings | None = None
) -> ReachabilityIndex:
    """The index from `settings.samples` joint-space draws (the ICM's "samples" path)."""
    sampler = KinematicSampler(settings, robot or RobotSettings())
    grid = Grid(
        settings.build.grid.step, settings.build.grid.rot_step, settings.build.reference_height
    )
    keys = []
    for b in range(settings.n_batches):
        q = sampler.draw(b)
        T = sampler.kinematics.fk(TCP_FRAME, q, settings.lift).reshape(-1, 4, 4)
        T = T[sampler.usable(q, T)]
        keys.append(np.unique(Grid.keys(grid.cells(T))))
    cells = Grid.unkeys(np.unique(np.concatenate(keys)))
    position, counts = np.unique(cells[:, :2], axis=0, return_counts=True)
    return ReachabilityIndex(grid, position, counts / rotation_cells(grid), settings.lift)


def propose(
    index: ReachabilityIndex,
    task: Task,
    settings: TaskSettings,
    radius: float = 1.2,
) -> TaskMap:
    """Base poses for `task` by the index: every level base cell within `radius` [m]
    of the task's first TCP position, every yaw bin, off the keep-out areas.

    Each base cell sees the task's TCP positions in its own frame; its score is the
    smallest index among them (every position must be reachable); cells scoring 0
    are left out. The lift is the index's.

    Raises:
        NoFeasibleBase: no base cell reaches every position.
    """
    grid = task.grid
    p_task = np.array([p.target for p in task.positions])  # (P, 3) TCP positions
    xy = floor_cells(task, settings, radius)
    ix, iy, iyaw = (
        np.repeat(xy[:, 0], grid.rot_bins),
        np.repeat(xy[:, 1], grid.rot_bins),
        np.tile(np.arange(grid.rot_bins), len(xy)),
    )
    x, y, yaw = ix * grid.step, iy * grid.step, iyaw * grid.rot_step
    c, s = np.cos(yaw), np.sin(yaw)
    dx = p_task[None, :, 0] - x[:, None]
    dy = p_task[None, :, 1] - y[:, None]
    local = np.stack([c[:, None] * dx + s[:, None] * dy, -s[:, None] * dx + c[:, None] * dy], -1)
    score = index.at(local.reshape(-1, 2)).reshape(local.shape[:2]).min(axis=1)
    ok = score > 0
    if not ok.any():
        raise NoFeasibleBase(
            f"reachability index: no base cell within {radius} m reaches all "
            f"{len(p_task)} TCP positions of the {task.kind} task"
        )
    cells = np.stack([ix[ok], iy[ok], iyaw[ok]], axis=1)
    return scored_task_map(cells, score[ok], grid, index.lift, settings, len(index.cells))
