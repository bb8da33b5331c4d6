"""Submovements: minimum-jerk profiles, Fitts durations, signal-dependent endpoint noise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from itcm.errors import InvalidSetting
from sim.operator.movement import MovementSettings, fitts_duration, minimum_jerk, submovement


def test_minimum_jerk_endpoints_and_peak_speed():
    t = np.linspace(0.0, 2.0, 20001)
    s = minimum_jerk(t, 0.5, 1.0)
    assert s[0] == 0.0 and s[-1] == 1.0
    speed = np.gradient(s, t)
    assert speed.max() == pytest.approx(1.875, rel=1e-4)  # 1.875·A/D, A = D = 1
    assert t[np.argmax(speed)] == pytest.approx(1.0, abs=1e-3)  # at mid-movement


def test_fitts_shannon_form_and_speed_cap():
    m = MovementSettings(fitts_a=0.3, fitts_b=0.35, max_speed=10.0)
    assert fitts_duration(m, 0.07, 0.01) == pytest.approx(0.3 + 0.35 * 3.0)
    slow = MovementSettings(max_speed=0.1)
    assert fitts_duration(slow, 0.5, 0.01) == pytest.approx(1.875 * 0.5 / 0.1)


def test_endpoint_spread_grows_with_amplitude():
    m = MovementSettings(endpoint_cv=0.05)
    rng = np.random.default_rng(0)
    spreads = []
    for amplitude in (0.01, 0.04):
        ends = np.array(
            [
                submovement(
                    m, 0.0, np.zeros(3), np.array([amplitude, 0, 0]), 0, 0, 8.0, 0.01, rng
                ).end
                for _ in range(4000)
            ]
        )
        spreads.append(ends[:, 1].std())
    assert spreads[0] == pytest.approx(0.05 * 0.01, rel=0.05)
    assert spreads[1] / spreads[0] == pytest.approx(4.0, rel=0.08)


def test_submovement_profile_and_rotation():
    m = MovementSettings(endpoint_cv=0.0)
    sub = submovement(
        m,
        1.0,
        np.zeros(3),
        np.array([0.01, 0.0, 0.0]),
        0.2,
        0.3,
        8.0,
        0.01,
        np.random.default_rng(0),
    )
    t = np.array([0.0, 1.0, sub.t_end, sub.t_end + 1])
    np.testing.assert_allclose(sub.position(t)[:, 0], [0, 0, 0.01, 0.01])
    np.testing.assert_allclose(sub.yaw(t), [0.2, 0.2, 0.5, 0.5])
    assert sub.duration == pytest.approx(
        max(fitts_duration(m, 0.08, 0.01), fitts_duration(m, 0.03, m.yaw_tolerance * 0.1))
    )
    assert math.isfinite(sub.duration)


def test_bad_settings():
    with pytest.raises(InvalidSetting):
        MovementSettings(tolerance=0.0)
