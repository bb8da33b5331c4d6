"""The TS-ITCM as a value (`TaskMap`) and the base poses it proposes (`BasePose`).

Base poses lie on the floor: `base_footprint` at (x, y) [m] with yaw [rad], in the
task frame unless named otherwise; the thesis' Table 1 gives them the other way
round, as the task frame seen from the base (x forward, y left, θ).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from itcm.arrays import readonly_copy
from itcm.errors import InvalidSetting
from itcm.transforms import check_floor_pose, planar, planar_inverse, pose_xy_yaw, wrap_angle


@dataclass(frozen=True)
class BasePose:
    """A base pose on the floor: `base_footprint` at (x, y) [m], yaw [rad], with its lift.

    Attributes:
        x, y: position [m]; yaw: heading of the base's x axis [rad] in [-π, π).
        lift: `torso_lift_joint` [m] to use there.
        score: TS-ITCM score in [0, 1].
    """

    x: float
    y: float
    yaw: float
    lift: float
    score: float

    def matrix(self) -> np.ndarray:
        """The pose (4, 4) of `base_footprint`."""
        return pose_xy_yaw(self.x, self.y, self.yaw)

    def expressed_in(self, T_a_frame: np.ndarray) -> BasePose:
        """This pose, given in `frame`, expressed in frame a (T_a_frame: (4, 4), on the floor)."""
        x, y, yaw = planar(np.asarray(T_a_frame, float) @ self.matrix())
        return BasePose(x, y, yaw, self.lift, self.score)

    def frame_in_base(self) -> tuple[float, float, float]:
        """(x [m] forward, y [m] left, θ [rad]) of the frame this pose is given in,
        seen from `base_footprint` (the thesis' Table 1 convention for the task frame)."""
        return planar_inverse((self.x, self.y, self.yaw))

    def offset_from(self, other: BasePose) -> tuple[float, float]:
        """Distance [m] between the two base positions and the turn [rad] in [-π, π)
        from `other`'s heading to this one's (both in the same frame)."""
        return (
            math.hypot(self.x - other.x, self.y - other.y),
            float(wrap_angle(self.yaw - other.yaw)),
        )

    def as_dict(self) -> dict[str, float]:
        """Plain numbers for JSON: x, y, lift [m], yaw [rad], yaw_deg [deg], score."""
        return {
            "x": self.x,
            "y": self.y,
            "yaw": self.yaw,
            "yaw_deg": math.degrees(self.yaw),
            "lift": self.lift,
            "score": self.score,
        }


def base_from_frame_in_base(
    x: float, y: float, theta: float, lift: float = 0.0, score: float = 0.0
) -> BasePose:
    """The base pose in a frame (the task frame) that the base sees at (x [m], y [m],
    θ [rad]): the inverse of `BasePose.frame_in_base`."""
    bx, by, byaw = planar_inverse((x, y, theta))
    return BasePose(bx, by, byaw, lift, score)


@dataclass(frozen=True, eq=False)
class TaskMap:
    """The TS-ITCM: feasible base cells of a task in the task frame, with scores.

    Attributes:
        step: cell size [m] in x, y and lift; rot_step: yaw cell size [rad].
        lift_origin: lift [m] of ilift = 0.
        cells: (N, 4) int64 (ix, iy, iyaw, ilift), sorted by `task_keys`.
        score: (N,) merged score (eq. 9).
        T_world_task: (4, 4) pose of the task frame in the world.
        map_cells: number of cells of the ITCM it came from.
    """

    step: float
    rot_step: float
    lift_origin: float
    cells: np.ndarray
    score: np.ndarray
    T_world_task: np.ndarray
    map_cells: int

    def __post_init__(self) -> None:
        cells = readonly_copy(self.cells, np.int64).reshape(-1, 4)
        if cells.shape[0] == 0 or np.shape(self.score) != (cells.shape[0],):
            raise InvalidSetting(
                f"a task map needs N ≥ 1 cells and N scores, got {cells.shape[0]} and "
                f"{np.shape(self.score)}"
            )
        object.__setattr__(self, "cells", cells)
        object.__setattr__(self, "score", readonly_copy(self.score, np.float64))
        object.__setattr__(
            self, "T_world_task", readonly_copy(check_floor_pose(self.T_world_task), float)
        )

    def __len__(self) -> int:
        return int(self.cells.shape[0])

    @property
    def x(self) -> np.ndarray:
        """(N,) base x [m] in the task frame."""
        return self.cells[:, 0] * self.step

    @property
    def y(self) -> np.ndarray:
        """(N,) base y [m] in the task frame."""
        return self.cells[:, 1] * self.step

    @property
    def yaw(self) -> np.ndarray:
        """(N,) base yaw [rad] in the task frame, in [-π, π)."""
        return wrap_angle(self.cells[:, 2] * self.rot_step)

    @property
    def lift(self) -> np.ndarray:
        """(N,) lift [m] of each cell."""
        return self.lift_origin + self.cells[:, 3] * self.step

    def pose(self, i: int) -> BasePose:
        """Base pose of cell i in the task frame."""
        return BasePose(
            float(self.x[i]),
            float(self.y[i]),
            float(self.yaw[i]),
            float(self.lift[i]),
            float(self.score[i]),
        )

    @property
    def best(self) -> BasePose:
        """Highest-scoring base pose in the task frame (the first in key order on a tie)."""
        return self.pose(int(np.argmax(self.score)))

    @property
    def worst(self) -> BasePose:
        """Lowest-scoring base pose in the task frame ("ITCM-low")."""
        return self.pose(int(np.argmin(self.score)))

    @property
    def best_world(self) -> BasePose:
        """`best` in the world frame."""
        return self.best.expressed_in(self.T_world_task)

    @property
    def worst_world(self) -> BasePose:
        """`worst` in the world frame."""
        return self.worst.expressed_in(self.T_world_task)
