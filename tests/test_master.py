"""The virtual master: static scaled mapping, recording filter, clamping, clutch."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from itcm.errors import InvalidSetting
from sim.master import MasterDevice, MasterSettings, PenSamples


def _samples(position, rpy, coupled):
    n = len(position)
    return PenSamples(
        t=np.arange(n) / 1000.0,
        position=np.asarray(position, float),
        rpy=np.asarray(rpy, float),
        coupled=np.asarray(coupled, bool),
        gripper=np.zeros(n, bool),
    )


def test_mapping_is_static_and_scaled(rng):
    s = dataclasses.replace(MasterSettings(), filter=False)
    device = MasterDevice(s)
    p = rng.uniform(-s.half_workspace, s.half_workspace, (50, 3))
    rpy = rng.uniform(-0.5, 0.5, (50, 3))
    T = device.goal(p, rpy)
    np.testing.assert_allclose(T[:, :3, 3], np.asarray(s.slave_origin) + s.scale * p)
    R = Rotation.from_euler("ZYX", rpy[:, ::-1]).as_matrix()
    np.testing.assert_allclose(T[:, :3, :3], R, atol=1e-12)
    np.testing.assert_array_equal(device.goal(p, rpy), T)  # same pen pose, same goal


def test_recording_filter_fixes_height_roll_and_pitch(rng):
    s = MasterSettings()
    p = rng.uniform(-s.half_workspace, s.half_workspace, (20, 3))
    rpy = rng.uniform(-0.5, 0.5, (20, 3))
    T = MasterDevice(s).goal(p, rpy)
    np.testing.assert_allclose(T[:, 2, 3], s.filter_height)
    np.testing.assert_allclose(T[:, :3, 2], np.tile([0, 0, 1], (20, 1)), atol=1e-12)  # level
    np.testing.assert_allclose(np.arctan2(T[:, 1, 0], T[:, 0, 0]), rpy[:, 2], atol=1e-12)


def test_pen_is_held_inside_its_workspace_and_yaw_range():
    s = MasterSettings()
    T = MasterDevice(s).goal(np.array([[1.0, -1.0, 0.0]]), np.array([[0.0, 0.0, 3.0]]))
    h = s.half_workspace
    np.testing.assert_allclose(
        T[0, :2, 3], np.asarray(s.slave_origin[:2]) + s.scale * h[:2] * [1, -1]
    )
    assert np.arctan2(T[0, 1, 0], T[0, 0, 0]) == pytest.approx(s.yaw_limits[1])


def test_clutch_holds_the_last_coupled_goal():
    device = MasterDevice()
    hold = np.eye(4)
    hold[:3, 3] = [0.3, 0.3, 0.3]
    x = np.linspace(-0.03, 0.03, 6)
    pen = _samples(np.c_[x, np.zeros((6, 2))], np.zeros((6, 3)), [0, 1, 1, 0, 0, 1])
    goals = device.goals(pen, hold)
    mapped = device.goal(pen.position, pen.rpy)
    np.testing.assert_array_equal(goals[0], hold)  # before the first coupling
    np.testing.assert_array_equal(goals[1:3], mapped[1:3])
    np.testing.assert_array_equal(goals[3], mapped[2])  # uncoupled: the goal stays
    np.testing.assert_array_equal(goals[4], mapped[2])
    np.testing.assert_array_equal(goals[5], mapped[5])


def test_settings_are_checked():
    with pytest.raises(InvalidSetting):
        MasterSettings(scale=0.0)
    with pytest.raises(InvalidSetting):
        MasterSettings(yaw_limits=(1.0, -1.0))
