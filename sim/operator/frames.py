"""Frame mismatch: the operator sees the camera's frame, the master moves in `base_footprint`.

Model: a displacement the operator wants, judged in the image, is turned into a
pen direction by an imperfect mental rotation about the vertical through the yaw
ψ between the camera's view and the base. The operator rotates by
ψ̂ = c·ψ + ε, with c its rotation compensation (≤ 1: under-rotation) and ε a
direction error of spread `direction_sd`·g(ψ); rotating costs `seconds_per_rad`·g(ψ)·c
of thinking before each movement. g(ψ) = sin(k·|ψ|)/k with k = 0.75 is ≈ |ψ| for
small angles (Shepard & Metzler's linear growth, the secant rule's rise below
65°), peaks at 120° (the published worst between 90° and 135°, Cunningham 1989)
and falls toward 180°.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from itcm.errors import InvalidSetting

SHAPE = 0.75
"""k of g(ψ) = sin(k·|ψ|)/k: the peak at π/(2k) = 120° (Cunningham 1989: worst 90°–135°)."""


@dataclass(frozen=True)
class FrameSettings:
    """Mental-rotation model (a scenario's `[operator.frames]`).

    Attributes:
        enabled: off: the operator maps image directions onto the pen perfectly and
            at no cost (the ablation).
        seconds_per_rad: thinking time per radian of rotation [s/rad] (21 ms/deg,
            Shepard & Metzler 1971 regression, OPERATOR-MODELS.md).
        compensation: fraction c of the yaw the operator rotates by (0.8: our
            guess; drawn per participant).
        direction_sd: spread of the direction error per radian of g(ψ) [rad/rad]
            (0.15: our guess).
    """

    enabled: bool = True
    seconds_per_rad: float = 1.203
    compensation: float = 0.8
    direction_sd: float = 0.15

    def __post_init__(self) -> None:
        if self.seconds_per_rad < 0 or self.direction_sd < 0 or not 0 <= self.compensation <= 1:
            raise InvalidSetting(f"frame mismatch: rates ≥ 0, compensation in [0, 1]: {self}")


def view_yaw(T_base_cam: np.ndarray) -> float:
    """Yaw ψ [rad] of the camera's view in `base_footprint`: the heading of its optical
    axis (z) projected on the floor (the image's "forward")."""
    z = T_base_cam[:3, 2]
    return math.atan2(z[1], z[0])


def difficulty(psi: float) -> float:
    """g(ψ) [rad]: the rotation's effective size (see the module docstring)."""
    return math.sin(SHAPE * min(abs(psi), math.pi)) / SHAPE


def rotate_z(angle: float, v: np.ndarray) -> np.ndarray:
    """`v` (..., 3) rotated about z by `angle` [rad]."""
    c, s = math.cos(angle), math.sin(angle)
    out = np.array(v, float)
    out[..., 0] = c * v[..., 0] - s * v[..., 1]
    out[..., 1] = s * v[..., 0] + c * v[..., 1]
    return out


def mental_rotation(
    settings: FrameSettings, psi: float, d_base: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, float]:
    """The pen direction the operator produces for a wanted displacement.

    Args:
        psi: view yaw [rad] in `base_footprint` (`view_yaw`).
        d_base: (3,) wanted displacement [m] as seen, in `base_footprint` (the image
            direction it corresponds to is `rotate_z(-psi, d_base)`).

    Returns:
        The commanded displacement (3,) in the master frame (= `base_footprint`
        directions) and the thinking time [s].
    """
    if not settings.enabled:
        return np.array(d_base, float), 0.0
    g = difficulty(psi)
    turned = settings.compensation * psi + settings.direction_sd * g * rng.standard_normal()
    d_view = rotate_z(-psi, d_base)
    return rotate_z(turned, d_view), settings.seconds_per_rad * g * settings.compensation
