"""The virtual master: a Geomagic-Touch-class pen, its scaled mapping, clutch and log.

Frames: the pen pose `T_m_pen` is in the master's base frame `m` (x toward the
operator's front, y to the left, z up; origin at the centre of the usable
workspace). By default the mapping onto the slave goal in `base_footprint` is
static (SPEC.md §2: the same pen pose always gives the same goal):

    p_goal = slave_origin + scale · p_pen,     R_goal = R_pen,

so the pen at the workspace centre and level commands the TCP at `slave_origin`,
level and pointing forward. With the recording filter on (the thesis' proof of
concept) the goal height is fixed at `filter_height`, roll and pitch at 0, and only
yaw follows the pen.

With `indexing` on, the coupling button is a clutch that re-indexes:

    p_goal = slave_origin + offset + scale · p_pen,

`offset` (3,) [m] starting at 0 (the first coupling maps as the static map does) and
set at every later coupling to the held goal's position less the static map's, so
the goal does not jump: uncouple, move the pen back, re-couple, and the slave goes
on from where it held. The orientation stays absolute (R_goal = R_pen).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from itcm.errors import InvalidSetting
from itcm.grid import matrix_from_rpy


@dataclass(frozen=True)
class MasterSettings:
    """Pen device and mapping.

    Attributes:
        workspace: usable pen workspace (depth x, width y, height z) [m]; the Touch's
            160 W × 120 H × 70 D mm.
        yaw_limits: pen yaw range [rad] the gimbal allows.
        rate_hz: sampling rate of the master's own signals [Hz].
        scale: position scale pen → slave (slave metres per pen metre): 13 maps the
            pen's 70 × 160 mm onto 0.91 × 2.08 m, the level-gripper region at 0.41 m
            (x −0.125…0.9 m, y ±0.8 m by IK, `benchmarks/reach.py`).
        slave_origin: goal position [m] in `base_footprint` of the workspace centre:
            in front of the shoulder (y 0.014 m), both sides of it.
        filter: apply the recording filter (fixed height, roll = pitch = 0).
        filter_height: goal TCP height [m] in `base_footprint` under the filter.
        indexing: the coupling button re-indexes the position at every coupling after
            the first (see the module's docstring); off, the static map of SPEC.md §2.
            The thesis' device has a coupling button (SPEC.md §2) and does not say
            whether it re-indexes; a clutch that re-indexes is ours (as the usual
            indexing of a small master over a large slave workspace).
    """

    workspace: tuple[float, float, float] = (0.070, 0.160, 0.120)
    yaw_limits: tuple[float, float] = (-2.2, 2.2)
    rate_hz: float = 1000.0
    scale: float = 13.0
    slave_origin: tuple[float, float, float] = (0.42, 0.0, 0.60)
    filter: bool = True
    filter_height: float = 0.41
    indexing: bool = False

    def __post_init__(self) -> None:
        if min(self.workspace) <= 0 or self.scale <= 0 or self.rate_hz <= 0:
            raise InvalidSetting(f"master workspace, scale and rate must be > 0: {self}")
        if not self.yaw_limits[0] < self.yaw_limits[1]:
            raise InvalidSetting(f"master yaw_limits must be increasing, got {self.yaw_limits}")

    @property
    def half_workspace(self) -> np.ndarray:
        return np.asarray(self.workspace) / 2


@dataclass(frozen=True)
class PenSamples:
    """Pen signals over time (the master's log).

    Attributes:
        t: (N,) time [s].
        position: (N, 3) pen position in the master frame [m].
        rpy: (N, 3) pen roll, pitch, yaw [rad].
        coupled: (N,) coupling (clutch) button held: the slave follows.
        gripper: (N,) gripper button held: close the gripper.
    """

    t: np.ndarray
    position: np.ndarray
    rpy: np.ndarray
    coupled: np.ndarray
    gripper: np.ndarray

    def at(self, index: slice | np.ndarray) -> PenSamples:
        """The samples at `index` (a slice or index array), as a new `PenSamples`."""
        return PenSamples(
            t=self.t[index],
            position=self.position[index],
            rpy=self.rpy[index],
            coupled=self.coupled[index],
            gripper=self.gripper[index],
        )

    def poses(self) -> np.ndarray:
        """`T_m_pen` (N, 4, 4)."""
        T = np.tile(np.eye(4), (len(self.t), 1, 1))
        T[:, :3, :3] = matrix_from_rpy(self.rpy)
        T[:, :3, 3] = self.position
        return T


@dataclass(frozen=True)
class Clutch:
    """The master's indexing state, carried from one window of pen samples to the next.

    Attributes:
        offset: (3,) slave position [m] added to the static map's goal position.
        coupled: the coupling button at the last sample.
        has_coupled: a coupled sample was seen (the first coupling does not re-index).
    """

    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    coupled: bool = False
    has_coupled: bool = False


def _held(mapped: np.ndarray, coupled: np.ndarray, hold: np.ndarray) -> np.ndarray:
    """Goals (N, 4, 4): the mapped goal (N, 4, 4) where `coupled` (N,), else the last
    coupled one before it, else `hold` (4, 4)."""
    last = np.maximum.accumulate(np.where(coupled, np.arange(len(coupled)), -1))
    return np.where((last >= 0)[:, None, None], mapped[np.maximum(last, 0)], hold)


class MasterDevice:
    """Clamps pen poses to the device's workspace and maps them to slave goals."""

    def __init__(self, settings: MasterSettings | None = None) -> None:
        self.settings = settings or MasterSettings()

    def clamp(self, position: np.ndarray, rpy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pen (N, 3) positions and (N, 3) angles held inside the device's reach."""
        h = self.settings.half_workspace
        rpy = np.array(rpy, float)
        rpy[..., 2] = np.clip(rpy[..., 2], *self.settings.yaw_limits)
        return np.clip(position, -h, h), rpy

    def goals(self, pen: PenSamples, hold: np.ndarray) -> np.ndarray:
        """Slave goals (N, 4, 4) of pen samples, with the coupling button as a clutch.

        While coupled the goal is the mapped pen pose; while uncoupled the slave holds
        the last coupled goal (or `hold` (4, 4), e.g. its current TCP pose, before the
        first coupled sample), so moving the pen uncoupled moves nothing.
        """
        return _held(self.goal(pen.position, pen.rpy), pen.coupled, hold)

    def map_window(
        self, pen: PenSamples, hold: np.ndarray, clutch: Clutch
    ) -> tuple[np.ndarray, Clutch]:
        """Slave goals (N, 4, 4) of a window of pen samples, and the clutch state after it.

        Without `indexing` these are `goals(pen, hold)` and `clutch` unchanged. With it,
        each coupling after the first sets the offset so that the goal's position there
        is the held goal's (`hold` (4, 4), the last goal before the window, or the goal
        of the sample before); the goals in between are `goals`' with the offset added.
        """
        if not self.settings.indexing:
            return self.goals(pen, hold), clutch
        mapped = self.goal(pen.position, pen.rpy)
        coupled = np.asarray(pen.coupled, bool)
        n = len(coupled)
        before = np.concatenate([[clutch.coupled], coupled[:-1]])
        couplings = np.flatnonzero(coupled & ~before)
        offset, has_coupled = np.array(clutch.offset, float), clutch.has_coupled
        out = np.empty_like(mapped)
        cuts = sorted({0, *couplings.tolist(), n})
        for a, b in itertools.pairwise(cuts):
            held = hold if a == 0 else out[a - 1]
            if coupled[a] and not before[a]:
                if has_coupled:
                    offset = held[:3, 3] - mapped[a, :3, 3]
                has_coupled = True
            segment = mapped[a:b].copy()
            segment[:, :3, 3] += offset
            out[a:b] = _held(segment, coupled[a:b], held)
        last = bool(coupled[-1]) if n else clutch.coupled
        return out, Clutch(offset, last, has_coupled)

    def goal(self, position: np.ndarray, rpy: np.ndarray) -> np.ndarray:
        """Slave goals `T_base_goal` (N, 4, 4) of pen positions (N, 3) and angles (N, 3)."""
        s = self.settings
        position, rpy = self.clamp(np.atleast_2d(position), np.atleast_2d(rpy))
        p = np.asarray(s.slave_origin) + s.scale * position
        if s.filter:
            p[:, 2] = s.filter_height
            rpy = rpy * np.array([0.0, 0.0, 1.0])
        T = np.tile(np.eye(4), (p.shape[0], 1, 1))
        T[:, :3, :3] = matrix_from_rpy(rpy)
        T[:, :3, 3] = p
        return T
