"""Hand-made ITCMs for tests: level base cells on the map grid, with given scores."""

from __future__ import annotations

import itertools
import math

import numpy as np

from itcm.grid import Grid
from itcm.map import ItcmMap, MapMeta

GRID = Grid(step=0.05, rot_step=math.pi / 8, z_origin=-0.41)  # as the builder: layer 0


def level_map(cells, score, lift: float = 0.10, robot_hash: str = "") -> ItcmMap:
    """A map of `cells` (M, 6) scored `score` (M,) (also as manip and visib), each
    kept sample at its cell centre."""
    cells = np.asarray(cells, np.int64).reshape(-1, 6)
    score = np.asarray(score, float)
    meta = MapMeta(reference_height=0.41, lift=lift, robot_hash=robot_hash)
    return ItcmMap(GRID, cells, score, score, score, GRID.centres(cells), meta)


def ring_cells(half: int = 15) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Level base cells 0.45–0.70 m from the TCP, facing it within ±45°.

    Returns cells (M, 6), their distance r (M,) [m] and facing offset (M,) [rad].
    """
    cells, r, off = [], [], []
    for ix, iy, iyaw in itertools.product(
        range(-half, half + 1), range(-half, half + 1), range(16)
    ):
        d = math.hypot(ix, iy) * GRID.step
        o = math.remainder(iyaw * GRID.rot_step - math.atan2(-iy, -ix), 2 * math.pi)
        if 0.45 <= d <= 0.70 and abs(o) <= math.pi / 4 + 1e-9:
            cells.append([ix, iy, 0, 0, 0, iyaw])
            r.append(d)
            off.append(o)
    return np.array(cells), np.array(r), np.array(off)
