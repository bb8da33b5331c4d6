"""The pen's workspace: the operator keeps the pen inside the device's reach.

Model: the Touch-class volume of `sim.master.MasterSettings.workspace`. A planned
pen move that would leave it (less a `margin`) stops at its edge. With the master's
`indexing` on (a clutch that re-indexes, `sim.master`), the operator then clutches:
at the edge it releases the coupling button, moves the pen back toward the centre
(`recentre`) while the slave holds, presses the button again and goes on, each
stroke and each re-centring a submovement and each button change `press` seconds.
With the static map (the default, SPEC.md §2: the same pen pose, the same goal) a
clutch cannot re-centre, a target beyond the edge stays out of the operator's
reach, and the operator counts the edge hits.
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
        press: time [s] to release or to press the coupling button in a clutch (0.1 s:
            the keystroke-level model's press or release of a mouse button, Kieras
            2001 after Card, Moran & Newell 1983; our guess for the pen's button:
            OPERATOR-MODELS.md gives no figure).
    """

    margin: float = 0.005
    press: float = 0.1

    def __post_init__(self) -> None:
        if self.margin < 0 or self.press < 0:
            raise InvalidSetting(f"workspace margin and press must be ≥ 0: {self}")


def recentre(settings: WorkspaceSettings, half: np.ndarray, rest: np.ndarray) -> np.ndarray:
    """Where (3,) [m] the operator moves the pen, uncoupled, for the `rest` (3,) [m] of a
    pen move cut at the edge: to where that rest is centred on the workspace's centre,
    −rest/2, held inside the box ±(`half` (3,) − margin) [m] (a rest longer than the
    box then needs another stroke)."""
    inner = np.maximum(np.asarray(half) - settings.margin, 0.0)
    return np.clip(-0.5 * np.asarray(rest, float), -inner, inner)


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
