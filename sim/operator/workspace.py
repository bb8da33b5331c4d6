"""The pen's workspace: the operator keeps the pen inside the device's reach.

Model: the Touch-class volume of `sim.master.MasterSettings.workspace`. A planned
pen move that would leave it (less a `margin`) stops at its edge. Re-centring by
a clutch (uncouple, move back, re-couple) needs a master that keeps the slave's
offset across a clutch; `sim.master.MasterDevice` maps the pen absolutely (the
same pen pose, the same goal), so there a target beyond the edge stays out of the
operator's reach, and the operator counts the edge hits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from itcm.errors import InvalidSetting


@dataclass(frozen=True)
class WorkspaceSettings:
    """Pen-workspace model (a scenario's `[operator.workspace]`).

    Attributes:
        margin: distance [m] kept from the device's edge (5 mm: our guess).
    """

    margin: float = 0.005

    def __post_init__(self) -> None:
        if self.margin < 0:
            raise InvalidSetting(f"workspace margin must be ≥ 0, got {self.margin}")


def limit_move(
    settings: WorkspaceSettings, half: np.ndarray, start: np.ndarray, delta: np.ndarray
) -> tuple[np.ndarray, bool]:
    """The part of a pen move `delta` (3,) [m] from `start` (3,) that stays inside the box
    ±(`half` (3,) − margin) [m] (the move is shortened along its direction), and
    whether it was cut at the edge."""
    inner = np.maximum(np.asarray(half) - settings.margin, 0.0)
    end = start + delta
    if np.all(np.abs(end) <= inner + 1e-12):
        return np.asarray(delta, float), False
    with np.errstate(divide="ignore", invalid="ignore"):
        room = np.where(
            delta > 0,
            (inner - start) / delta,
            np.where(delta < 0, (-inner - start) / delta, np.inf),
        )
    fraction = float(np.clip(np.min(room), 0.0, 1.0))
    return fraction * np.asarray(delta, float), True
