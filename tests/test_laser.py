"""The simulated base laser against the scene's truth: legs, task frame, placement error."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.laser import (
    Laser,
    LaserSettings,
    TableNotFound,
    TableTracker,
    find_front_legs,
    front_legs_in_task,
    locate_table,
    placement_error,
)
from sim.physics import Physics
from sim.scene import base_pose_from_task


@pytest.fixture(scope="module")
def physics():
    p = Physics()
    yield p
    p.close()


def _true_task_in_base(physics: Physics) -> tuple[float, float, float]:
    T = np.linalg.inv(physics.base_pose())  # world = task frame
    return float(T[0, 3]), float(T[1, 3]), math.atan2(T[1, 0], T[0, 0])


def test_front_legs_in_task_are_where_the_scene_puts_them(physics):
    left, right = front_legs_in_task(physics.settings.table)
    for name, xy in (("table_leg_front_left", left), ("table_leg_front_right", right)):
        g = physics.model.geom(name).id
        np.testing.assert_allclose(physics.data.geom_xpos[g][:2], xy, atol=1e-12)


@pytest.mark.parametrize(
    "task_in_base",
    [(0.88, 0.20, math.radians(2.9)), (0.75, -0.30, math.radians(-25.0)), (1.1, 0.1, 0.5)],
    ids=["expert", "turned-right", "turned-left"],
)
def test_the_table_pose_from_10_scans_matches_the_scenes(physics, task_in_base):
    """Noise-free within 2 mm and 0.05°; with the default 1 cm range noise within
    1 cm and 1.5° (measured over 10 seeds: ≤ 5.7 mm, ≤ 1.0°)."""
    physics.set_base_pose(base_pose_from_task(task_in_base))
    physics.forward()
    truth = _true_task_in_base(physics)
    np.testing.assert_allclose(truth, task_in_base, atol=1e-9)
    for noise, tol_m, tol_deg in ((0.0, 0.002, 0.05), (0.01, 0.01, 1.5)):
        est = locate_table(physics, np.random.default_rng(1), LaserSettings(range_noise=noise))
        # a left/right mix-up would turn the yaw by π
        assert math.hypot(est[0] - truth[0], est[1] - truth[1]) < tol_m
        assert abs(math.remainder(est[2] - truth[2], 2 * math.pi)) < math.radians(tol_deg)
    physics.reset()


def test_the_wide_leg_is_told_from_the_narrow_one(physics):
    laser = Laser(physics, LaserSettings(range_noise=0.0))
    left, right = find_front_legs(
        laser.points(laser.scan(np.random.default_rng(0))),
        laser.settings,
        physics.settings.table,
    )
    T_base_world = np.linalg.inv(physics.base_pose())
    for name, est in (("table_leg_front_left", left), ("table_leg_front_right", right)):
        true = (T_base_world @ [*physics.data.geom_xpos[physics.model.geom(name).id], 1])[:2]
        assert np.linalg.norm(est - true) < 0.01, name


def test_averaging_10_scans_narrows_the_estimate(physics):
    settings = LaserSettings(range_noise=0.015)
    laser = Laser(physics, settings)
    rng = np.random.default_rng(5)
    scans = [laser.points(laser.scan(rng)) for _ in range(40)]
    single = TableTracker(LaserSettings(range_noise=0.015, window=1), physics.settings.table)
    yaw_single = []
    for pts in scans:
        single.update(pts)
        yaw_single.append(single.estimate()[2])
    yaw_avg = []
    for k in range(0, 40, 10):
        averaged = TableTracker(settings, physics.settings.table)
        for pts in scans[k : k + 10]:
            averaged.update(pts)
        yaw_avg.append(averaged.estimate()[2])
    assert np.std(yaw_avg) < np.std(yaw_single) / 2  # √10 ≈ 3.2 in theory


def test_no_legs_in_view_is_a_clear_error(physics):
    table = physics.settings.table
    with pytest.raises(TableNotFound, match="0 blob"):
        find_front_legs(np.zeros((0, 2)), LaserSettings(), table)
    two_posts = np.array([[1.0, y] for y in (*np.linspace(0, 0.04, 5), *np.linspace(1, 1.04, 5))])
    with pytest.raises(TableNotFound, match="apart"):
        find_front_legs(two_posts, LaserSettings(), table)


def test_placement_error_is_zero_for_a_true_estimate_and_analytic_otherwise():
    truth, target = (0.88, 0.20, 0.05), (-0.9, -0.15, -0.05)
    reached, dist, dyaw = placement_error(truth, truth, target)
    assert reached == pytest.approx(target, abs=1e-12) and dist < 1e-12 and abs(dyaw) < 1e-12
    # the task believed 2 cm further along the base's x: the robot stops 2 cm short,
    # along the base's x, which is the task frame's x turned by the base's yaw
    est = (truth[0] + 0.02, truth[1], truth[2])
    reached, dist, dyaw = placement_error(est, truth, target)
    assert dist == pytest.approx(0.02, abs=1e-12) and dyaw == pytest.approx(0.0, abs=1e-12)
    # believed turned by δ: T_true⁻¹·T_est is a turn by δ about the task's origin,
    # which swings the target base on its circle about that origin
    d = 0.01
    reached, dist, dyaw = placement_error((truth[0], truth[1], truth[2] + d), truth, target)
    assert dyaw == pytest.approx(d, abs=1e-12)
    assert dist == pytest.approx(2 * math.hypot(*target[:2]) * math.sin(d / 2), rel=1e-9)


def test_the_base_pose_error_of_positioning_at_the_expert_pose(physics):
    physics.reset()
    truth = _true_task_in_base(physics)
    est = locate_table(physics, np.random.default_rng(2))
    target = (-0.9, -0.15, -math.radians(2.9))
    _, dist, dyaw = placement_error(est, truth, target)
    assert dist < 0.02 and abs(dyaw) < math.radians(1.0)
    physics.reset()
