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
from typing import Literal

import numpy as np

from itcm.arrays import readonly_copy
from itcm.errors import InvalidSetting, NoFeasibleBase
from itcm.grid import Grid

_TOL = 1e-9


def pose_xy_yaw(x: float, y: float, yaw: float, z: float = 0.0) -> np.ndarray:
    """Homogeneous pose (4, 4) at (x, y, z) [m] rotated by yaw [rad] about z."""
    T = np.eye(4)
    c, s = math.cos(yaw), math.sin(yaw)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:3, 3] = (x, y, z)
    return T


def wrap_angle(a: np.ndarray | float) -> np.ndarray:
    """Angles wrapped to [-π, π) [rad]."""
    return (np.asarray(a, float) + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class PickAndPlaceSettings:
    """Two TCP positions on the table edge.

    Attributes:
        pick_xy: pick position [m] in the task frame (the task frame's origin).
        place_xy: place position [m] in the task frame; the paper's is 15 cm to the
            robot's right along the table edge.
    """

    pick_xy: tuple[float, float] = (0.0, 0.0)
    place_xy: tuple[float, float] = (0.0, -0.15)


@dataclass(frozen=True)
class LinearSettings:
    """A straight path (a drawer, a slide).

    The path is cut into at most `samples` equal intervals whose length is a multiple
    of the grid step: spacing = step·⌈distance / (samples·step)⌉, and the positions are
    ⌊distance / spacing⌋ + 1 points that far apart from `start_xy` (15 cm with 3 samples:
    4 positions 5 cm apart; 20 cm with 3 samples: 3 positions 10 cm apart).

    Attributes:
        start_xy: first position [m] in the task frame.
        heading_deg: direction of the path in the task frame [deg] (180: towards the
            robot, as when pulling a drawer).
        distance: path length [m].
        samples: number of intervals at most (≥ 1).
        start_deg, end_deg: the path's orientation at the first and the last position
            [deg], linear in between; the task's `grasp_yaws_deg` are relative to it.
    """

    start_xy: tuple[float, float] = (0.0, 0.0)
    heading_deg: float = 180.0
    distance: float = 0.30
    samples: int = 3
    start_deg: float = 0.0
    end_deg: float = 0.0


@dataclass(frozen=True)
class CurvedSettings:
    """An arc about a vertical hinge axis (a door).

    The handle (the TCP target) turns about the hinge at `radius`; its angle, the
    direction from the hinge to the handle in the task frame, runs from `start_deg` to
    `end_deg` in `samples` equal steps, and each sample is snapped to its nearest grid
    point. The door leaf is a vertical segment parallel to that direction, lying
    `handle_offset` behind the handle (on the side away from the robot) and reaching
    `door_width` from the hinge axis. The robot and the handle are on the side of the
    leaf given by n = side·Rz(π/2)·u (u: unit vector hinge → handle).

    A grasp orientation is left out at a position when the gripper would pass through
    the leaf: the segment from the TCP back along -approach over `gripper_length`
    crosses the leaf segment (see `approach_hits_door`).

    Attributes:
        hinge_xy: hinge axis position [m] in the task frame.
        radius: hinge-to-handle distance [m].
        samples: number of positions (≥ 1).
        start_deg, end_deg: handle angle at the first and last position [deg].
        side: +1 or -1, which side of the leaf the robot is on (see above).
        handle_offset: distance [m] of the handle in front of the leaf (> 0).
        door_width: leaf width [m] from the hinge axis (≥ radius).
        gripper_length: length [m] of the gripper and wrist behind the TCP.
    """

    hinge_xy: tuple[float, float] = (0.0, -0.40)
    radius: float = 0.40
    samples: int = 4
    start_deg: float = 90.0
    end_deg: float = 150.0
    side: int = 1
    handle_offset: float = 0.06
    door_width: float = 0.45
    gripper_length: float = 0.25


@dataclass(frozen=True)
class WorldPose:
    """Pose of the task frame in the world, on the floor: (x, y) [m] and yaw [deg]."""

    x: float = 0.0
    y: float = 0.0
    yaw_deg: float = 0.0

    def matrix(self) -> np.ndarray:
        """`T_world_task` (4, 4)."""
        return pose_xy_yaw(self.x, self.y, math.radians(self.yaw_deg))


@dataclass(frozen=True)
class KeepOut:
    """A table: a floor rectangle the base must not overlap, in the task frame [m].

    With `top` (the table top's height [m]) it also blocks the arm: a grasp whose
    wrist would pass over the rectangle lower than `top + wrist_radius` is left
    out of the task (see `TaskSettings`).
    """

    xy_min: tuple[float, float]
    xy_max: tuple[float, float]
    top: float | None = None

    def __post_init__(self) -> None:
        if not (self.xy_min[0] < self.xy_max[0] and self.xy_min[1] < self.xy_max[1]):
            raise InvalidSetting(
                f"keep_out needs xy_min < xy_max, got {self.xy_min}, {self.xy_max}"
            )

    def covers(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(…) whether points (x, y) lie over the rectangle."""
        return (
            (self.xy_min[0] <= x)
            & (x <= self.xy_max[0])
            & (self.xy_min[1] <= y)
            & (y <= self.xy_max[1])
        )

    def clearance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(N,) distance [m] of points (x, y) (N,) to the rectangle (0 inside)."""
        dx = np.maximum.reduce([self.xy_min[0] - x, np.zeros_like(x), x - self.xy_max[0]])
        dy = np.maximum.reduce([self.xy_min[1] - y, np.zeros_like(y), y - self.xy_max[1]])
        return np.hypot(dx, dy)


@dataclass(frozen=True)
class TaskSettings:
    """The `[task]` table of a scenario; the defaults are the paper's task.

    Attributes:
        kind: "pick_and_place", "linear" or "curved"; the sub-table of that name
            holds its geometry.
        height: TCP height [m] above the floor of every position.
        grasp_yaws_deg: grasp orientations per position [deg] (see the module's
            docstring: 0 frontal, 90 left, -90 right, 180 back). Task-frame yaws for
            "pick_and_place" and "curved", relative to the path's orientation for
            "linear".
        pre_grasp_steps: pre-grasp distance in grid steps back along the approach
            (0: no pre-grasp).
        world: pose of the task frame in the world (identity: the testbed's world
            frame is the task frame).
        keep_out: floor rectangles (tables) the base footprint must not overlap;
            those with a `top` also leave out grasps that would put the wrist on it.
        base_radius: radius [m] of the base footprint (the PMB2 base: 0.27 m, plus
            a margin).
        wrist_offset, wrist_length: the part of the arm behind a level TCP that
            stays at the TCP's height, from `wrist_offset` to `wrist_offset +
            wrist_length` [m] back along the approach (the TIAGo's arm_tool_link and
            wrist housing).
        wrist_radius: the wrist's radius [m]: a grasp whose TCP lies less than this
            above a table top must not have the wrist over the table.
    """

    kind: Literal["pick_and_place", "linear", "curved"] = "pick_and_place"
    height: float = 0.41
    grasp_yaws_deg: tuple[float, ...] = (0.0, 90.0, -90.0)
    pre_grasp_steps: int = 1
    pick_and_place: PickAndPlaceSettings = field(default_factory=PickAndPlaceSettings)
    linear: LinearSettings = field(default_factory=LinearSettings)
    curved: CurvedSettings = field(default_factory=CurvedSettings)
    world: WorldPose = field(default_factory=WorldPose)
    keep_out: tuple[KeepOut, ...] = ()
    base_radius: float = 0.30
    wrist_offset: float = 0.12
    wrist_length: float = 0.15
    wrist_radius: float = 0.06

    def __post_init__(self) -> None:
        for name in ("base_radius", "wrist_offset", "wrist_length", "wrist_radius"):
            if not getattr(self, name) >= 0:
                raise InvalidSetting(f"task.{name} must be ≥ 0 m, got {getattr(self, name)}")
        if not (math.isfinite(self.height) and self.height > 0):
            raise InvalidSetting(f"task.height must be > 0 m, got {self.height}")
        if not self.grasp_yaws_deg:
            raise InvalidSetting("task.grasp_yaws_deg must name at least one orientation")
        if self.pre_grasp_steps < 0:
            raise InvalidSetting(f"task.pre_grasp_steps must be ≥ 0, got {self.pre_grasp_steps}")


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


def _level_poses(xyz: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Poses (N, 4, 4) at positions xyz (N, 3) [m] rotated by yaw (N,) [rad] about z."""
    T = np.tile(np.eye(4), (yaw.shape[0], 1, 1))
    T[:, 0, 0] = T[:, 1, 1] = np.cos(yaw)
    T[:, 1, 0] = np.sin(yaw)
    T[:, 0, 1] = -T[:, 1, 0]
    T[:, :3, 3] = xyz
    return T


def _off_grid(grid: Grid, T: np.ndarray) -> np.ndarray:
    """(N,) True where pose T (N, 4, 4) is not a level pose on `grid`."""
    p = T[:, :3, 3].copy()
    p[:, 2] -= grid.z_origin
    p /= grid.step
    yaw = np.arctan2(T[:, 1, 0], T[:, 0, 0]) / grid.rot_step
    R = _level_poses(np.zeros((yaw.size, 3)), np.rint(yaw) * grid.rot_step)[:, :3, :3]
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
    T = _level_poses(q, a)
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
            T_pre, pre_err = _snap(
                tgrid, exact[:, :3, 3], np.arctan2(exact[:, 1, 0], exact[:, 0, 0])
            )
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


def linear_offsets(distance: float, samples: int, step: float) -> np.ndarray:
    """Distances [m] (P,) of a linear path's positions from its start (see `LinearSettings`)."""
    if not (math.isfinite(distance) and distance >= 0):
        raise InvalidSetting(f"task.linear.distance must be ≥ 0 m, got {distance}")
    if samples < 1:
        raise InvalidSetting(f"task.linear.samples must be ≥ 1, got {samples}")
    if distance == 0:
        return np.zeros(1)
    spacing = step * math.ceil(distance / (samples * step) - _TOL)
    n = math.floor(distance / spacing + _TOL) + 1
    return np.arange(n) * spacing


def approach_hits_door(
    handle_xy: np.ndarray, yaws: np.ndarray, angle: float, door: CurvedSettings
) -> np.ndarray:
    """(K,) True where approaching the handle at yaw [rad] would pass through the leaf.

    With u the unit vector from the hinge to the handle at leaf angle `angle` [rad] and
    n = side·Rz(π/2)·u the normal towards the robot, the handle lies at n-coordinate 0
    and the leaf at n-coordinate -handle_offset, along-coordinate s ∈ [0, door_width]
    (s of the handle = radius). The gripper occupies handle - t·a for t ∈ [0,
    gripper_length], a = (cos yaw, sin yaw): it reaches the leaf's plane at
    t = handle_offset / (a·n) when a·n > 0 (the gripper comes from behind the leaf) and
    hits the leaf if that t is within its length and s = radius - t·(a·u) within the leaf.
    """
    u = np.array([math.cos(angle), math.sin(angle)])
    n = door.side * np.array([-u[1], u[0]])
    a = np.stack([np.cos(yaws), np.sin(yaws)], axis=-1)
    an, au = a @ n, a @ u
    behind = an > _TOL
    t = np.where(behind, door.handle_offset / np.where(behind, an, 1.0), np.inf)
    s = float(np.dot(np.asarray(handle_xy, float) - door.hinge_xy, u)) - t * au
    return behind & (t <= door.gripper_length) & (s >= 0) & (s <= door.door_width)


def _check_door(door: CurvedSettings) -> None:
    if door.side not in (-1, 1):
        raise InvalidSetting(f"task.curved.side must be +1 or -1, got {door.side}")
    if door.samples < 1:
        raise InvalidSetting(f"task.curved.samples must be ≥ 1, got {door.samples}")
    if not (door.radius > 0 and door.handle_offset > 0 and door.gripper_length > 0):
        raise InvalidSetting(
            "task.curved radius, handle_offset and gripper_length must be > 0 m, got "
            f"{door.radius}, {door.handle_offset}, {door.gripper_length}"
        )
    if door.door_width < door.radius:
        raise InvalidSetting(
            f"task.curved.door_width {door.door_width} m must be ≥ radius {door.radius} m"
        )


def wrist_hits_table(
    target: np.ndarray, yaws: np.ndarray, settings: TaskSettings, samples: int = 16
) -> np.ndarray:
    """(K,) whether a level grasp at `target` (3,) [m] with approach yaws (K,) [rad]
    would put the wrist on a table of `settings.keep_out` (one with a `top`)."""
    hit = np.zeros(yaws.shape, bool)
    back = settings.wrist_offset + np.linspace(0.0, settings.wrist_length, samples)
    x = target[0] - np.cos(yaws)[:, None] * back
    y = target[1] - np.sin(yaws)[:, None] * back
    for table in settings.keep_out:
        if table.top is not None and target[2] - table.top < settings.wrist_radius:
            hit |= table.covers(x, y).any(axis=1)
    return hit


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
        _check_door(door)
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
