"""Pose helpers against numpy's inverse, scipy and hand-made poses."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from itcm.errors import InvalidSetting
from itcm.transforms import (
    check_floor_pose,
    cross,
    geodesic_angle,
    level_poses,
    matrix_from_rpy,
    norm,
    planar,
    planar_inverse,
    pose_xy_yaw,
    rigid_inverse,
    rpy_from_matrix,
    tilt_angle,
    wrap_angle,
)


def random_poses(rng, n, scale=0.3):
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, :3] = Rotation.random(n, random_state=rng.integers(1 << 31)).as_matrix()
    T[:, :3, 3] = rng.uniform(-scale, scale, (n, 3))
    return T


def test_rigid_inverse_and_geodesic_angle(rng):
    T = random_poses(rng, 30)
    np.testing.assert_allclose(rigid_inverse(T) @ T, np.tile(np.eye(4), (30, 1, 1)), atol=1e-12)
    np.testing.assert_allclose(rigid_inverse(T), np.linalg.inv(T), atol=1e-12)
    R_a, R_b = T[:, :3, :3], random_poses(rng, 30)[:, :3, :3]
    expected = (Rotation.from_matrix(R_a).inv() * Rotation.from_matrix(R_b)).magnitude()
    np.testing.assert_allclose(geodesic_angle(R_a, R_b), expected, atol=1e-9)
    assert np.all(geodesic_angle(R_a, R_a) < 1e-7)


def test_tilt_angle_is_the_angle_of_the_z_axes():
    R = Rotation.from_euler("ZYX", [[0.7, 0.2, 0.0], [-2.0, 0.0, -0.3], [1.0, 0.0, 0.0]])
    np.testing.assert_allclose(tilt_angle(R.as_matrix()), [0.2, 0.3, 0.0], atol=1e-12)
    np.testing.assert_allclose(tilt_angle(R.inv().as_matrix()), [0.2, 0.3, 0.0], atol=1e-12)


def test_planar_poses_and_their_inverse():
    T = pose_xy_yaw(0.88, 0.20, math.radians(2.9))
    assert planar(T) == pytest.approx((0.88, 0.20, math.radians(2.9)))
    x, y, yaw = planar_inverse(planar(T))
    np.testing.assert_allclose(pose_xy_yaw(x, y, yaw) @ T, np.eye(4), atol=1e-12)
    # A frame 1 m ahead, turned left by 90°: the first frame is 1 m to its right.
    assert planar_inverse((1.0, 0.0, math.pi / 2)) == pytest.approx((0.0, 1.0, -math.pi / 2))
    np.testing.assert_allclose(
        level_poses(np.zeros((2, 3)), np.array([0.0, math.pi]))[1, :2, :2], -np.eye(2), atol=1e-15
    )
    assert wrap_angle(math.pi) == pytest.approx(-math.pi)


def test_floor_poses_are_checked():
    with pytest.raises(InvalidSetting, match="on the floor"):
        check_floor_pose(pose_xy_yaw(0, 0, 0, z=0.1))
    with pytest.raises(InvalidSetting, match="finite"):
        check_floor_pose(np.full((4, 4), np.nan))


def test_euler_angles_equal_scipys(rng):
    """The closed forms give scipy's intrinsic ZYX angles, also at gimbal lock
    (roll 0, the turn about the vertical in the yaw)."""
    R = Rotation.random(2000, random_state=rng.integers(1 << 31)).as_matrix()
    expected = Rotation.from_matrix(R).as_euler("ZYX")[:, ::-1]
    np.testing.assert_allclose(rpy_from_matrix(R), expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        matrix_from_rpy(expected),
        Rotation.from_euler("ZYX", expected[:, ::-1]).as_matrix(),
        rtol=0,
        atol=1e-15,
    )
    n = 200
    rpy = np.c_[
        rng.uniform(-3, 3, n),
        rng.choice([-1.0, 1.0], n) * (math.pi / 2 + rng.uniform(-1e-9, 1e-9, n)),
        rng.uniform(-3, 3, n),
    ]
    locked = matrix_from_rpy(rpy)
    with pytest.warns(UserWarning, match="Gimbal lock"):
        expected = Rotation.from_matrix(locked).as_euler("ZYX")[:, ::-1]
    got = rpy_from_matrix(locked)
    assert np.all(got[:, 0] == 0.0) and np.all(expected[:, 0] == 0.0)
    np.testing.assert_allclose(got[:, 1], expected[:, 1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(wrap_angle(got[:, 2] - expected[:, 2]), 0.0, atol=1e-12)
    np.testing.assert_allclose(matrix_from_rpy(got), locked, atol=1e-8)


def test_geodesic_angle_is_accurate_near_zero_and_pi(rng):
    axes = rng.normal(size=(300, 3))
    axes /= np.linalg.norm(axes, axis=1)[:, None]
    identity = np.tile(np.eye(3), (300, 1, 1))
    for angle, tol in ((1e-10, 1e-24), (1e-3, 1e-16), (1.0, 1e-15), (math.pi - 1e-6, 1e-9)):
        R = Rotation.from_rotvec(axes * angle).as_matrix()
        np.testing.assert_allclose(geodesic_angle(identity, R), angle, rtol=0, atol=tol)
    np.testing.assert_allclose(
        level_poses(np.zeros((5, 3)), np.linspace(-3, 3, 5))[:, :3, :3],
        Rotation.from_euler("z", np.linspace(-3, 3, 5)[:, None]).as_matrix(),
        rtol=0,
        atol=1e-15,
    )


def test_norm_and_cross_are_numpys_bit_for_bit(rng):
    """The loop's scalar helpers give the very bits of `np.linalg.norm` and `np.cross`
    (the bags must not change), for contiguous and strided vectors, zeros and tiny or
    huge components."""
    vectors = [rng.standard_normal(3) * 10.0 ** rng.integers(-8, 8) for _ in range(2000)]
    vectors += [np.zeros(3), np.array([-0.0, 0.0, -0.0]), np.array([1e-300, 0.0, 1e300])]
    T = rng.standard_normal((200, 4, 4))
    for v, w in itertools.pairwise(vectors):
        assert norm(v) == np.linalg.norm(v) and isinstance(norm(v), float)
        assert cross(v, w).tobytes() == np.cross(v, w).tobytes()
        assert cross(v, [0.0, 0.0, 1.0]).tobytes() == np.cross(v, [0.0, 0.0, 1.0]).tobytes()
    for M in T:
        assert norm(M[:2, 3]) == np.linalg.norm(M[:2, 3])  # a strided column
        assert norm(M[:3, 3] - M[1, :3]) == np.linalg.norm(M[:3, 3] - M[1, :3])
        assert norm(M[0]) == np.linalg.norm(M[0])
