"""Batched IK: solves poses reached by random configurations, refuses far ones."""

from __future__ import annotations

import math

import numpy as np
import pytest

from itcm.collision import SelfCollision
from itcm.ik import IkSettings, pose_error, solve_ik
from itcm.robot import TCP_FRAME, TiagoKinematics


@pytest.fixture(scope="module")
def kin() -> TiagoKinematics:
    return TiagoKinematics()


def test_pose_error_is_the_rotation_vector_to_the_goal(kin):
    T = np.tile(np.eye(4), (1, 1, 1))
    goal = T.copy()
    c, s = math.cos(0.3), math.sin(0.3)
    goal[0, :3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    goal[0, :3, 3] = (0.1, -0.2, 0.05)
    np.testing.assert_allclose(pose_error(T, goal)[0], [0.1, -0.2, 0.05, 0, 0, 0.3], atol=1e-12)


def test_solves_reachable_poses_within_tolerance_and_limits(kin):
    rng = np.random.default_rng(5)
    q = rng.uniform(kin.arm_lower, kin.arm_upper, (300, 7))
    goals = kin.fk(TCP_FRAME, q, 0.03)
    r = solve_ik(kin, goals, 0.03, IkSettings(seed=1))
    assert r.success.mean() >= 0.98
    T = kin.fk(TCP_FRAME, r.q[r.success], 0.03)
    e = pose_error(T, goals[r.success])
    assert np.linalg.norm(e[:, :3], axis=1).max() <= 0.025
    assert np.degrees(np.linalg.norm(e[:, 3:], axis=1)).max() <= 2.5
    assert np.all(r.q >= kin.arm_lower) and np.all(r.q <= kin.arm_upper)


def test_far_poses_and_colliding_solutions_are_not_solved(kin):
    far = np.tile(np.eye(4), (5, 1, 1))
    far[:, 0, 3] = 2.0
    r = solve_ik(kin, far, 0.03, IkSettings(iterations=30, restarts=1))
    assert not r.success.any() and np.all(r.position_error > 0.9)
    collision = SelfCollision(kin)
    rng = np.random.default_rng(2)
    q = rng.uniform(kin.arm_lower, kin.arm_upper, (400, 7))
    free = ~collision.collides(q, 0.03)
    goals = kin.fk(TCP_FRAME, q[free][:100], 0.03)
    r = solve_ik(kin, goals, 0.03, IkSettings(seed=3), collision)
    assert r.success.mean() >= 0.95
    assert not collision.collides(r.q[r.success], 0.03).any()
