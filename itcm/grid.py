"""The discretisation grid of maps and tasks: 5 cm in x, y, z and π/8 in rotation.

A cell is six integers `(ix, iy, iz, iroll, ipitch, iyaw)`; its centre is the pose
with position `(ix·step, iy·step, z_origin + iz·step)` and rotation
`Rz(iyaw·rot_step) · Ry(ipitch·rot_step) · Rx(iroll·rot_step)` (ROS roll-pitch-yaw).
Roll and yaw wrap (16 bins of π/8 for a full turn); pitch lies in [-π/2, π/2].
At pitch = ±π/2 roll and yaw turn about one axis (gimbal lock), so such cells are
made canonical: roll 0, its angle folded into yaw. That fold needs ±π/2 to be a
pitch bin centre, so `rot_step` must divide π/2 (a number of bins per turn that is
a multiple of 4); other steps are refused rather than folded wrongly.

The level bin (roll and pitch bins 0) holds only poses tilted by at most
rot_step/2 (the angle between the pose's z axis and its frame's): rounding roll and
pitch separately would also file a pose tilted by up to √2·rot_step/2 there (roll
and pitch each just under half a step). Such a pose goes to the neighbouring roll
or pitch bin on the side of its larger component.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from itcm.errors import GridMismatch, InvalidSetting
from itcm.transforms import matrix_from_rpy, rpy_from_matrix, tilt_angle

_BITS = 10
_OFFSET = 1 << (_BITS - 1)
_MASK = (1 << _BITS) - 1


@dataclass(frozen=True)
class Grid:
    """Grid of poses.

    Attributes:
        step: cell size in x, y, z [m].
        rot_step: cell size in roll, pitch, yaw [rad]; must divide π/2 (see the
            module's docstring: the gimbal-lock fold).
        z_origin: z [m] of the centre of layer iz = 0 (a map puts its reference
            height there, so the height band of ± step/2 is exactly one layer).
    """

    step: float = 0.05
    rot_step: float = math.pi / 8
    z_origin: float = 0.0

    def __post_init__(self) -> None:
        if not (self.step > 0 and math.isfinite(self.step)):
            raise InvalidSetting(f"grid step must be > 0 m, got {self.step}")
        quarters = math.pi / 2 / self.rot_step if self.rot_step > 0 else 0.0
        if not (
            math.isfinite(quarters) and quarters >= 1 and abs(quarters - round(quarters)) < 1e-9
        ):
            raise InvalidSetting(
                f"grid rot_step must divide π/2 (so that pitch ±π/2 is a bin centre and the "
                f"gimbal-lock fold is exact), got {self.rot_step} rad"
            )

    @property
    def rot_bins(self) -> int:
        """Number of roll (or yaw) bins in a full turn (16 for π/8)."""
        return round(2 * math.pi / self.rot_step)

    def check_same(self, other: Grid, what: str = "grid") -> None:
        """Raise `GridMismatch` unless `other` is this grid."""
        if (self.step, self.rot_step, self.z_origin) != (
            other.step,
            other.rot_step,
            other.z_origin,
        ):
            raise GridMismatch(f"{what}: grid {other} differs from {self}")

    def cells(self, T: np.ndarray) -> np.ndarray:
        """Cell indices (N, 6) int64 of the cells holding poses T (N, 4, 4)."""
        T = np.asarray(T, float).reshape(-1, 4, 4)
        p = T[:, :3, 3].copy()
        p[:, 2] -= self.z_origin
        ijk = np.rint(p / self.step).astype(np.int64)
        bins = rpy_from_matrix(T[:, :3, :3]) / self.rot_step
        rpy = np.rint(bins).astype(np.int64)
        tilted = (rpy[:, 0] == 0) & (rpy[:, 1] == 0)
        tilted &= tilt_angle(T[:, :3, :3]) > self.rot_step / 2
        if tilted.any():
            r, p = bins[tilted, 0], bins[tilted, 1]
            roll_side = np.abs(r) >= np.abs(p)
            rpy[tilted, 0] = np.where(roll_side, np.where(r < 0, -1, 1), 0)
            rpy[tilted, 1] = np.where(roll_side, 0, np.where(p < 0, -1, 1))
        return self.canonical(np.concatenate([ijk, rpy], axis=1))

    def canonical(self, cells: np.ndarray) -> np.ndarray:
        """Cells (N, 6) with roll and yaw wrapped and gimbal-lock cells made unique.

        At pitch +π/2, Rz(y)·Ry(π/2)·Rx(r) depends on y − r only; at −π/2 on y + r:
        the roll bin is folded into the yaw bin and set to 0.
        """
        cells = np.array(cells, np.int64).reshape(-1, 6)
        quarter = self.rot_bins // 4
        up, down = cells[:, 4] == quarter, cells[:, 4] == -quarter
        cells[up, 5] -= cells[up, 3]
        cells[down, 5] += cells[down, 3]
        cells[up | down, 3] = 0
        cells[:, 3] %= self.rot_bins
        cells[:, 5] %= self.rot_bins
        return cells

    def centres(self, cells: np.ndarray) -> np.ndarray:
        """Centre poses (N, 4, 4) of cells (N, 6)."""
        cells = np.asarray(cells).reshape(-1, 6)
        T = np.tile(np.eye(4), (cells.shape[0], 1, 1))
        T[:, :3, 3] = cells[:, :3] * self.step
        T[:, 2, 3] += self.z_origin
        T[:, :3, :3] = matrix_from_rpy(cells[:, 3:] * self.rot_step)
        return T

    @staticmethod
    def keys(cells: np.ndarray) -> np.ndarray:
        """One int64 per cell (N,), equal iff the cells are equal; for set operations."""
        cells = np.asarray(cells, np.int64).reshape(-1, 6)
        if np.any(np.abs(cells) >= _OFFSET):
            raise InvalidSetting(f"cell index beyond ±{_OFFSET - 1}: the map spans too many cells")
        k = np.zeros(cells.shape[0], np.int64)
        for c in range(6):
            k = (k << _BITS) | (cells[:, c] + _OFFSET)
        return k

    @staticmethod
    def unkeys(keys: np.ndarray) -> np.ndarray:
        """Inverse of `keys`: cells (N, 6) int64."""
        keys = np.asarray(keys, np.int64)
        cells = np.empty((keys.shape[0], 6), np.int64)
        for c in range(5, -1, -1):
            cells[:, c] = (keys & _MASK) - _OFFSET
            keys = keys >> _BITS
        return cells
