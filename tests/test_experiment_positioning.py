"""Positioning by the base laser: the placement error of a trial."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sim.experiment.conditions import Condition
from sim.experiment.positioning import place_robot, task_in_base
from sim.laser import LaserSettings
from sim.scene import SceneSettings, base_pose_from_task


def test_task_in_base_inverts_the_scenes_base_pose():
    task = (0.88, 0.20, math.radians(2.9))
    back = task_in_base(base_pose_from_task(task))
    assert back == pytest.approx(task, abs=1e-12)


def test_the_robot_stands_off_by_the_lasers_error():
    condition = Condition("ITCM-high", -0.6, 0.1, 0.3, 0.03, (0.0, 0.0), 0.9)
    scene = SceneSettings()
    exact = place_robot(condition, scene, LaserSettings(range_noise=0.0), np.random.default_rng(0))
    noisy = [
        place_robot(condition, scene, LaserSettings(range_noise=0.02), np.random.default_rng(s))
        for s in (1, 2)
    ]
    # without noise the legs are found where they are: the pose within a few mm
    assert exact.error_m < 0.005 and abs(exact.error_rad) < math.radians(0.5)
    for p in (exact, *noisy):
        d = math.hypot(p.pose.x - condition.x, p.pose.y - condition.y)
        assert p.error_m == pytest.approx(d, abs=1e-12)
        assert p.error_rad == pytest.approx(math.remainder(p.pose.yaw - condition.yaw, math.tau))
        assert p.pose.lift == condition.lift
    assert noisy[0].error_m != noisy[1].error_m  # the noise differs per seed
    again = place_robot(condition, scene, LaserSettings(range_noise=0.02), np.random.default_rng(1))
    assert dataclasses.astuple(again) == dataclasses.astuple(noisy[0])
