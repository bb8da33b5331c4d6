"""Frame mismatch: a fixed reach through the mental rotation at camera yaws 0°, 45°, 90°."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sim.operator.drill import drill_reach
from sim.operator.frames import FrameSettings, difficulty, mental_rotation, rotate_z, view_yaw
from sim.operator.movement import MovementSettings

TARGET = np.array([0.30, 0.10, -0.05])


def _reaches(frames: FrameSettings, psi_deg: float, n: int = 100) -> tuple[float, float]:
    rng = np.random.default_rng(11)
    out = [
        drill_reach(frames, MovementSettings(), math.radians(psi_deg), TARGET, rng)
        for _ in range(n)
    ]
    assert all(r.reached for r in out)
    return float(np.mean([r.seconds for r in out])), float(np.mean([r.path for r in out]))


def test_time_and_path_rise_with_the_camera_yaw():
    times, paths = zip(*(_reaches(FrameSettings(), a) for a in (0, 45, 90)), strict=True)
    assert times[0] < times[1] < times[2]
    assert paths[0] < paths[1] < paths[2]
    assert times[2] > times[0] + 1.0  # ≥ a second of rotating per reach at 90°


def test_mismatch_off_gives_equal_reaches():
    off = dataclasses.replace(FrameSettings(), enabled=False)
    times, paths = zip(*(_reaches(off, a) for a in (0, 45, 90)), strict=True)
    assert max(times) - min(times) < 0.05 * np.mean(times)
    assert max(paths) - min(paths) < 0.05 * np.mean(paths)


def test_difficulty_shape():
    """≈ |ψ| for small angles, peak at 120°, smaller at 180° than at 90°."""
    assert difficulty(0.01) == pytest.approx(0.01, rel=1e-4)
    angles = np.radians(np.arange(0, 181))
    g = [difficulty(a) for a in angles]
    assert 90 <= int(np.argmax(g)) <= 135
    assert difficulty(math.pi) < difficulty(math.pi / 2)


def test_full_compensation_without_noise_is_exact():
    s = FrameSettings(compensation=1.0, direction_sd=0.0)
    d = np.array([0.2, -0.1, 0.05])
    out, think = mental_rotation(s, 0.7, d, np.random.default_rng(0))
    np.testing.assert_allclose(out, d, atol=1e-12)
    assert think == pytest.approx(s.seconds_per_rad * difficulty(0.7))


def test_under_rotation_turns_by_the_missing_part():
    s = FrameSettings(compensation=0.5, direction_sd=0.0)
    d = np.array([1.0, 0.0, 0.0])
    out, _ = mental_rotation(s, math.radians(60), d, np.random.default_rng(0))
    np.testing.assert_allclose(out, rotate_z(math.radians(-30), d), atol=1e-12)


def test_view_yaw_of_a_camera_looking_left():
    T = np.eye(4)
    T[:3, 2] = [0.0, 0.7071, -0.7071]  # optical axis: to the left and down
    assert view_yaw(T) == pytest.approx(math.pi / 2)
