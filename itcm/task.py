"""Tasks: the TCP poses a task needs, on the map's grid, in the task frame.

The task frame lies on the floor (z = 0 is the floor, z up); for the paper's task its
origin is below the pick marker, x points away from the robot into the table and y to
the robot's left (the testbed's world frame is this frame).

Every TCP pose of a task lies on the grid of the map it will be merged with, so that a
map cell moved by a task pose lands on task-frame cells without a second rounding in
position along the grid axes:

- x, y are multiples of the step;
- z lies on a layer ``height + k·step`` (the task grid's ``z_origin`` is the task height,
  so the task height itself is exact: the layer centres are the multiples of the step
  offset by ``height mod step``; the floor need not be a layer centre);
- the rotation is a yaw about z, a multiple of ``rot_step`` (the TCP is level: its x
  axis, the approach direction, is horizontal and its z axis points up).

Requested poses are snapped onto this grid (nearest grid point, nearest yaw bin); the
error of each snap is reported, at most half a step per axis and half a ``rot_step``.

Grasp orientations are the yaw of the TCP's approach axis in the task frame:

- frontal = 0: approach along the task's +x, into the table;
- left = +π/2: approach along +y, towards the robot's left; the gripper comes from the
  right (-y) side of the object, so the robot stands to its right;
- right = -π/2: approach along -y; the gripper comes from the left (+y) side;
- back = π: approach along -x, out of the table towards the robot.

A pre-grasp of k steps is the grasp pose moved k steps back along its own approach axis,
``T_task_pre = T_task_grasp · translation(-k·step, 0, 0)`` (then snapped, for yaws that
are not multiples of π/2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from itcm.arrays import readonly_copy
from itcm.errors import InvalidSetting, NoFeasibleBase
from itcm.grid import Grid
from itcm.settings import from_dict, load_toml
from itcm.task_paths import approach_hits_door, check_door, linear_offsets, wrist_hits_table
from itcm.task_settings import TaskSettings
from itcm.transforms import level_poses, wrap_angle, yaw_of

_TOL = 1e-9


def load_task_settings(path: str | Path) -> TaskSettings:
    """The `[task]` table of the scenario TOML at `path`; other tables are ignored."""
    data = load_toml(path)
    if "task" not in data:
        raise InvalidSetting(f"{path}: no [task] table (tables found: {sorted(data)})")
    return from_dict(TaskSettings, data["task"], f"{path} [task]")


@dataclass(frozen=True, eq=False)
class TaskPosition:
    """One TCP position of a task and its K grasp orientations, on the grid.

    Attributes:
        target: (3,) requested TCP position [m] in the task frame.
        yaws: (K,) requested grasp yaws [rad].
        T_task_tcp: (K, 4, 4) grasp poses on the grid.
        T_task_pre: (K, 4, 4) pre-grasp poses on the grid, or None without pre-grasp.
        snap_error: (K, 4) grasp pose on the grid minus the requested one:
            dx, dy, dz [m], dyaw [rad].
        pre_snap_error: (K, 4) pre-grasp on the grid minus the grasp on the grid moved
            back along its approach (dx, dy, dz [m], dyaw [rad]), or None.
        left_out_yaws: (J,) requested yaws [rad] left out (they hit the door).
    """

    target: np.ndarray
    yaws: np.ndarray
    T_task_tcp: np.ndarray
    T_task_pre: np.ndarray | None
    snap_error: np.ndarray
    pre_snap_error: np.ndarray | None
    left_out_yaws: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        for name in (
            "target",
            "yaws",
            "T_task_tcp",
            "T_task_pre",
            "snap_error",
            "pre_snap_error",
            "left_out_yaws",
        ):
            a = getattr(self, name)
            if a is not None:
                object.__setattr__(self, name, readonly_copy(a, float))

    def __len__(self) -> int:
        return int(self.T_task_tcp.shape[0])


@dataclass(frozen=True, eq=False)
class Task:
    """The TCP poses of a task in the task frame, on the grid `grid`.

    Attributes:
        kind: the task's kind ("pick_and_place", "linear", "curved" or a caller's name).
        grid: task-frame grid: the map's step and rot_step, z_origin = task height [m].
        pre_grasp_steps: pre-grasp distance in steps (0: none).
        positions: the positions, in task order.
    """

    kind: str
    grid: Grid
    pre_grasp_steps: int
    positions: tuple[TaskPosition, ...]

    def __post_init__(self) -> None:
        if not self.positions:
            raise InvalidSetting(f"{self.kind} task has no positions")
        for i, p in enumerate(self.positions):
            if len(p) == 0:
                raise InvalidSetting(
                    f"{self.kind} task position {i} at {np.round(p.target, 4).tolist()} m "
                    "has no grasp orientation left"
                )
            if (p.T_task_pre is None) != (self.pre_grasp_steps == 0):
                raise InvalidSetting(f"task position {i}: pre-grasp poses iff pre_grasp_steps > 0")
            poses = p.T_task_tcp
            if p.T_task_pre is not None:
                poses = np.vstack((poses, p.T_task_pre))
            off = _off_grid(self.grid, poses)
            if off.any():
                T = poses[int(np.argmax(off))]
                raise InvalidSetting(
                    f"task position {i}: pose at {np.round(T[:3, 3], 6).tolist()} m is not a "
                    f"level pose on the grid (step {self.grid.step} m, rot_step "
                    f"{self.grid.rot_step:.6f} rad, layers at {self.grid.z_origin} + k·step m)"
                )

    @property
    def n_poses(self) -> int:
        """Number of TCP poses (grasps and pre-grasps) over all positions."""
        per = 2 if self.pre_grasp_steps else 1
        return per * sum(len(p) for p in self.positions)

    def poses(self) -> np.ndarray:
        """All grasp and pre-grasp poses (n_poses, 4, 4) in the task frame."""
        parts = [p.T_task_tcp for p in self.positions]
        parts += [p.T_task_pre for p in self.positions if p.T_task_pre is not None]
        return np.concatenate(parts)

    def max_snap_error(self) -> tuple[float, float]:
        """Largest snapping error per axis [m] and in yaw [rad] over all poses."""
        errs = [p.snap_error for p in self.positions]
        errs += [p.pre_snap_error for p in self.positions if p.pre_snap_error is not None]
        e = np.abs(np.concatenate(errs))
        return float(e[:, :3].max()), float(e[:, 3].max())


def _off_grid(grid: Grid, T: np.ndarray) -> np.ndarray:
    """(N,) True where pose T (N, 4, 4) is not a level pose on `grid`."""
    p = T[:, :3, 3].copy()
    p[:, 2] -= grid.z_origin
    p /= grid.step
    yaw = yaw_of(T) / grid.rot_step
    R = level_poses(np.zeros((yaw.size, 3)), np.rint(yaw) * grid.rot_step)[:, :3, :3]
    bad = np.any(np.abs(p - np.rint(p)) > _TOL, axis=1)
    return bad | np.any(np.abs(T[:, :3, :3] - R) > _TOL, axis=(1, 2))


def _snap(grid: Grid, xyz: np.ndarray, yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Grid poses (N, 4, 4) nearest to positions xyz (N, 3) [m] and yaws (N,) [rad].

    Returns the poses and their errors (N, 4): snapped minus requested dx, dy, dz [m]
    and dyaw [rad].
    """
    q = np.asarray(xyz, float).copy()
    q[:, 2] -= grid.z_origin
    q = np.rint(q / grid.step) * grid.step
    q[:, 2] += grid.z_origin
    a = np.rint(np.asarray(yaw, float) / grid.rot_step) * grid.rot_step
    T = level_poses(q, a)
    err = np.concatenate([q - xyz, wrap_angle(a - yaw)[:, None]], axis=1)
    return T, err


def task_from_targets(
    targets: np.ndarray,
    yaws: list[np.ndarray],
    grid: Grid,
    height: float,
    pre_grasp_steps: int = 0,
    kind: str = "custom",
    left_out: list[np.ndarray] | None = None,
) -> Task:
    """A task from requested TCP positions and grasp yaws, snapped onto the grid.

    Args:
        targets: (P, 3) requested TCP positions [m] in the task frame.
        yaws: P arrays (K_i,) of requested grasp yaws [rad].
        grid: the map's grid (its step and rot_step are used).
        height: task height [m]: the task grid's z layers are height + k·step.
        pre_grasp_steps: pre-grasp distance in steps (0: none).
        kind: the task's name.
        left_out: P arrays of yaws [rad] that were left out, for the report.
    """
    targets = np.asarray(targets, float).reshape(-1, 3)
    if len(yaws) != targets.shape[0]:
        raise InvalidSetting(f"{targets.shape[0]} positions but {len(yaws)} yaw lists")
    tgrid = Grid(step=grid.step, rot_step=grid.rot_step, z_origin=float(height))
    positions = []
    seen: dict[tuple[int, int, int], int] = {}
    for i, (target, yaw) in enumerate(zip(targets, yaws, strict=True)):
        yaw = np.asarray(yaw, float).reshape(-1)
        T, err = _snap(tgrid, np.tile(target, (yaw.size, 1)), yaw)
        bins = np.rint(yaw / grid.rot_step).astype(np.int64) % grid.rot_bins
        if np.unique(bins).size != bins.size:
            raise InvalidSetting(
                f"{kind} position {i}: grasp yaws {np.degrees(yaw).round(3).tolist()} deg "
                f"fall in the same {math.degrees(grid.rot_step)} deg bin"
            )
        if T.shape[0]:
            cell = tuple(np.rint((T[0, :3, 3] - (0, 0, tgrid.z_origin)) / grid.step).astype(int))
            if cell in seen:
                raise InvalidSetting(
                    f"{kind} positions {seen[cell]} and {i} snap to the same grid point "
                    f"{np.round(T[0, :3, 3], 4).tolist()} m: use fewer samples or a larger path"
                )
            seen[cell] = i
        T_pre = pre_err = None
        if pre_grasp_steps:
            back = np.eye(4)
            back[0, 3] = -pre_grasp_steps * grid.step
            exact = T @ back
            T_pre, pre_err = _snap(tgrid, exact[:, :3, 3], yaw_of(exact))
        positions.append(
            TaskPosition(
                target=target,
                yaws=yaw,
                T_task_tcp=T,
                T_task_pre=T_pre,
                snap_error=err,
                pre_snap_error=pre_err,
                left_out_yaws=np.zeros(0) if left_out is None else left_out[i],
            )
        )
    return Task(kind=kind, grid=tgrid, pre_grasp_steps=pre_grasp_steps, positions=tuple(positions))


def make_task(settings: TaskSettings, grid: Grid) -> Task:
    """The task of `settings` on the grid of a map (`grid`: its step and rot_step)."""
    h = settings.height
    grasps = np.radians(settings.grasp_yaws_deg)
    left_out = None
    if settings.kind == "pick_and_place":
        pp = settings.pick_and_place
        targets = np.array([[*pp.pick_xy, h], [*pp.place_xy, h]])
        yaws = [grasps, grasps]
    elif settings.kind == "linear":
        lin = settings.linear
        s = linear_offsets(lin.distance, lin.samples, grid.step)
        heading = math.radians(lin.heading_deg)
        xy = np.asarray(lin.start_xy) + s[:, None] * [math.cos(heading), math.sin(heading)]
        targets = np.column_stack([xy, np.full(s.size, h)])
        frac = s / s[-1] if s[-1] > 0 else np.zeros_like(s)
        path = np.radians(lin.start_deg + (lin.end_deg - lin.start_deg) * frac)
        yaws = [p + grasps for p in path]
    else:
        door = settings.curved
        check_door(door)
        angles = np.radians(np.linspace(door.start_deg, door.end_deg, door.samples))
        u = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        targets = np.column_stack([door.hinge_xy + door.radius * u, np.full(angles.size, h)])
        hits = [
            approach_hits_door(t[:2], grasps, a, door) for t, a in zip(targets, angles, strict=True)
        ]
        yaws = [grasps[~hit] for hit in hits]
        left_out = [grasps[hit] for hit in hits]
    if any(t.top is not None for t in settings.keep_out):
        hits = [wrist_hits_table(t, y, settings) for t, y in zip(targets, yaws, strict=True)]
        left_out = [
            np.concatenate([[] if left_out is None else left_out[i], y[hit]])
            for i, (y, hit) in enumerate(zip(yaws, hits, strict=True))
        ]
        yaws = [y[~hit] for y, hit in zip(yaws, hits, strict=True)]
        empty = [i for i, y in enumerate(yaws) if y.size == 0]
        if empty:
            raise NoFeasibleBase(
                f"{settings.kind} task: every grasp orientation of position {empty[0]} at "
                f"{np.round(targets[empty[0]], 3).tolist()} m puts the wrist on a table"
            )
    return task_from_targets(
        targets,
        yaws,
        grid,
        height=h,
        pre_grasp_steps=settings.pre_grasp_steps,
        kind=settings.kind,
        left_out=left_out,
    )
