"""The `[task]` table of a scenario: what a task is made of, as settings.

Frames and conventions are those of `itcm.task`: the task frame on the floor, x into
the table, y to the robot's left; lengths [m], angles [deg] where a name ends in
`_deg`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from itcm.errors import InvalidSetting
from itcm.transforms import pose_xy_yaw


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
class FrameInBase:
    """The task frame seen from `base_footprint` (the thesis' Table 1 convention):
    x [m] forward, y [m] to the left, theta [deg] the task frame's x axis from the
    base's. The default is the Expert condition of SPEC §6 (an experienced operator
    drove there: x = 0.88 m, y = 0.20 m, θ = 2.9°)."""

    x: float = 0.88
    y: float = 0.20
    theta_deg: float = 2.9

    def __post_init__(self) -> None:
        for name in ("x", "y", "theta_deg"):
            if not math.isfinite(getattr(self, name)):
                raise InvalidSetting(
                    f"task.expert.{name} must be finite, got {getattr(self, name)}"
                )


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
        expert: the Expert condition's base pose, as the task frame seen from the
            base; `itcm plan` reports how far the best and worst poses lie from it.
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
    expert: FrameInBase = field(default_factory=FrameInBase)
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
