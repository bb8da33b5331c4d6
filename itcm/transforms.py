"""Pose helpers shared by the builder, the task, the merge and the scene.

`T_a_b` (4, 4) is the pose of frame b in frame a [m]; stacks are (N, 4, 4). A *floor
pose* is a rotation about the vertical and a translation in the floor plane (z = 0):
a base on the floor or a task frame. A *planar pose* is the triple (x [m], y [m],
yaw [rad]) of a floor pose.

Euler angles and geodesic angles are written out in numpy (closed forms, tested
against scipy's `Rotation`) rather than taken from scipy: importing
`scipy.spatial.transform` imports all of `scipy.spatial` (k-d trees, qhull, sparse
matrices, linalg), 0.3–1.3 s of the start of every command, a good part of the 2 s
that `itcm build` of the thesis' sweep may take (issue 8).
"""

from __future__ import annotations

import math

import numpy as np

from itcm.errors import InvalidSetting

_TOL = 1e-9


# |pitch ∓ π/2| [rad] within which roll and yaw are not separable (gimbal lock);
# scipy's `Rotation.as_euler` uses the same bound.
_GIMBAL_EPS = 1e-7


def rpy_from_matrix(R: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw (N, 3) [rad] of rotation matrices R (N, 3, 3), R = Rz·Ry·Rx.

    Roll and yaw in [-π, π], pitch in [-π/2, π/2]. At gimbal lock (pitch within
    1e-7 of ±π/2) the roll is set to 0 and the rotation about the vertical goes
    into the yaw, as scipy's `as_euler("ZYX")` does; the grid expects exactly that.
    """
    R = np.asarray(R, float).reshape(-1, 3, 3)
    pitch = np.arctan2(-R[:, 2, 0], np.hypot(R[:, 2, 1], R[:, 2, 2]))
    roll = np.arctan2(R[:, 2, 1], R[:, 2, 2])
    yaw = np.arctan2(R[:, 1, 0], R[:, 0, 0])
    locked = np.abs(np.abs(pitch) - math.pi / 2) <= _GIMBAL_EPS
    if locked.any():  # R = Rz(yaw ∓ roll)·Ry(±π/2): its second column is (−sin, cos, 0)
        roll[locked] = 0.0
        yaw[locked] = np.arctan2(-R[locked, 0, 1], R[locked, 1, 1])
    return np.stack([roll, pitch, yaw], axis=1)


def matrix_from_rpy(rpy: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3) from roll, pitch, yaw (N, 3) [rad]: Rz·Ry·Rx."""
    rpy = np.asarray(rpy, float).reshape(-1, 3)
    (cr, cp, cy), (sr, sp, sy) = np.cos(rpy).T, np.sin(rpy).T
    R = np.empty((rpy.shape[0], 3, 3))
    R[:, 0, 0], R[:, 0, 1], R[:, 0, 2] = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
    R[:, 1, 0], R[:, 1, 1], R[:, 1, 2] = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
    R[:, 2, 0], R[:, 2, 1], R[:, 2, 2] = -sp, cp * sr, cp * cr
    return R


def norm(v: np.ndarray) -> float:
    """`np.linalg.norm` of a float vector v (n,), bit for bit: √(v·v) of v's contiguous
    copy (numpy's own sum), without its generic dispatch (≈ 1 µs against ≈ 4 for a
    3-vector: the control loop's sinks and the operator take several per period)."""
    x = np.asarray(v, float).ravel(order="K")
    return math.sqrt(x.dot(x))


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """`np.cross` of two 3-vectors (3,) [any unit], bit for bit (its products and
    differences, in its order, on Python floats), a new (3,) float array."""
    (a0, a1, a2), (b0, b1, b2) = np.asarray(a, float).tolist(), np.asarray(b, float).tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def wrap_angle(a: np.ndarray | float) -> np.ndarray:
    """Angles wrapped to [-π, π) [rad]."""
    return (np.asarray(a, float) + math.pi) % (2 * math.pi) - math.pi


def pose_xy_yaw(x: float, y: float, yaw: float, z: float = 0.0) -> np.ndarray:
    """Homogeneous pose (4, 4) at (x, y, z) [m] rotated by yaw [rad] about z."""
    return level_poses(np.array([[x, y, z]], float), np.array([yaw], float))[0]


def level_poses(xyz: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Poses (N, 4, 4) at positions xyz (N, 3) [m] rotated by yaw (N,) [rad] about z."""
    yaw = np.asarray(yaw, float).reshape(-1)
    T = np.tile(np.eye(4), (yaw.shape[0], 1, 1))
    c, s = np.cos(yaw), np.sin(yaw)
    T[:, 0, 0], T[:, 0, 1], T[:, 1, 0], T[:, 1, 1] = c, -s, s, c
    T[:, :3, 3] = xyz
    return T


def yaw_of(T: np.ndarray) -> np.ndarray:
    """Heading [rad] of the x axis of poses or rotations T (…, 3+, 3+) about z, in [-π, π]."""
    T = np.asarray(T, float)
    return np.arctan2(T[..., 1, 0], T[..., 0, 0])


def rigid_inverse(T: np.ndarray) -> np.ndarray:
    """Inverses (…, 4, 4) of rigid transforms T (…, 4, 4): [Rᵀ, −Rᵀp]."""
    T = np.asarray(T, float)
    R_t = np.swapaxes(T[..., :3, :3], -1, -2)
    inv = np.zeros_like(T)
    inv[..., :3, :3] = R_t
    inv[..., :3, 3] = -np.einsum("...ij,...j->...i", R_t, T[..., :3, 3])
    inv[..., 3, 3] = 1.0
    return inv


def geodesic_angle(R_a: np.ndarray, R_b: np.ndarray) -> np.ndarray:
    """Angles (N,) [rad] in [0, π] of the rotations R_aᵀ R_b, for R_a, R_b (N, 3, 3).

    θ = 2·atan2(sin θ/2, cos θ/2) with sin θ/2 = ‖R_a − R_b‖_F / (2√2) and
    cos θ/2 = √(1 + tr R_aᵀR_b) / 2: accurate to 1e-15 rad near 0 (where the map's
    cell offsets lie), to about 1e-8 rad within 1e-8 of π.
    """
    R_a = np.asarray(R_a, float).reshape(-1, 3, 3)
    R_b = np.asarray(R_b, float).reshape(-1, 3, 3)
    sin_half = np.sqrt(np.einsum("nij,nij->n", R_a - R_b, R_a - R_b))
    trace = np.einsum("nij,nij->n", R_a, R_b)
    return 2.0 * np.arctan2(sin_half, np.sqrt(2.0 * np.maximum(1.0 + trace, 0.0)))


def tilt_angle(R: np.ndarray) -> np.ndarray:
    """Angles (N,) [rad] in [0, π] between the z axes of rotations R (N, 3, 3) and of
    their parent frame: 0 for a level frame (a rotation about the vertical only).

    The same for a rotation and its inverse, so for `T_base_tcp` and `T_tcp_base`.
    """
    R = np.asarray(R, float).reshape(-1, 3, 3)
    return np.arctan2(np.hypot(R[:, 0, 2], R[:, 1, 2]), R[:, 2, 2])


def check_floor_pose(T: np.ndarray, what: str = "T_world_task") -> np.ndarray:
    """T (4, 4) as a float copy; raises `InvalidSetting` unless it is a floor pose."""
    T = np.asarray(T, float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise InvalidSetting(f"{what} must be a finite 4×4 pose, got shape {T.shape}")
    R = T[:3, :3]
    level = abs(R[2, 2] - 1) < _TOL and np.allclose(R.T @ R, np.eye(3), atol=_TOL)
    if not (level and abs(T[2, 3]) < _TOL and np.allclose(T[3], (0, 0, 0, 1))):
        raise InvalidSetting(f"{what} must lie on the floor (a yaw about z, z = 0), got\n{T}")
    return T.copy()


def planar(T: np.ndarray) -> tuple[float, float, float]:
    """(x [m], y [m], yaw [rad] in [-π, π)) of a floor pose T (4, 4)."""
    T = np.asarray(T, float)
    return float(T[0, 3]), float(T[1, 3]), float(wrap_angle(yaw_of(T)))


def planar_inverse(pose: tuple[float, float, float]) -> tuple[float, float, float]:
    """The planar pose of frame a in frame b, given that of b in a (x [m], y [m], yaw [rad])."""
    return planar(rigid_inverse(pose_xy_yaw(*pose)))


def rigid(T: np.ndarray, tolerance: float = 1e-6) -> np.ndarray:
    """(N,) whether each of the poses T (N, 4, 4) is a finite rigid transform: rotation
    orthonormal to `tolerance` (max |RᵀR − I|) with determinant +1, last row 0 0 0 1."""
    T = np.asarray(T, float).reshape(-1, 4, 4)
    R = T[:, :3, :3]
    with np.errstate(invalid="ignore"):
        orthonormal = np.abs(np.swapaxes(R, 1, 2) @ R - np.eye(3)).max(axis=(1, 2), initial=0)
        return (
            np.isfinite(T).all(axis=(1, 2))
            & (orthonormal <= tolerance)
            & (np.linalg.det(R) > 0)
            & (T[:, 3] == [0.0, 0.0, 0.0, 1.0]).all(axis=1)
        )
