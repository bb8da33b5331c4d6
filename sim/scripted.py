"""A scripted operator: holds the pen still at each phase's pose, through the master.

A phase is a slave goal, a duration and the gripper button. The operator inverts
the master's static mapping (`sim.master`: p_goal = slave_origin + scale · p_pen,
R_goal = R_pen) to find the pen pose of each goal and holds it, coupled, for the
phase; the master then maps it back (clamped to its workspace and yaw range), so the
master-side signals of a scripted trial exist like those of any other operator.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from itcm.errors import InvalidSetting
from itcm.grid import rpy_from_matrix
from sim.master import MasterSettings, PenSamples
from sim.teleop import Percept


@dataclass(frozen=True)
class Phase:
    """A move of the scripted operator: goal `T_base_goal` (4, 4) of the controlled frame
    in `base_footprint`, its duration [s], and whether the gripper button is held."""

    name: str
    T_base_goal: np.ndarray
    seconds: float
    grip: bool


class ScriptedOperator:
    """Plays `phases` one after the other from the loop's time `start` [s].

    Args:
        phases: the moves, in order.
        master: the device whose mapping the pen poses are computed for (its filter
            must be off for goals off the filter's plane).
        update_hz: operator updates per second [Hz] (a still pen needs few).
        start: loop time [s] at which the first phase begins.
    """

    def __init__(
        self,
        phases: Sequence[Phase],
        master: MasterSettings,
        update_hz: float = 10.0,
        start: float = 0.0,
    ) -> None:
        if not phases:
            raise InvalidSetting("a scripted operator needs at least one phase")
        if not update_hz > 0:
            raise InvalidSetting(f"scripted operator update_hz must be > 0, got {update_hz}")
        self.phases, self.update_hz = tuple(phases), float(update_hz)
        self.start = float(start)
        self._ends = self.start + np.cumsum([p.seconds for p in self.phases])
        self._sample = 1.0 / master.rate_hz  # [s]
        T = np.stack([p.T_base_goal for p in self.phases])
        self._position = (T[:, :3, 3] - np.asarray(master.slave_origin)) / master.scale
        self._rpy = rpy_from_matrix(T[:, :3, :3])
        self._grip = np.array([p.grip for p in self.phases])
        self._finished = False

    @property
    def duration(self) -> float:
        """Length of the whole script [s]."""
        return float(self._ends[-1] - self.start)

    def phase_at(self, t: np.ndarray) -> np.ndarray:
        """Index (N,) of the phase running at times t (N,) [s] (the last after the end)."""
        # half a sample of slack: a sample on a phase's end belongs to the next phase
        i = np.searchsorted(self._ends, np.asarray(t) + self._sample / 2, side="right")
        return np.minimum(i, len(self.phases) - 1)

    def act(self, percept: Percept, t: np.ndarray) -> PenSamples:
        """The pen held at the running phase's pose, coupled, at times t (N,) [s]."""
        i = self.phase_at(t)
        self._finished = bool(t[-1] + 1.5 * self._sample >= self._ends[-1])  # next: past it
        return PenSamples(
            t=np.asarray(t, float),
            position=self._position[i],
            rpy=self._rpy[i],
            coupled=np.ones(len(i), bool),
            gripper=self._grip[i],
        )

    @property
    def finished(self) -> bool:
        """The last phase has been handed out."""
        return self._finished
