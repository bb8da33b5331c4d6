"""Which recorded sample a map cell keeps (SPEC §3.8), for recorded and kinematic maps.

Several samples fall in one cell; the cell keeps the one nearest its centre. With
the translational distance d_t normalised by the cell's half-diagonal √3·step/2 and
the rotational distance d_r (geodesic angle) by √3·rot_step/2, each clipped to
[0, 1] (near pitch ±π/2 the angle can exceed that bound), two rules are offered:

- "closeness" (ours, the default): the highest `(1 − d_t)(1 − d_r)`. A sample must
  be near in both to win.
- "distance_product" (the thesis' text taken literally): the lowest `d_t · d_r`.
  It is 0, the best, for any sample with one exact component (e.g. the centre's
  orientation, anywhere in the cell), which is why it is not the default.
"""

from __future__ import annotations

import math

import numpy as np

from itcm.build_settings import NearestRule
from itcm.errors import InvalidSetting
from itcm.grid import Grid
from itcm.transforms import geodesic_angle


def cell_offsets(grid: Grid, cells: np.ndarray, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """How far poses T (N, 4, 4) lie from the centres of their cells (N, 6).

    Returns:
        (N, 3) position offsets p − p_centre [m] and (N,) geodesic angles [rad]
        between the pose's rotation and the centre's.
    """
    keys, where = np.unique(Grid.keys(cells), return_inverse=True)
    centres = grid.centres(Grid.unkeys(keys))[where]  # each distinct cell's centre once
    dp = T[:, :3, 3] - centres[:, :3, 3]
    return dp, geodesic_angle(centres[:, :3, :3], T[:, :3, :3])


def normalised_distances(
    grid: Grid, dp: np.ndarray, angle: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(d_t, d_r) (N,) each in [0, 1] from offsets (N, 3) [m] and angles (N,) [rad]."""
    d_t = np.minimum(np.linalg.norm(dp, axis=1) / (math.sqrt(3) * grid.step / 2), 1.0)
    d_r = np.minimum(angle / (math.sqrt(3) * grid.rot_step / 2), 1.0)
    return d_t, d_r


def nearness(
    grid: Grid, dp: np.ndarray, angle: np.ndarray, rule: NearestRule = "closeness"
) -> np.ndarray:
    """(N,) larger is nearer under `rule` (see the module's docstring)."""
    d_t, d_r = normalised_distances(grid, dp, angle)
    if rule == "closeness":
        return (1.0 - d_t) * (1.0 - d_r)
    if rule == "distance_product":
        return -(d_t * d_r)
    raise InvalidSetting(f"unknown nearest-sample rule {rule!r}")


def cell_closeness(grid: Grid, cells: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Closeness `(1 − d_t)(1 − d_r)` (N,) in [0, 1] of poses T (N, 4, 4) to the
    centres of their cells (N, 6)."""
    return nearness(grid, *cell_offsets(grid, cells, T))


def select_nearest(keys: np.ndarray, closeness: np.ndarray) -> np.ndarray:
    """Per distinct key, the index of the sample with the highest closeness.

    Args:
        keys: (N,) int64 cell keys (`Grid.keys`).
        closeness: (N,) larger is nearer.

    Returns:
        (M,) sample indices, one per distinct key, in increasing key order; ties go
        to the earliest sample.
    """
    keys = np.asarray(keys, np.int64)
    n = keys.shape[0]
    order = np.lexsort((np.arange(n), -np.asarray(closeness, float), keys))
    sorted_keys = keys[order]
    first = np.ones(n, bool)
    first[1:] = sorted_keys[1:] != sorted_keys[:-1]
    return order[first]
