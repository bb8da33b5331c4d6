"""Scripted sweeps of the pen's workspace: what an operator does while recording.

A sweep is a function of time `pen(t) -> PenSamples`, defined over the whole
recording so that shards (time slices run in separate processes) see one
continuous schedule. Two strategies:

- `raster`: boustrophedon lines across the workspace width, the line spacing one
  map cell in slave metres; the yaw swings sinusoidally through its range while
  the pen moves, slow enough that every cell along a line sees every yaw bin.
  Later passes shift the lines by a fraction of the spacing (golden ratio) so
  repeated passes fill between earlier ones; without the recording filter the
  passes also step through heights.
- `random`: random waypoints (seeded) in the workspace and the yaw range, reached
  with minimum-jerk profiles at random speeds, with short dwells: an operator
  exploring freely.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from itcm.errors import InvalidSetting
from sim.master import MasterSettings, PenSamples
from sim.teleop import Percept

_GOLDEN = (math.sqrt(5) - 1) / 2


@dataclass(frozen=True)
class SweepSettings:
    """Sweep strategy and pace, in slave units (metres at the TCP) where named so.

    Attributes:
        strategy: "raster" or "random".
        line_spacing: raster line spacing at the slave [m] (one map cell).
        speed: pen speed mapped to the slave [m/s].
        yaw_period: period of the raster's yaw swing [s].
        yaw_span: fraction of the pen's yaw range swept (0–1].
        dwell: random sweep's pause at each waypoint [s].
        seed: random seed of the random sweep (and the raster's pass offsets).
    """

    strategy: Literal["raster", "random"] = "raster"
    line_spacing: float = 0.05
    speed: float = 0.03
    yaw_period: float = 3.0
    yaw_span: float = 1.0
    dwell: float = 0.3
    seed: int = 0

    def __post_init__(self) -> None:
        if self.line_spacing <= 0 or self.speed <= 0 or self.yaw_period <= 0:
            raise InvalidSetting(f"sweep spacing, speed and yaw period must be > 0: {self}")
        if not 0 < self.yaw_span <= 1:
            raise InvalidSetting(f"sweep yaw_span must be in (0, 1], got {self.yaw_span}")


class Sweep:
    """A pen trajectory over [0, duration] s.

    Args:
        master: the device (workspace, yaw range, scale).
        settings: strategy and pace.
        duration: length of the whole recording [s].
    """

    def __init__(self, master: MasterSettings, settings: SweepSettings, duration: float) -> None:
        if duration <= 0:
            raise InvalidSetting(f"sweep duration must be > 0 s, got {duration}")
        self.master, self.settings, self.duration = master, settings, float(duration)
        rng = np.random.default_rng(settings.seed)
        if settings.strategy == "raster":
            self._knots_t, self._knots_p = self._raster_path(rng)
        else:
            self._knots_t, self._knots_p, self._yaw_knots = self._random_path(rng)
        self._yaw_phase = rng.uniform(0, 2 * math.pi)

    # -- paths ---------------------------------------------------------------
    def _raster_path(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Knot times (K,) and pen positions (K, 3) of boustrophedon passes."""
        m, s = self.master, self.settings
        h = m.half_workspace
        spacing = s.line_spacing / m.scale
        speed = s.speed / m.scale
        n_lines = max(1, math.floor(2 * h[0] / spacing) + 1)
        points, t, k = [], 0.0, 0
        last = None
        while t <= self.duration:
            offset = (k * _GOLDEN) % 1.0 * spacing
            z = 0.0 if m.filter else -h[2] + (k * _GOLDEN % 1.0) * 2 * h[2]
            xs = np.clip(-h[0] + offset + spacing * np.arange(n_lines), -h[0], h[0])
            for i, x in enumerate(xs):
                ys = (-h[1], h[1]) if (i + k) % 2 == 0 else (h[1], -h[1])
                for y in ys:
                    p = np.array([x, y, z])
                    if last is not None:
                        t += float(np.linalg.norm(p - last)) / speed
                    points.append((t, p))
                    last = p
            k += 1
        times = np.array([pt[0] for pt in points])
        return times, np.array([pt[1] for pt in points])

    def _random_path(self, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
        """Waypoint times (K,), positions (K, 3) and yaws (K,) of a random exploration."""
        m, s = self.master, self.settings
        h = m.half_workspace
        lo, hi = self._yaw_range()
        t, times, positions, yaws = 0.0, [0.0], [np.zeros(3)], [0.0]
        while t <= self.duration:
            p = rng.uniform(-h, h)
            if m.filter:
                p[2] = 0.0
            yaw = rng.uniform(lo, hi)
            dist = float(np.linalg.norm(p - positions[-1])) * m.scale
            move = max(dist / (s.speed * rng.uniform(0.5, 2.0)), abs(yaw - yaws[-1]) / 1.0, 0.2)
            t += move
            times.append(t)
            positions.append(p)
            yaws.append(yaw)
            t += s.dwell
            times.append(t)
            positions.append(p)
            yaws.append(yaw)
        return np.array(times), np.array(positions), np.array(yaws)

    def _yaw_range(self) -> tuple[float, float]:
        lo, hi = self.master.yaw_limits
        mid, half = (lo + hi) / 2, (hi - lo) / 2 * self.settings.yaw_span * 0.98
        return mid - half, mid + half

    # -- evaluation ----------------------------------------------------------
    def pen(self, t: np.ndarray) -> PenSamples:
        """Pen signals at times t (N,) [s]; coupled throughout, gripper open."""
        t = np.asarray(t, float)
        if self.settings.strategy == "raster":
            position = np.stack(
                [np.interp(t, self._knots_t, self._knots_p[:, i]) for i in range(3)], axis=1
            )
            lo, hi = self._yaw_range()
            w = 2 * math.pi / self.settings.yaw_period
            yaw = (lo + hi) / 2 + (hi - lo) / 2 * np.sin(w * t + self._yaw_phase)
        else:
            position, yaw = self._min_jerk(t)
        rpy = np.zeros((t.shape[0], 3))
        rpy[:, 2] = yaw
        ones = np.ones(t.shape[0], bool)
        return PenSamples(t=t, position=position, rpy=rpy, coupled=ones, gripper=~ones)

    def _min_jerk(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Minimum-jerk blend between consecutive waypoints (vectorised over t)."""
        knots = self._knots_t
        i = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, len(knots) - 2)
        span = np.maximum(knots[i + 1] - knots[i], 1e-9)
        tau = np.clip((t - knots[i]) / span, 0.0, 1.0)
        blend = tau**3 * (10 - 15 * tau + 6 * tau**2)
        p = self._knots_p[i] + blend[:, None] * (self._knots_p[i + 1] - self._knots_p[i])
        yaw = self._yaw_knots[i] + blend * (self._yaw_knots[i + 1] - self._yaw_knots[i])
        return p, yaw


class SweepOperator:
    """The sweep as a loop `Operator`: blind, it plays the schedule whatever it perceives.

    Args:
        sweep: the schedule.
        update_hz: how often the loop asks for the next window [Hz]; 1 Hz, one second
            of pen samples at a time (how the recorder always evaluated the sweep).
    """

    def __init__(self, sweep: Sweep, update_hz: float = 1.0) -> None:
        if not update_hz > 0:
            raise InvalidSetting(f"sweep operator update_hz must be > 0, got {update_hz}")
        self.sweep, self.update_hz = sweep, float(update_hz)
        self._finished = False

    def act(self, percept: Percept, t: np.ndarray) -> PenSamples:
        """The schedule's pen samples at times t (N,) [s]."""
        self._finished = bool(t[-1] >= self.sweep.duration)
        return self.sweep.pen(t)

    @property
    def finished(self) -> bool:
        """The schedule's end has been played."""
        return self._finished
