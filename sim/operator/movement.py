"""Aimed movements as submovements: Fitts durations, minimum-jerk profiles, noisy endpoints.

Model (OPERATOR-MODELS.md): each submovement is a minimum-jerk profile
(Flash & Hogan 1985) x(τ) = x₀ + A(10τ³ − 15τ⁴ + 6τ⁵) of duration
MT = a + b·log₂(D/W + 1) (Fitts, Shannon form; D the slave distance, W the
tolerance); its endpoint misses by a spread proportional to its amplitude
(signal-dependent noise, Harris & Wolpert 1998; a coefficient of variation
`endpoint_cv`); the next correction starts a visuomotor delay after the last one
ended (Saunders & Knill 2005), until the target is within tolerance. A rotation of
the gripper (pen yaw) moves the same way, alongside.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from itcm.errors import InvalidSetting


@dataclass(frozen=True)
class MovementSettings:
    """Submovement model (a scenario's `[operator.movement]`).

    Attributes:
        fitts_a: Fitts intercept [s] (0.2–1.9 s in 3-D VR pointing, Triantafyllidis &
            Li 2022; 0.3 s: our pick for a small master).
        fitts_b: Fitts slope [s/bit] (0.3–0.7 s/bit, ibid.; through a replica master
            ≈ 2.9 bit/s → 0.35 s/bit).
        endpoint_cv: endpoint spread per metre of amplitude (a few per cent, Meyer et
            al. 1988; 0.05: our guess).
        delay: visuomotor delay before a correction [s] (120–200 ms, Saunders &
            Knill 2005).
        tolerance: target width W [m] of a fine positioning (1 cm; our guess for
            enclosing a 8-cm cup with a 10-cm opening).
        yaw_tolerance: the same for the gripper's yaw [rad] (5°; our guess).
        max_speed: fastest slave speed the operator drives [m/s] (terminal-phase
            speeds below 0.45 m/s, Triantafyllidis & Li 2022).
    """

    fitts_a: float = 0.3
    fitts_b: float = 0.35
    endpoint_cv: float = 0.05
    delay: float = 0.15
    tolerance: float = 0.01
    yaw_tolerance: float = 0.087
    max_speed: float = 0.45

    def __post_init__(self) -> None:
        if min(self.fitts_a, self.fitts_b, self.endpoint_cv, self.delay) < 0:
            raise InvalidSetting(f"movement times and noise must be ≥ 0: {self}")
        if self.tolerance <= 0 or self.yaw_tolerance <= 0 or self.max_speed <= 0:
            raise InvalidSetting(f"movement tolerances and max_speed must be > 0: {self}")


def fitts_duration(settings: MovementSettings, distance: float, width: float) -> float:
    """MT [s] = a + b·log₂(D/W + 1) for a distance D and a width W [m], no faster than
    peak speed 1.875·D/MT = `max_speed`."""
    mt = settings.fitts_a + settings.fitts_b * math.log2(distance / width + 1)
    return max(mt, 1.875 * distance / settings.max_speed)


def minimum_jerk(t: np.ndarray, t0: float, duration: float) -> np.ndarray:
    """Fraction (N,) of the way done at times `t` [s] of a profile from `t0` [s]:
    10τ³ − 15τ⁴ + 6τ⁵ with τ = (t − t0)/duration clipped to [0, 1]."""
    tau = np.clip((np.asarray(t, float) - t0) / duration, 0.0, 1.0)
    return tau**3 * (10 - 15 * tau + 6 * tau**2)


@dataclass(frozen=True)
class Submovement:
    """One minimum-jerk move of the pen from `start` to `end` (3,) [m] and yaw [rad]."""

    t0: float
    duration: float
    start: np.ndarray
    end: np.ndarray
    yaw0: float
    yaw1: float

    @property
    def t_end(self) -> float:
        return self.t0 + self.duration

    def position(self, t: np.ndarray) -> np.ndarray:
        """Pen positions (N, 3) [m] at times `t` (N,) [s]."""
        s = minimum_jerk(t, self.t0, self.duration)[:, None]
        return self.start + s * (self.end - self.start)

    def yaw(self, t: np.ndarray) -> np.ndarray:
        """Pen yaw (N,) [rad] at times `t` (N,) [s]."""
        return self.yaw0 + minimum_jerk(t, self.t0, self.duration) * (self.yaw1 - self.yaw0)


def submovement(
    settings: MovementSettings,
    t0: float,
    start: np.ndarray,
    delta: np.ndarray,
    yaw0: float,
    dyaw: float,
    scale: float,
    width: float,
    rng: np.random.Generator,
) -> Submovement:
    """Plan the submovement that aims the pen by `delta` (3,) [m] and its yaw by `dyaw`.

    The duration is Fitts' for the slave distance (`scale` · pen distance) to a
    target of width `width` [m] (the slower of translation and rotation, a rotation
    of r rad counting as r·0.1 m); the endpoint misses by a Gaussian of spread
    `endpoint_cv` × amplitude per axis (the same for the yaw).
    """
    d = float(np.linalg.norm(delta)) * scale
    duration = max(
        fitts_duration(settings, d, width),
        fitts_duration(settings, abs(dyaw) * 0.1, settings.yaw_tolerance * 0.1),
    )
    miss = settings.endpoint_cv * float(np.linalg.norm(delta)) * rng.standard_normal(3)
    yaw_miss = settings.endpoint_cv * abs(dyaw) * rng.standard_normal()
    start = np.asarray(start, float)
    return Submovement(t0, duration, start, start + delta + miss, yaw0, yaw0 + dyaw + yaw_miss)
