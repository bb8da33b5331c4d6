"""The virtual master: static scaled mapping, recording filter, clamping, clutch, indexing."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from itcm.errors import InvalidSetting
from sim.master import Clutch, MasterDevice, MasterSettings, PenSamples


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


def _clutch_stroke() -> PenSamples:
    """Coupled, the pen 3 cm forward; uncoupled, back to −2 cm and 1 cm left; re-coupled,
    2 cm forward again (every 10th sample a button change)."""
    x = np.r_[np.linspace(0.0, 0.03, 10), np.linspace(0.03, -0.02, 10), np.linspace(-0.02, 0.0, 10)]
    y = np.r_[np.zeros(10), np.linspace(0.0, 0.01, 10), np.full(10, 0.01)]
    coupled = np.r_[np.ones(10), np.zeros(10), np.ones(10)]
    return _samples(np.c_[x, y, np.zeros(30)], np.zeros((30, 3)), coupled)


def test_indexing_keeps_the_goal_across_a_clutch():
    """Uncouple → pen moved back → re-couple: with indexing the goal holds, then goes on
    from where it held (scale × the pen's moves since the re-coupling); the static map
    jumps to the pen's goal."""
    s = dataclasses.replace(MasterSettings(), filter=False, indexing=True)
    pen = _clutch_stroke()
    hold = np.eye(4)
    goals, clutch = MasterDevice(s).map_window(pen, hold, Clutch())
    static = MasterDevice(dataclasses.replace(s, indexing=False)).goals(pen, hold)
    mapped = MasterDevice(s).goal(pen.position, pen.rpy)
    np.testing.assert_array_equal(goals[:10], mapped[:10])  # the first coupling: static
    np.testing.assert_allclose(goals[10:21, :3, 3], np.tile(mapped[9, :3, 3], (11, 1)))
    moved = s.scale * (pen.position[20:] - pen.position[20])
    np.testing.assert_allclose(goals[20:, :3, 3], mapped[9, :3, 3] + moved, atol=1e-12)
    step = np.linalg.norm(np.diff(goals[:, :3, 3], axis=0), axis=1)
    assert step.max() <= s.scale * 0.03 / 9 + 1e-9  # continuous: no step beyond the pen's
    jump = np.linalg.norm(static[20, :3, 3] - static[19, :3, 3])
    assert jump == pytest.approx(s.scale * np.hypot(0.05, 0.01), rel=0.01)  # static: jumps
    np.testing.assert_array_equal(static[20:], mapped[20:])
    expected = s.scale * (pen.position[9] - pen.position[20])
    np.testing.assert_allclose(clutch.offset, expected, atol=1e-12)
    assert clutch.coupled and clutch.has_coupled


def test_indexing_is_the_same_in_windows_as_at_once():
    """The clutch state carries the offset and the button across windows: split at any
    sample, the goals are those of one window."""
    s = dataclasses.replace(MasterSettings(), filter=False, indexing=True)
    device = MasterDevice(s)
    pen, hold = _clutch_stroke(), np.eye(4)
    whole, _ = device.map_window(pen, hold, Clutch())
    for cut in (5, 10, 20, 21):
        first, clutch = device.map_window(pen.at(slice(0, cut)), hold, Clutch())
        rest, _ = device.map_window(pen.at(slice(cut, None)), first[-1], clutch)
        np.testing.assert_allclose(np.concatenate([first, rest]), whole, atol=1e-12)


def test_without_indexing_the_window_is_the_static_clutch():
    device = MasterDevice(dataclasses.replace(MasterSettings(), filter=False))
    pen, hold = _clutch_stroke(), np.eye(4)
    clutch = Clutch(np.array([0.1, 0.2, 0.3]), True, True)
    goals, after = device.map_window(pen, hold, clutch)
    np.testing.assert_array_equal(goals, device.goals(pen, hold))
    assert after is clutch


def test_settings_are_checked():
    with pytest.raises(InvalidSetting):
        MasterSettings(scale=0.0)
    with pytest.raises(InvalidSetting):
        MasterSettings(yaw_limits=(1.0, -1.0))


class _Stroker:
    """An operator that moves the pen 2 cm forward coupled (0–0.5 s), back uncoupled
    (0.5–1.0 s) and forward coupled again (1.0–1.5 s)."""

    update_hz = 10.0

    def act(self, percept, t: np.ndarray) -> PenSamples:
        phase = np.clip(t / 0.5, 0.0, 3.0)
        x = 0.02 * np.where(phase < 1, phase, np.where(phase < 2, 2 - phase, phase - 2))
        coupled = (phase < 1) | (phase >= 2)
        return _samples(np.c_[x, np.zeros((len(t), 2))], np.zeros((len(t), 3)), coupled)

    @property
    def finished(self) -> bool:
        return False


class _Goals:
    def __init__(self) -> None:
        self.goals: list[np.ndarray] = []

    def period(self, loop) -> None:
        self.goals.append(loop.goal[:3, 3].copy())

    def close(self) -> None:
        return None


def test_the_loop_goes_on_from_the_held_goal_with_indexing():
    """Through `TeleopLoop` (its windows, its snapshot): with indexing the commanded goal
    steps no more than the pen moves per period across the re-coupling at 1.0 s; the
    static map jumps back by the 2 cm the pen went back uncoupled."""
    from sim.physics import Physics
    from sim.scene import SceneSettings
    from sim.slave import Slave
    from sim.teleop import TeleopLoop

    physics = Physics(SceneSettings(furniture=False, base_pose=(0.0, 0.0, 0.0)))
    runs = {}
    for indexing in (False, True):
        physics.reset()
        s = dataclasses.replace(MasterSettings(), indexing=indexing)
        sink = _Goals()
        with TeleopLoop(_Stroker(), MasterDevice(s), Slave(physics), [sink]) as loop:
            loop.run(0.8)
            state, k = loop.snapshot(), len(sink.goals)
            loop.run(0.7)
            after = np.array(sink.goals[k:])
            loop.restore(state)
            sink.goals = sink.goals[:k]
            loop.run(0.7)
            dt = loop.dt
        np.testing.assert_array_equal(np.array(sink.goals[k:]), after)  # the clutch restored
        runs[indexing] = np.array(sink.goals)
    physics.close()
    per_period = s.scale * 0.02 / 0.5 * dt * (1 + 1e-9)  # the pen's speed × the period
    static, indexed = runs[False], runs[True]
    recouple = round(1.0 / dt)
    assert len(indexed) == round(1.5 / dt)
    assert np.abs(np.diff(indexed[:, 0])).max() <= per_period
    assert indexed[recouple, 0] - indexed[recouple - 1, 0] == pytest.approx(0.0, abs=1e-12)
    jump = static[recouple, 0] - static[recouple - 1, 0]
    assert jump == pytest.approx(-s.scale * 0.02, abs=per_period)
    offset = indexed[recouple - 1, 0] - static[recouple, 0]  # the held less the pen's goal
    assert offset == pytest.approx(s.scale * 0.02, abs=per_period)
    np.testing.assert_allclose(indexed[recouple:, 0] - static[recouple:, 0], offset, atol=1e-12)
