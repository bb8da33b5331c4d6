"""Touch: what the operator feels of the slave's contacts through the pen.

Model: the thesis' master rendered forces, no torques. The operator notices a
contact when the rendered force exceeds a threshold (a few newtons at the slave,
scaled); it uses it as the thesis' participants did: feeling the table when
lowering the cup (stop lowering, release), and noticing a push on the cup while
the gripper is open: it backs off along the approach and, when the push comes
from the side (a finger on the cup), shifts the gripper the way it was pushed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from itcm.errors import InvalidSetting


@dataclass(frozen=True)
class TouchSettings:
    """Touch model (a scenario's `[operator.touch]`).

    Attributes:
        threshold: force at the pen [N] the operator notices (0.5 N; our guess, a
            few times the Touch's ≈ 0.1 N resolution felt through a hand-held pen).
        back_off: distance [m] at the slave the operator backs off after a push
            (0.03: our guess); the sideways shift is half of it.
    """

    threshold: float = 0.5
    back_off: float = 0.03

    def __post_init__(self) -> None:
        if self.threshold <= 0 or self.back_off < 0:
            raise InvalidSetting(f"touch threshold must be > 0, back_off ≥ 0: {self}")


def felt(settings: TouchSettings, force_m: np.ndarray) -> bool:
    """Does the operator notice the pen force `force_m` (3,) [N] in the master frame?"""
    return bool(np.linalg.norm(force_m) > settings.threshold)


def pushed_down(settings: TouchSettings, force_m: np.ndarray) -> bool:
    """Is the felt force mostly upward (the held cup or gripper resting on the table)?"""
    return felt(settings, force_m) and float(force_m[2]) > 0.7 * float(np.linalg.norm(force_m))


def pressed_down(settings: TouchSettings, force_m: np.ndarray) -> bool:
    """Is the felt force mostly downward (the gripper caught under the table's edge)?"""
    return felt(settings, force_m) and float(-force_m[2]) > 0.5 * float(np.linalg.norm(force_m))


def back_off(settings: TouchSettings, force_m: np.ndarray, a: np.ndarray) -> np.ndarray:
    """The slave move (3,) [m] after a felt push `force_m` (3,) while approaching along
    the level unit direction `a` (3,): back by `back_off`, and sideways by half of it
    along the push's level part across `a` when that part is over a fifth of the push."""
    side = np.array([force_m[0], force_m[1], 0.0])
    side -= (side @ a) * a
    move = -settings.back_off * np.asarray(a, float)
    n = float(np.linalg.norm(side))
    if n > 0.2 * float(np.linalg.norm(force_m)):
        move += 0.5 * settings.back_off * side / n
    return move


def palm_contact(settings: TouchSettings, force_m: np.ndarray, a: np.ndarray, ratio: float) -> bool:
    """Is a felt push `force_m` (3,) [N] the palm against the cup: mostly level (its part
    back against the level unit approach `a` (3,) over half of it) and straight back
    (its level part across `a` below `ratio` of the part back)?"""
    if not felt(settings, force_m):
        return False
    level = np.array([force_m[0], force_m[1], 0.0])
    back = -float(level @ a)
    across = float(np.linalg.norm(level + back * np.asarray(a, float)))
    return back > 0.5 * float(np.linalg.norm(force_m)) and across < ratio * back
