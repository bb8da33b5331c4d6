"""Scripted sweeps: inside the pen's reach, seeded, and one schedule for every shard."""

from __future__ import annotations

import numpy as np
import pytest

from itcm.errors import InvalidSetting
from sim.master import MasterSettings
from sim.sweep import Sweep, SweepSettings

MASTER = MasterSettings()


@pytest.mark.parametrize("strategy", ["raster", "random"])
def test_sweeps_stay_in_the_workspace_and_yaw_range(strategy):
    sweep = Sweep(MASTER, SweepSettings(strategy=strategy, seed=3), 300.0)
    pen = sweep.pen(np.arange(0.0, 300.0, 0.05))
    h = MASTER.half_workspace
    assert np.all(np.abs(pen.position) <= h + 1e-12)
    assert np.all(pen.rpy[:, 2] >= MASTER.yaw_limits[0])
    assert np.all(pen.rpy[:, 2] <= MASTER.yaw_limits[1])
    np.testing.assert_array_equal(pen.position[:, 2], 0.0)  # the filter: one plane
    assert pen.coupled.all() and not pen.gripper.any()


def test_raster_speed_spacing_and_yaw_swing():
    s = SweepSettings(speed=0.03, line_spacing=0.05, yaw_period=3.0)
    sweep = Sweep(MASTER, s, 400.0)
    t = np.arange(0.0, 400.0, 0.001)
    pen = sweep.pen(t)
    speed = np.linalg.norm(np.diff(pen.position, axis=0), axis=1) / 0.001 * MASTER.scale
    assert np.percentile(speed, 99) == pytest.approx(0.03, rel=1e-6)  # slave m/s
    # A full line across the width, lines one slave cell apart.
    assert np.ptp(pen.position[:, 1]) == pytest.approx(2 * MASTER.half_workspace[1])
    d = np.diff(pen.position, axis=0)
    along_y = (d[:, 0] == 0) & (d[:, 1] != 0)
    lines = np.unique(np.round(pen.position[1:][along_y, 0] * MASTER.scale, 9))
    assert len(lines) >= 8  # 400 s at 0.03 m/s: nine 1.28 m lines of the first pass
    np.testing.assert_allclose(np.diff(lines), 0.05, atol=1e-9)
    yaw = pen.rpy[:, 2]
    assert yaw.max() - yaw.min() > 0.95 * (MASTER.yaw_limits[1] - MASTER.yaw_limits[0])
    period = t[1:][np.diff(np.sign(yaw - yaw.mean())) > 0]
    assert np.median(np.diff(period)) == pytest.approx(3.0, abs=0.01)


def test_random_sweep_is_seeded_and_smooth():
    a = Sweep(MASTER, SweepSettings(strategy="random", seed=1), 120.0)
    b = Sweep(MASTER, SweepSettings(strategy="random", seed=1), 120.0)
    c = Sweep(MASTER, SweepSettings(strategy="random", seed=2), 120.0)
    t = np.arange(0.0, 120.0, 0.001)
    pa = a.pen(t)
    np.testing.assert_array_equal(pa.position, b.pen(t).position)
    assert not np.array_equal(pa.position, c.pen(t).position)
    jump = np.abs(np.diff(pa.position, axis=0)).max()
    assert jump < 0.1 / MASTER.scale * 0.01  # < 1 mm/ms at the slave: no jumps


def test_a_slice_of_time_is_the_same_schedule():
    sweep = Sweep(MASTER, SweepSettings(), 200.0)
    t = np.arange(0.0, 200.0, 0.02)
    whole = sweep.pen(t).position
    np.testing.assert_array_equal(sweep.pen(t[5000:]).position, whole[5000:])


def test_sweep_settings_are_checked():
    with pytest.raises(InvalidSetting):
        SweepSettings(speed=0.0)
    with pytest.raises(InvalidSetting):
        SweepSettings(yaw_span=1.5)
    with pytest.raises(InvalidSetting):
        Sweep(MASTER, SweepSettings(), 0.0)


def test_sweep_operator_plays_the_schedule_until_its_end():
    from sim.sweep import SweepOperator

    sweep = Sweep(MASTER, SweepSettings(strategy="random", seed=3), 2.0)
    operator = SweepOperator(sweep)
    t = np.arange(0.0, 1.0, 0.001)
    pen = operator.act(None, t)
    np.testing.assert_array_equal(pen.position, sweep.pen(t).position)
    assert not operator.finished
    operator.act(None, t + 1.0)  # its last sample is the schedule's last before 2 s
    assert operator.finished
    with pytest.raises(InvalidSetting):
        SweepOperator(sweep, update_hz=0.0)
