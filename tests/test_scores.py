"""Scores: manipulability, Tsai's penalty, visibility and normalisation, against the maths."""

from __future__ import annotations

import math

import numpy as np
import pytest

from itcm.errors import InvalidSetting
from itcm.robot import TCP_FRAME
from itcm.scores import (
    ViewCone,
    direction_angles,
    joint_limit_penalty,
    manipulability,
    minmax,
    visibility,
)

CONE = ViewCone(
    yaw_lower=-1.8, yaw_upper=1.8, pitch_lower=-1.44, pitch_upper=1.18, pitch_goal=-math.pi / 4
)


def test_manipulability_is_zero_with_the_arm_stretched(kin, rng):
    # At q = 0 the TIAGo's arm is stretched: the origins of arm_3, arm_5, arm_6 and
    # arm_7_link lie on one line (the elbow arm_4 sits 2-3 cm off it), so the roll
    # joints arm_3 and arm_5 turn about that one line (in opposite senses) and their
    # Jacobian columns are opposite: the Jacobian loses rank.
    q0 = np.zeros((1, 7))
    origins = np.stack([kin.fk(f"arm_{i}_link", q0)[0, :3, 3] for i in (3, 5, 6, 7)])
    along = origins - origins[0]
    line = along[-1] / np.linalg.norm(along[-1])
    assert np.abs(along - np.outer(along @ line, line)).max() < 1e-9
    J = kin.arm_jacobian(q0, TCP_FRAME)
    np.testing.assert_allclose(J[0, :, 2], -J[0, :, 4], atol=1e-9)
    sigma = np.linalg.svd(J[0], compute_uv=False)
    assert sigma[-1] < 1e-9 * sigma[0]
    assert manipulability(J)[0] < 1e-9
    q = rng.uniform(kin.arm_lower, kin.arm_upper, (500, 7))
    assert manipulability(kin.arm_jacobian(q, TCP_FRAME)).min() > 1e-6


def test_manipulability_is_one_for_orthonormal_rows_and_equals_a_loop(rng):
    Q, _ = np.linalg.qr(rng.normal(size=(7, 6)))  # (7, 6) orthonormal columns
    J_iso = np.stack([Q.T, 3.0 * Q.T])  # J Jᵀ = I (or 9 I): all singular values equal
    np.testing.assert_allclose(manipulability(J_iso), [1.0, 1.0], atol=1e-12)

    J = rng.normal(size=(25, 6, 7))
    expected = []
    for Ji in J:
        eig = np.linalg.eigvalsh(Ji @ Ji.T)  # σ² of a 6×7 matrix
        expected.append(math.sqrt(eig[0] / eig[-1]))
    np.testing.assert_allclose(manipulability(J), expected, rtol=1e-9)
    assert manipulability(np.zeros((1, 6, 7)))[0] == 0.0


def test_penalty_is_zero_at_a_limit_and_one_mid_range(kin, rng):
    lo, hi = kin.arm_lower, kin.arm_upper
    mid = (lo + hi) / 2
    at_limit = np.tile(mid, (3, 1))
    at_limit[0, 0] = lo[0]
    at_limit[1, 3] = hi[3]
    at_limit[2, 6] = hi[6] + 0.1  # beyond: the negative product is clamped
    np.testing.assert_array_equal(joint_limit_penalty(at_limit, lo, hi), [0.0, 0.0, 0.0])
    # Mid-range every factor is 1/4: P = 1 − exp(−10⁶ / 4⁷) = 1 − e⁻⁶¹.
    assert joint_limit_penalty(mid[None], lo, hi)[0] == pytest.approx(1.0, abs=1e-20)
    # With the thesis' other k = 7 the same arm would score almost nothing.
    assert joint_limit_penalty(mid[None], lo, hi, k=7.0)[0] < 1e-3

    # Two (or any even number of) joints past their limits: the product of the
    # factors is positive again, the penalty must still be 0.
    two_past = mid.copy()
    two_past[1], two_past[4] = lo[1] - 0.2, hi[4] + 0.3
    four_past = two_past.copy()
    four_past[0], four_past[6] = hi[0] + 0.1, lo[6] - 0.1
    np.testing.assert_array_equal(
        joint_limit_penalty(np.stack([two_past, four_past]), lo, hi, k=1e12), [0.0, 0.0]
    )

    q = rng.uniform(lo, hi)
    prod = 1.0
    for i in range(7):
        prod *= (q[i] - lo[i]) * (hi[i] - q[i]) / (hi[i] - lo[i]) ** 2
    assert joint_limit_penalty(q[None], lo, hi)[0] == pytest.approx(
        1.0 - math.exp(-1e6 * prod), rel=1e-12
    )


def test_penalty_refuses_inverted_limits():
    with pytest.raises(InvalidSetting, match="upper > lower"):
        joint_limit_penalty(np.zeros((1, 2)), np.array([0.0, 1.0]), np.array([1.0, 0.5]))


def test_visibility_is_one_at_the_goal_and_zero_outside():
    cam = np.array([0.12, 0.01, 0.33])
    goal = cam + 0.5 * np.array([math.cos(-math.pi / 4), 0.0, math.sin(-math.pi / 4)])
    behind = cam + np.array([-0.5, -0.01, -0.2])  # yaw ≈ π: outside [−1.8, 1.8]
    above = cam + np.array([0.05, 0.0, 1.0])  # pitch ≈ 87°: outside [−1.44, 1.18]
    v = visibility(np.stack([goal, behind, above]), cam, CONE)
    assert v[0] == pytest.approx(1.0, abs=1e-12)
    # behind: s_yaw = 0 and s_pitch > 0; above: s_pitch = 0, s_yaw = 1 at yaw 0.
    _, pitch = direction_angles(np.stack([behind, above]), cam)
    s_pitch_behind = 1 - abs((pitch[0] + math.pi / 4) / (1.18 + math.pi / 4))
    assert v[1] == pytest.approx(s_pitch_behind / 2)
    assert v[2] == pytest.approx(0.5)
    fully_outside = cam + np.array([-0.05, 0.0, 1.0])
    assert visibility(fully_outside[None], cam, CONE)[0] == 0.0


def test_visibility_equals_a_plain_loop(rng):
    cam = np.array([0.12, 0.01, 0.33])
    points = rng.uniform(-1.0, 1.0, (20, 3))

    def part(a, lb, ub, goal):
        if not lb <= a <= ub:
            return 0.0
        return max(0.0, 1.0 - abs((a - goal) / (ub - goal)))

    expected = []
    for p in points:
        dx, dy, dz = p - cam
        yaw = math.atan2(dy, dx)
        pitch = math.atan(dz / math.sqrt(dx * dx + dy * dy))
        expected.append(
            (
                part(yaw, CONE.yaw_lower, CONE.yaw_upper, CONE.yaw_goal)
                + part(pitch, CONE.pitch_lower, CONE.pitch_upper, CONE.pitch_goal)
            )
            / 2
        )
    np.testing.assert_allclose(visibility(points, cam, CONE), expected, rtol=1e-12)
    assert 0.0 < np.mean(expected) < 1.0


def test_view_cone_maps_a_reversed_axis():
    cone = ViewCone.from_head(
        np.array([-1.0, -0.5]), np.array([1.0, 0.8]), 0.2, 0.4, signs=(1.0, -1.0)
    )
    assert (cone.pitch_lower, cone.pitch_upper) == pytest.approx((-1.0, 0.7))
    assert (cone.yaw_lower, cone.yaw_upper) == pytest.approx((-1.1, 1.1))
    with pytest.raises(InvalidSetting, match="pitch"):
        ViewCone(-1.0, 1.0, -0.5, 0.5, pitch_goal=-0.8)


def test_minmax(rng):
    x = rng.normal(size=50)
    y = minmax(x)
    assert y.min() == 0.0 and y.max() == 1.0
    assert np.all((y >= 0) & (y <= 1))
    np.testing.assert_allclose(y, (x - x.min()) / (x.max() - x.min()))


def test_minmax_keeps_a_constant_score_as_it_is():
    # An all-zero visibility must not become a perfect 1.
    np.testing.assert_array_equal(minmax(np.zeros(5)), np.zeros(5))
    np.testing.assert_array_equal(minmax(np.full(4, 0.3)), np.full(4, 0.3))
    np.testing.assert_array_equal(minmax(np.array([0.8])), [0.8])
    np.testing.assert_array_equal(minmax(np.array([2.0])), [1.0])
    assert minmax(np.array([])).shape == (0,)
