"""The ITCM as a value: grid cells of base poses seen from the TCP, with scores.

A map says, for a TCP pose at the origin of its frame, from which base poses the
telemanipulation chain reached it and how well (score in [0, 1]). Rows are cells of
`grid`, unique and sorted by `Grid.keys`; arrays are read-only.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from itcm.arrays import readonly_copy
from itcm.errors import InvalidSetting
from itcm.grid import Grid


@dataclass(frozen=True)
class MapMeta:
    """Where a map came from.

    Attributes:
        reference_height: TCP height [m] in `base_footprint` the map was built at.
        lift: the reference lift [m]: `torso_lift_joint` of base layer 0 (a lift the
            robot had; a sample recorded δ higher lies δ higher in the TCP frame,
            see `itcm.lifts`).
        robot_hash: `TiagoKinematics.model_hash` of the robot.
        sources: recordings (bag paths) read.
        n_samples: samples read; `n_kept`: samples left after the height filter.
        kind: "itcm" (recorded), or a baseline's name ("icm", "ihcm", ...).
        settings: the build settings, as a plain dict (for the file's metadata).
        centre_error: mean |offset| [m] in x, y, z of the kept samples' base
            positions from their cell centres (the thesis saw about 1 cm).
        centre_angle: mean geodesic angle [rad] between the kept samples' base
            rotations and their cell centres'.
        lift_layers: the base layers of the recorded lifts, (lift − lift_ref) / step
            rounded (0: the reference lift itself). A level cell in another layer
            holds a sample whose tilt, not its lift, moved the base up or down in
            the TCP frame; the merge leaves such cells out (`itcm.merge`).
    """

    reference_height: float = 0.41
    lift: float = 0.0
    robot_hash: str = ""
    sources: tuple[str, ...] = ()
    n_samples: int = 0
    n_kept: int = 0
    kind: str = "itcm"
    settings: dict[str, Any] = field(default_factory=dict)
    centre_error: tuple[float, float, float] = (0.0, 0.0, 0.0)
    centre_angle: float = 0.0
    lift_layers: tuple[int, ...] = (0,)

    def __post_init__(self) -> None:
        values = np.asarray(self.lift_layers, float).reshape(-1)
        whole = np.all(np.isfinite(values)) and np.all(values == np.rint(values))
        if values.size == 0 or not whole:
            raise InvalidSetting(f"map lift_layers must be integers, got {self.lift_layers}")
        object.__setattr__(self, "lift_layers", tuple(sorted({int(v) for v in values})))


@dataclass(frozen=True, eq=False)
class ItcmMap:
    """Cells of base poses in the TCP frame, and their scores.

    Attributes:
        grid: the grid of `cells`.
        cells: (M, 6) int64 cell indices (see `itcm.grid`), unique, sorted by key.
        score: (M,) combined score in [0, 1] (the mean of `manip` and `visib`; for an
            ICM, which has no visibility term, `manip` itself, `visib` being 0).
        manip: (M,) normalised penalised manipulability in [0, 1].
        visib: (M,) normalised visibility in [0, 1].
        T_tcp_base: (M, 4, 4) pose of the base in the TCP frame of the sample kept
            in each cell [m], the base taken at the reference lift `meta.lift`.
        meta: provenance.
    """

    grid: Grid
    cells: np.ndarray
    score: np.ndarray
    manip: np.ndarray
    visib: np.ndarray
    T_tcp_base: np.ndarray
    meta: MapMeta = field(default_factory=MapMeta)

    def __post_init__(self) -> None:
        cells = np.asarray(self.cells, np.int64).reshape(-1, 6)
        m = cells.shape[0]
        keys = Grid.keys(cells)
        order = np.argsort(keys, kind="stable")
        if np.any(np.diff(keys[order]) == 0):
            raise InvalidSetting("map cells must be unique")
        arrays = {"score": self.score, "manip": self.manip, "visib": self.visib}
        for name, a in arrays.items():
            if np.shape(a) != (m,):
                raise InvalidSetting(f"map {name} must have shape ({m},), got {np.shape(a)}")
            if not np.all(np.isfinite(a)):
                raise InvalidSetting(f"map {name} holds non-finite values")
        if np.shape(self.T_tcp_base) != (m, 4, 4):
            raise InvalidSetting(
                f"map T_tcp_base must be ({m}, 4, 4), got {np.shape(self.T_tcp_base)}"
            )
        object.__setattr__(self, "cells", readonly_copy(cells[order], np.int64))
        for name, a in arrays.items():
            object.__setattr__(self, name, readonly_copy(np.asarray(a)[order], np.float64))
        object.__setattr__(
            self, "T_tcp_base", readonly_copy(np.asarray(self.T_tcp_base)[order], float)
        )

    def __len__(self) -> int:
        return int(self.cells.shape[0])

    @property
    def keys(self) -> np.ndarray:
        """(M,) sorted int64 keys of the cells."""
        return Grid.keys(self.cells)

    def centres(self) -> np.ndarray:
        """(M, 4, 4) cell-centre poses of the base in the TCP frame."""
        return self.grid.centres(self.cells)

    def extent(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corner (3,) [m] of the cell centres' positions."""
        if len(self) == 0:
            return np.zeros(3), np.zeros(3)
        p = self.centres()[:, :3, 3]
        return p.min(axis=0), p.max(axis=0)
