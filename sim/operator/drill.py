"""A fixed reach, drilled: the mental rotation and the submovements alone.

The pen drives the TCP exactly (an ideal slave) and the operator sees the error to
the target exactly, through a camera whose view is yawed by ψ from the base: what
is left is the frame mismatch and the motor model, so a reach's time and path can
be compared across camera yaws (the frame-mismatch check of issue 9).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.operator.frames import FrameSettings, mental_rotation
from sim.operator.movement import MovementSettings, submovement


@dataclass(frozen=True)
class ReachResult:
    """One drilled reach: time [s], TCP path length [m], submovements, reached or not."""

    seconds: float
    path: float
    submovements: int
    reached: bool


def drill_reach(
    frames: FrameSettings,
    movement: MovementSettings,
    psi: float,
    target: np.ndarray,
    rng: np.random.Generator,
    scale: float = 8.0,
    max_submovements: int = 50,
) -> ReachResult:
    """Reach from the origin to `target` (3,) [m] (slave, `base_footprint`) with the
    camera's view yawed by `psi` [rad]; each submovement costs its thinking time, its
    duration and the visuomotor delay; the path is the sum of straight submovements
    (minimum-jerk moves are straight)."""
    p = np.zeros(3)
    seconds = path = 0.0
    for k in range(max_submovements):
        err = np.asarray(target, float) - p
        if np.linalg.norm(err) <= movement.tolerance:
            return ReachResult(seconds, path, k, True)
        d, think = mental_rotation(frames, psi, err, rng)
        sub = submovement(
            movement, 0.0, p / scale, d / scale, 0.0, 0.0, scale, movement.tolerance, rng
        )
        step = (sub.end - sub.start) * scale
        path += float(np.linalg.norm(step))
        p = p + step
        seconds += think + sub.duration + movement.delay
    return ReachResult(seconds, path, max_submovements, False)
