"""The task-specific map (TS-ITCM): the map moved to every TCP pose of a task, merged.

For each task pose `T_task_tcp` (level, on the grid: see `itcm.task`) every map cell's
centre `T_tcp_base` becomes the base pose `T_task_base = T_task_tcp · T_tcp_base`, which
is re-discretised onto task-frame cells; when several map cells land on one task cell
the highest score is kept. Only feasible base poses are kept:

- rotation about the vertical only: with a level TCP the base's roll and pitch in the
  task frame are those of the map cell, so the cell's roll and pitch bins must be 0;
- base on the floor within the lift's margin: the map was built with the lift at
  `meta.lift`. A base cell whose centre lies δ above the floor (z = δ in the task frame)
  is realised by putting the base on the floor and raising the lift by δ — the arm and
  the TCP ride on the lift — so the task cell's lift is ``meta.lift + δ`` (δ < 0: lower
  it), kept iff it lies within `lift_limits`.

A task-frame base cell is four integers (ix, iy, iyaw, ilift): position (ix·step,
iy·step) [m], yaw iyaw·rot_step [rad] (iyaw in 0..rot_bins-1) and lift
``lift_origin + ilift·step`` [m], where ``lift_origin = meta.lift + task z_origin + map
z_origin`` (the TCP layers of the task and the base layers of the map add up in z, so
ilift = task TCP layer + map layer; a map whose layer 0 is centred on its base, z_origin
= -reference_height in the TCP frame, merged with a task at that height gives ilift 0 at
lift = meta.lift).

The merge, with ∩ keeping the common cells with the lower score and ∪ all cells with
the higher score:

- (7) per position and orientation: grasp ∩ pre-grasp;
- (8) per position: ∪ over its orientations;
- (9) the task: ∩ over its positions.

Set operations work on sorted int64 keys of the cells (`task_keys`), never on cells one
by one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from itcm.cellset import OFFSET, CellScores, intersect, key_column, max_per_key, task_keys, union
from itcm.errors import GridMismatch, InvalidSetting, NoFeasibleBase
from itcm.map import ItcmMap
from itcm.task import Task, make_task
from itcm.task_settings import KeepOut, TaskSettings
from itcm.taskmap import BasePose, TaskMap
from itcm.transforms import check_floor_pose

__all__ = ["LIFT_LIMITS", "BasePose", "TaskMap", "merge_task", "plan", "transform_map"]

LIFT_LIMITS: tuple[float, float] = (0.0, 0.35)
"""TIAGo's `torso_lift_joint` range [m] (`TiagoKinematics.lift_limits`)."""

_TOL = 1e-9


def _indices(T_task_tcp: np.ndarray, task: Task) -> tuple[int, int, int, int]:
    """(ix, iy, kz, j) of a level grid pose (4, 4) of `task`: cell, TCP layer, yaw bin."""
    g = task.grid
    p = T_task_tcp[:3, 3]
    j = round(math.atan2(T_task_tcp[1, 0], T_task_tcp[0, 0]) / g.rot_step) % g.rot_bins
    return round(p[0] / g.step), round(p[1] / g.step), round((p[2] - g.z_origin) / g.step), j


class _Placer:
    """The level cells of a map, turned once per TCP yaw bin and shifted per task pose.

    Moving the TCP by whole cells (ix, iy) and layers kz moves every base cell by the
    same amount, which adds one constant to every key (`task_keys` is linear), so the
    cells of a yaw bin are turned and sorted once and each pose only adds an offset.
    Likewise a position's map (eqs. 7–8) depends only on its poses relative to its
    grasp position, so positions alike up to a shift share one computation.
    """

    def __init__(self, itcm: ItcmMap, task: Task, lift_limits: tuple[float, float]) -> None:
        g = itcm.grid
        same = math.isclose(g.step, task.grid.step) and math.isclose(g.rot_step, task.grid.rot_step)
        if not same:
            raise GridMismatch(
                f"task grid (step {task.grid.step} m, rot_step {task.grid.rot_step} rad) differs "
                f"from the map's (step {g.step} m, rot_step {g.rot_step} rad)"
            )
        lo, hi = lift_limits
        if not lo <= hi:
            raise InvalidSetting(f"lift limits must be (low, high) [m], got {lift_limits}")
        c = itcm.cells
        level = (c[:, 3] == 0) & (c[:, 4] == 0)
        self.task = task
        self.map_cells = len(itcm)
        self.n_level = int(level.sum())
        self.step, self.rot_step, self.bins = g.step, g.rot_step, g.rot_bins
        self.lift_origin = itcm.meta.lift + (task.grid.z_origin + g.z_origin)
        self.lift_limits = (lo, hi)
        self._ixy = c[level, :2].astype(float)
        self._iz = c[level, 2]
        self._iyaw = c[level, 5]
        self._score = itcm.score[level]
        self._turned: dict[int, tuple[CellScores, np.ndarray, np.ndarray]] = {}
        self._positions: dict[tuple, tuple[CellScores, np.ndarray]] = {}

    def turned(self, j: int) -> tuple[CellScores, np.ndarray, np.ndarray]:
        """Level cells for a TCP at the origin with yaw bin j: cells, their ilift (N,)
        before adding the TCP layer, and the (2, 2) box of their min and max (ix, iy)."""
        if j not in self._turned:
            a = j * self.rot_step
            cs, sn = math.cos(a), math.sin(a)
            ix = np.rint(cs * self._ixy[:, 0] - sn * self._ixy[:, 1]).astype(np.int64)
            iy = np.rint(sn * self._ixy[:, 0] + cs * self._ixy[:, 1]).astype(np.int64)
            yaw = (self._iyaw + j) % self.bins
            keys = task_keys(np.column_stack([ix, iy, yaw, self._iz]))
            cells = CellScores(*max_per_key(keys, self._score))
            ilift = key_column(cells.keys, 3)
            box = np.zeros((2, 2), np.int64)
            if ix.size:
                box = np.array([[ix.min(), iy.min()], [ix.max(), iy.max()]])
            self._turned[j] = (cells, ilift, box)
        return self._turned[j]

    def shifted(self, cells: CellScores, box: np.ndarray, ix: int, iy: int) -> CellScores:
        """`cells` (index box (2, 2)) moved by (ix, iy) cells."""
        if np.any(np.abs(box + np.array([ix, iy])) >= OFFSET):
            raise InvalidSetting(
                f"task pose at ({ix * self.step}, {iy * self.step}) m lies too far from the "
                "task origin"
            )
        shift = int(task_keys([[ix, iy, 0, 0]])[0] - task_keys([[0, 0, 0, 0]])[0])
        return CellScores(cells.keys + shift, cells.score)

    def place(self, ix: int, iy: int, kz: int, j: int) -> CellScores:
        """Feasible task-frame base cells for the TCP at cell (ix, iy), layer kz, yaw bin j."""
        cells, ilift, box = self.turned(j)
        lift = self.lift_origin + (ilift + kz) * self.step
        lo, hi = self.lift_limits
        ok = (lift >= lo - _TOL) & (lift <= hi + _TOL)
        shift = int(task_keys([[0, 0, 0, kz]])[0] - task_keys([[0, 0, 0, 0]])[0])
        if not ok.all():
            cells = CellScores(cells.keys[ok], cells.score[ok])
        return self.shifted(CellScores(cells.keys + shift, cells.score), box, ix, iy)

    def position_map(self, i: int) -> CellScores:
        """Eqs. (7)–(8) for position i: ∪ over orientations of grasp ∩ pre-grasp."""
        pos = self.task.positions[i]
        grasps = [_indices(T, self.task) for T in pos.T_task_tcp]
        ox, oy = grasps[0][:2]
        pres = [None] * len(grasps)
        if pos.T_task_pre is not None:
            pres = [_indices(T, self.task) for T in pos.T_task_pre]
        relative = tuple(
            (g[2], g[3], None if p is None else (p[0] - ox, p[1] - oy, p[2], p[3]))
            for g, p in zip(grasps, pres, strict=True)
        )
        if relative not in self._positions:
            per_orientation = []
            for k, (kz, j, pre) in enumerate(relative):
                m = self._nonempty(self.place(0, 0, kz, j), i, k, pos.T_task_tcp, "grasp")
                if pre is not None:
                    p = self._nonempty(self.place(*pre), i, k, pos.T_task_pre, "pre-grasp")
                    m = intersect(m, p)
                per_orientation.append(m)
            here = union(*per_orientation)
            if len(here) == 0:
                raise NoFeasibleBase(
                    f"{self.task.kind} task, {_where(self.task, i)}: no orientation has a base "
                    "cell that reaches both its grasp and its pre-grasp"
                )
            x = key_column(here.keys[[0, -1]], 0)  # keys sort by x first
            y = key_column(here.keys, 1)
            self._positions[relative] = (here, np.array([[x[0], y.min()], [x[1], y.max()]]))
        here, box = self._positions[relative]
        return self.shifted(here, box, ox, oy)

    def _nonempty(self, m: CellScores, i: int, k: int, T: np.ndarray, what: str) -> CellScores:
        if len(m) == 0:
            T = T[k]
            yaw = math.degrees(math.atan2(T[1, 0], T[0, 0]))
            raise NoFeasibleBase(
                f"{self.task.kind} task, {_where(self.task, i)}, orientation {k} (yaw {yaw:.1f} "
                f"deg), {what} at {np.round(T[:3, 3], 4).tolist()} m: no feasible base pose (the "
                f"map has {self.map_cells} cells, {self.n_level} level; none needs a lift within "
                f"{list(self.lift_limits)} m)"
            )
        return m


def _where(task: Task, i: int) -> str:
    p = task.positions[i].target
    return f"position {i} at ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m"


def transform_map(
    itcm: ItcmMap,
    task: Task,
    T_task_tcp: np.ndarray,
    lift_limits: tuple[float, float] = LIFT_LIMITS,
) -> CellScores:
    """The feasible task-frame base cells of `itcm` at one level TCP pose (4, 4) on `task.grid`.

    Equals re-discretising ``T_task_tcp · T_tcp_base`` of every map cell centre and
    keeping the max per task cell (checked against that in the tests).
    """
    return _Placer(itcm, task, lift_limits).place(*_indices(np.asarray(T_task_tcp, float), task))


def merge_task(
    itcm: ItcmMap,
    task: Task,
    T_world_task: np.ndarray | None = None,
    lift_limits: tuple[float, float] = LIFT_LIMITS,
    keep_out: Sequence[KeepOut] = (),
    base_radius: float = 0.30,
) -> TaskMap:
    """The TS-ITCM of `task` from the map `itcm` (eqs. 7–9).

    Args:
        itcm: the ITCM (base poses in the TCP frame).
        task: TCP poses in the task frame, on the map's grid (`itcm.task.make_task`).
        T_world_task: (4, 4) pose of the task frame in the world, on the floor;
            identity by default (the testbed's world frame is the task frame).
        lift_limits: lift range [m] a base cell may ask for.
        keep_out: floor rectangles (task frame) that a base footprint of
            `base_radius` [m] must not overlap; applied to the merged map.

    Raises:
        NoFeasibleBase: a task pose has no feasible base cell, no orientation of a
            position reaches both its grasp and pre-grasp from one cell, or the
            positions share no base cell (names the position where it became empty).
        GridMismatch: the task is not on the map's grid.
    """
    T_world_task = check_floor_pose(np.eye(4) if T_world_task is None else T_world_task)
    placer = _Placer(itcm, task, lift_limits)
    acc = placer.position_map(0)
    for i in range(1, len(task.positions)):
        here = placer.position_map(i)
        merged = intersect(acc, here)
        if len(merged) == 0:
            raise NoFeasibleBase(
                f"{task.kind} task: no base cell reaches positions 0..{i}; the intersection "
                f"became empty at {_where(task, i)} (positions 0..{i - 1} share {len(acc)} "
                f"cells, position {i} has {len(here)})"
            )
        acc = merged
    if keep_out:
        cells = acc.cells
        x, y = cells[:, 0] * placer.step, cells[:, 1] * placer.step
        clear = np.ones(len(cells), bool)
        for box in keep_out:
            clear &= box.clearance(x, y) >= base_radius
        if not clear.any():
            raise NoFeasibleBase(
                f"{task.kind} task: all {len(cells)} base cells that reach every position "
                f"overlap a keep-out area ({len(keep_out)} given, base radius {base_radius} m)"
            )
        acc = CellScores(acc.keys[clear], acc.score[clear])
    return TaskMap(
        step=placer.step,
        rot_step=placer.rot_step,
        lift_origin=placer.lift_origin,
        cells=acc.cells,
        score=acc.score,
        T_world_task=T_world_task,
        map_cells=placer.map_cells,
    )


def plan(
    itcm: ItcmMap, settings: TaskSettings, lift_limits: tuple[float, float] = LIFT_LIMITS
) -> tuple[Task, TaskMap]:
    """The task of a scenario's `[task]` settings and its TS-ITCM from `itcm`.

    `make_task` on the map's grid, then `merge_task` with the settings' world pose,
    keep-out areas and base radius.
    """
    task = make_task(settings, itcm.grid)
    task_map = merge_task(
        itcm,
        task,
        settings.world.matrix(),
        lift_limits,
        settings.keep_out,
        settings.base_radius,
    )
    return task, task_map
