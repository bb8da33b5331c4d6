"""Sets of task-frame base cells with a score each, and the merge's set algebra.

A task-frame base cell is four integers (ix, iy, iyaw, ilift) (see `itcm.merge`). Sets
are sorted int64 keys (`task_keys`) with a score each (`CellScores`); ∩ keeps the
common cells with the lower score, ∪ all cells with the higher (eqs. 7–9 of the
thesis). The kinematic baselines (ICM/IHCM) merge with the same operations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from itcm.arrays import readonly_copy
from itcm.errors import InvalidSetting

BITS = 15
"""Bits per index of a key; indices lie in ±(2¹⁴ − 1)."""
OFFSET = 1 << (BITS - 1)
_MASK = (1 << BITS) - 1
_WEIGHTS = np.array([1 << (3 * BITS), 1 << (2 * BITS), 1 << BITS, 1], np.int64)


def task_keys(cells: np.ndarray) -> np.ndarray:
    """One int64 per task cell (N,) from cells (N, 4) = (ix, iy, iyaw, ilift).

    The key is linear in each index (``Σ (c_i + 2¹⁴)·2^(15·(3-i))``) and orders the cells
    lexicographically, so adding a constant to a column adds a constant to every key
    and keeps a sorted key array sorted.
    """
    cells = np.asarray(cells, np.int64).reshape(-1, 4)
    if np.any(np.abs(cells) >= OFFSET):
        raise InvalidSetting(f"task cell index beyond ±{OFFSET - 1}: the task spans too many cells")
    return (cells + OFFSET) @ _WEIGHTS


def task_unkeys(keys: np.ndarray) -> np.ndarray:
    """Inverse of `task_keys`: cells (N, 4) int64."""
    keys = np.asarray(keys, np.int64).reshape(-1)
    return ((keys[:, None] >> (BITS * np.arange(3, -1, -1))) & _MASK) - OFFSET


@dataclass(frozen=True, eq=False)
class CellScores:
    """A set of task-frame base cells with a score each.

    Attributes:
        keys: (N,) int64 `task_keys` of the cells, strictly increasing.
        score: (N,) scores in [0, 1].
    """

    keys: np.ndarray
    score: np.ndarray

    def __post_init__(self) -> None:
        keys = readonly_copy(self.keys, np.int64).reshape(-1)
        score = readonly_copy(self.score, np.float64).reshape(-1)
        if keys.shape != score.shape:
            raise InvalidSetting(f"{keys.size} keys but {score.size} scores")
        if np.any(np.diff(keys) <= 0):
            raise InvalidSetting("cell keys must be strictly increasing (sorted and unique)")
        object.__setattr__(self, "keys", keys)
        object.__setattr__(self, "score", score)

    @classmethod
    def from_cells(cls, cells: np.ndarray, score: np.ndarray) -> CellScores:
        """Cells (N, 4) with scores (N,), repeated cells merged by keeping the max."""
        keys = task_keys(cells)
        return cls(*max_per_key(keys, np.asarray(score, float)))

    def __len__(self) -> int:
        return int(self.keys.size)

    @property
    def cells(self) -> np.ndarray:
        """(N, 4) int64 cells (ix, iy, iyaw, ilift)."""
        return task_unkeys(self.keys)


def max_per_key(keys: np.ndarray, score: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sorted unique keys and the max score of each, from unsorted (N,) keys and scores."""
    order = np.argsort(keys, kind="stable")
    k, s = keys[order], score[order]
    starts = np.flatnonzero(np.concatenate(([True], k[1:] != k[:-1])))
    if k.size == 0 or starts.size == k.size:
        return k, s
    return k[starts], np.maximum.reduceat(s, starts)


def intersect(*parts: CellScores) -> CellScores:
    """∩: the cells in every part, each with its lowest score (eqs. 7 and 9)."""
    if not parts:
        raise InvalidSetting("intersect needs at least one map")
    acc = parts[0]
    for p in parts[1:]:
        keys, ia, ib = np.intersect1d(acc.keys, p.keys, assume_unique=True, return_indices=True)
        acc = CellScores(keys, np.minimum(acc.score[ia], p.score[ib]))
    return acc


def union(*parts: CellScores) -> CellScores:
    """∪: the cells in any part, each with its highest score (eq. 8)."""
    if not parts:
        raise InvalidSetting("union needs at least one map")
    if len(parts) == 1:
        return parts[0]
    keys = np.concatenate([p.keys for p in parts])
    score = np.concatenate([p.score for p in parts])
    return CellScores(*max_per_key(keys, score))


def key_column(keys: np.ndarray, column: int) -> np.ndarray:
    """(N,) int64 index `column` (0: ix, 1: iy, 2: iyaw, 3: ilift) of cells given by keys (N,)."""
    return ((np.asarray(keys, np.int64) >> (BITS * (3 - column))) & _MASK) - OFFSET
