"""Touch: what the operator feels of the slave's contacts through the pen.

Model: the thesis' master rendered forces, no torques. The operator notices a
contact when the rendered force exceeds a threshold (a few newtons at the slave,
scaled); it uses it as the thesis' participants did: feeling the table when
lowering the cup (stop lowering, release), and noticing a push on the cup while
the gripper is open (stop and back off).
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
        back_off: distance [m] at the slave the operator backs off after a push.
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
