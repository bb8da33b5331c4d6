"""Pose helpers against numpy's inverse, scipy and hand-made poses."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from itcm.errors import InvalidSetting
from itcm.transforms import (
    check_floor_pose,
    geodesic_angle,
    level_poses,
    planar,
    planar_inverse,
    pose_xy_yaw,
    rigid_inverse,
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
