"""Per-sample scores of the ITCM (SPEC §3.3–3.6), vectorised over N samples.

- `manipulability`: Yoshikawa's inverse condition number `w = σ_min / σ_max` of the
  6×7 arm Jacobian, in [0, 1] (0 at a singularity, 1 for an isotropic Jacobian).
- `joint_limit_penalty`: Tsai's `P = 1 − exp(−k · Π_i (θ_i − lb_i)(ub_i − θ_i)/(ub_i − lb_i)²)`,
  0 at a joint limit and ≈ 1 away from them; the map uses `w_c = w · P`.
- `visibility`: how well the head camera sees the TCP from its rest pose, in
  [0, 1], from the yaw and pitch of the camera→TCP direction (`ViewCone`).
- `minmax`: normalisation over a map to [0, 1] (a constant score is kept as it is).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from itcm.errors import InvalidSetting


def manipulability(J: np.ndarray) -> np.ndarray:
    """Inverse condition numbers `σ_min / σ_max` (N,) of Jacobians J (N, 6, 7).

    The linear rows [m/rad] and angular rows [rad/rad] are used as they are (the
    thesis does not weight them). A zero Jacobian scores 0.
    """
    J = np.asarray(J, float)
    if J.ndim != 3:
        raise InvalidSetting(f"Jacobians must be (N, rows, cols), got {J.shape}")
    s = np.linalg.svd(J, compute_uv=False)  # (N, min(rows, cols)), descending
    s_max = s[:, 0]
    s_min = s[:, -1]
    return np.divide(s_min, s_max, out=np.zeros_like(s_max), where=s_max > 0)


def joint_limit_penalty(
    q: np.ndarray, lower: np.ndarray, upper: np.ndarray, k: float = 1e6
) -> np.ndarray:
    """Tsai's joint-limit penalty P (N,) in [0, 1] of joint vectors q (N, n).

    Args:
        q: (N, n) joint values [rad]; `lower`, `upper`: (n,) limits [rad].
        k: gain; each factor of the product is at most 1/4, so with 7 joints the
            product is at most 4⁻⁷ ≈ 6.1e-5 and `k = 1e6` gives P ≈ 1 mid-range.

    Returns:
        1 − exp(−k · Π_i (q_i − lb_i)(ub_i − q_i)/(ub_i − lb_i)²); 0 when any joint
        is at or beyond a limit (its factor is ≤ 0; with an even number of joints
        past their limits the product alone would be positive again).
    """
    q = np.atleast_2d(np.asarray(q, float))
    lower = np.asarray(lower, float)
    upper = np.asarray(upper, float)
    if np.any(upper <= lower):
        raise InvalidSetting(f"joint limits must have upper > lower, got {lower} and {upper}")
    factors = (q - lower) * (upper - q) / (upper - lower) ** 2
    prod = np.where(np.all(factors > 0.0, axis=1), np.prod(factors, axis=1), 0.0)
    return 1.0 - np.exp(-k * prod)


@dataclass(frozen=True)
class ViewCone:
    """Bounds and goal of the camera→TCP direction, geometric angles [rad].

    Yaw is about the shoulder frame's z axis (> 0 to the left), pitch is the
    elevation (< 0 below the horizontal). The visibility of a direction is 1 at
    the goal and falls linearly to `1 − |lb − goal|/|ub − goal|` at the lower
    bound and 0 at the upper bound; outside the bounds it is 0.
    """

    yaw_lower: float
    yaw_upper: float
    pitch_lower: float
    pitch_upper: float
    yaw_goal: float = 0.0
    pitch_goal: float = -math.pi / 4

    def __post_init__(self) -> None:
        for name, lb, ub, goal in (
            ("yaw", self.yaw_lower, self.yaw_upper, self.yaw_goal),
            ("pitch", self.pitch_lower, self.pitch_upper, self.pitch_goal),
        ):
            if not lb <= goal < ub:
                raise InvalidSetting(
                    f"view cone {name}: need lower ≤ goal < upper, got {lb}, {goal}, {ub} rad"
                )

    @classmethod
    def from_head(
        cls,
        head_lower: np.ndarray,
        head_upper: np.ndarray,
        fov_horizontal: float,
        fov_vertical: float,
        yaw_goal: float = 0.0,
        pitch_goal: float = -math.pi / 4,
        signs: tuple[float, float] = (1.0, 1.0),
    ) -> ViewCone:
        """The cone the head can see: its joint limits widened by half the field of view.

        Args:
            head_lower, head_upper: (2,) limits [rad] of (pan, tilt).
            fov_horizontal, fov_vertical: the camera's full field of view [rad].
            signs: +1 if a positive pan (tilt) joint value turns the view to a
                larger yaw (pitch), −1 if the model's axis points the other way.
        """
        ranges = []
        for i, half in ((0, fov_horizontal / 2), (1, fov_vertical / 2)):
            a, b = sorted((signs[i] * float(head_lower[i]), signs[i] * float(head_upper[i])))
            ranges.append((a - half, b + half))
        (yl, yu), (pl, pu) = ranges
        return cls(yl, yu, pl, pu, yaw_goal, pitch_goal)


def direction_angles(p_tcp_sh: np.ndarray, p_cam_sh: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Yaw and pitch (N,) [rad] of the direction from the camera to the TCP.

    Args:
        p_tcp_sh: (N, 3) TCP positions in the shoulder frame [m].
        p_cam_sh: (3,) camera position in the shoulder frame [m].

    Returns:
        yaw = atan2(d_y, d_x), pitch = atan(d_z / √(d_x² + d_y²)) with d = p_tcp − p_cam.
    """
    d = np.atleast_2d(np.asarray(p_tcp_sh, float)) - np.asarray(p_cam_sh, float)
    yaw = np.arctan2(d[:, 1], d[:, 0])
    pitch = np.arctan2(d[:, 2], np.hypot(d[:, 0], d[:, 1]))
    return yaw, pitch


def _part(a: np.ndarray, lower: float, upper: float, goal: float) -> np.ndarray:
    s = 1.0 - np.abs((a - goal) / (upper - goal))
    return np.where((a >= lower) & (a <= upper), np.maximum(s, 0.0), 0.0)


def visibility(p_tcp_sh: np.ndarray, p_cam_sh: np.ndarray, cone: ViewCone) -> np.ndarray:
    """Visibility (N,) in [0, 1] of TCP positions from the head camera (SPEC §3.5).

    Args:
        p_tcp_sh: (N, 3) TCP positions in the shoulder frame [m].
        p_cam_sh: (3,) camera position in the shoulder frame at head joints 0 [m].
        cone: bounds and goal of the direction angles.

    Returns:
        (s_yaw + s_pitch) / 2 with s = max(0, 1 − |(a − goal)/(ub − goal)|) inside
        [lb, ub] and 0 outside, for a = yaw and a = pitch.
    """
    yaw, pitch = direction_angles(p_tcp_sh, p_cam_sh)
    s_yaw = _part(yaw, cone.yaw_lower, cone.yaw_upper, cone.yaw_goal)
    s_pitch = _part(pitch, cone.pitch_lower, cone.pitch_upper, cone.pitch_goal)
    return 0.5 * (s_yaw + s_pitch)


def minmax(x: np.ndarray) -> np.ndarray:
    """Min–max normalisation (N,) of a score x (N,) in [0, 1] to [0, 1].

    A constant array (including a single value) has no range to stretch; it is
    kept as it is (clipped to [0, 1]), since both scores it is applied to already
    lie in [0, 1]: an all-zero visibility stays 0 and adds nothing to the
    combined score, rather than becoming a perfect 1. An empty array stays empty.
    """
    x = np.asarray(x, float)
    if x.size == 0:
        return x.copy()
    lo, hi = float(np.min(x)), float(np.max(x))
    if hi - lo <= 0.0:
        return np.clip(x, 0.0, 1.0)
    return (x - lo) / (hi - lo)
