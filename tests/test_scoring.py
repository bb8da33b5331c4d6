"""Scores of configurations as a map uses them: the head's sign convention, the view
cone, per-sample scores against the formulas, the normalisation of a map."""

from __future__ import annotations

import math

import numpy as np
import pytest

from itcm.build_settings import BuildSettings
from itcm.robot import TCP_FRAME
from itcm.scores import direction_angles
from itcm.scoring import SampleScores, head_view_signs, normalise, score_samples, view_cone


def test_head_sign_convention(kin):
    # The optical frame's z axis is the viewing direction.
    yaw0, pitch0 = direction_angles(kin.camera_pose()[:3, 2][None], np.zeros(3))
    assert (yaw0[0], pitch0[0]) == pytest.approx((0.0, 0.0), abs=1e-9)
    for delta in (0.3, -0.3):
        z_pan = kin.camera_pose(head=np.array([delta, 0.0]))[:3, 2]
        z_tilt = kin.camera_pose(head=np.array([0.0, delta]))[:3, 2]
        yaw, pitch = direction_angles(np.stack([z_pan, z_tilt]), np.zeros(3))
        assert yaw[0] == pytest.approx(delta, abs=1e-9)  # head_1 > 0 pans left (+yaw)
        assert pitch[1] == pytest.approx(delta, abs=1e-9)  # head_2 > 0 tilts up
    assert head_view_signs(kin) == (1.0, 1.0)
    cone = view_cone(kin, BuildSettings())
    half_h, half_v = math.radians(29.0), math.radians(22.5)
    assert cone.yaw_lower == pytest.approx(kin.head_lower[0] - half_h)
    assert cone.yaw_upper == pytest.approx(kin.head_upper[0] + half_h)
    assert cone.pitch_lower == pytest.approx(kin.head_lower[1] - half_v)
    assert cone.pitch_upper == pytest.approx(kin.head_upper[1] + half_v)
    assert cone.pitch_goal == pytest.approx(-math.pi / 4)


def test_sample_scores_equal_the_formulas_per_sample(kin, rng):
    q = rng.uniform(kin.arm_lower, kin.arm_upper, (20, 7))
    lift = rng.uniform(0.0, 0.35, 20)
    p = kin.fk(TCP_FRAME, q, lift)[:, :3, 3]
    raw = score_samples(kin, q, lift, p, BuildSettings(penalty_k=50.0))
    cone = view_cone(kin, BuildSettings())
    lo, hi = kin.arm_lower, kin.arm_upper
    for i in range(20):
        s = np.linalg.svd(kin.arm_jacobian(q[i][None], TCP_FRAME, lift[i])[0], compute_uv=False)
        prod = np.prod((q[i] - lo) * (hi - q[i]) / (hi - lo) ** 2)
        assert raw.w_c[i] == pytest.approx(s[-1] / s[0] * (1 - math.exp(-50.0 * prod)), rel=1e-9)
        d = p[i] - kin.shoulder_position(lift[i]) - kin.camera_position_shoulder()
        yaw, pitch = math.atan2(d[1], d[0]), math.atan2(d[2], math.hypot(d[0], d[1]))
        parts = [
            max(0.0, 1 - abs((a - g) / (ub - g))) if lb <= a <= ub else 0.0
            for a, lb, ub, g in (
                (yaw, cone.yaw_lower, cone.yaw_upper, cone.yaw_goal),
                (pitch, cone.pitch_lower, cone.pitch_upper, cone.pitch_goal),
            )
        ]
        assert raw.visib[i] == pytest.approx(sum(parts) / 2, abs=1e-12)


def test_normalise_averages_the_min_max_parts():
    score, manip, visib = normalise(SampleScores(np.array([0.1, 0.3, 0.2]), np.zeros(3)))
    np.testing.assert_allclose(manip, [0.0, 1.0, 0.5])
    np.testing.assert_array_equal(visib, np.zeros(3))  # all-equal zero stays zero
    np.testing.assert_allclose(score, [0.0, 0.5, 0.25])
