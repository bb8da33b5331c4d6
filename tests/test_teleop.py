"""The one teleoperation loop: deterministic, resumable, every period to every sink,
percepts that are copies, the head camera's frame and the master's force feedback."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from itcm.errors import InvalidSetting
from itcm.grid import Grid
from itcm.task import make_task
from itcm.task_settings import TaskSettings
from itcm.taskmap import BasePose
from sim.master import MasterDevice, MasterSettings
from sim.physics import Physics
from sim.reach import ReachCheck, approach_phases, pick_phases, script_master
from sim.scene import SceneSettings, base_pose_from_task
from sim.scripted import Phase, ScriptedOperator
from sim.sinks import MetricsSink
from sim.slave import Slave
from sim.sweep import Sweep, SweepOperator, SweepSettings
from sim.teleop import LoopSettings, Percept, TeleopLoop

FREE = SceneSettings(furniture=False, base_pose=(0.0, 0.0, 0.0))
RANDOM = SweepSettings(strategy="random", seed=3, grab=0.0)  # coupled from the start
GRID = Grid(step=0.05, rot_step=math.pi / 8, z_origin=-0.41)  # as tests/test_task.py


class Trace:
    """A sink keeping what it saw each period."""

    def __init__(self) -> None:
        self.periods: list[int] = []
        self.stamps: list[int] = []
        self.q: list[np.ndarray] = []
        self.pen_t: list[np.ndarray] = []
        self.window_ends = 0
        self.closed = False

    def period(self, loop: TeleopLoop) -> None:
        self.periods.append(loop.periods)
        self.stamps.append(loop.stamp_ns)
        self.q.append(loop.physics.joint_positions())
        self.pen_t.append(loop.period_pen.t)
        self.window_ends += loop.window_end

    def close(self) -> None:
        self.closed = True


class Watcher:
    """A sweep operator that keeps the percepts it was handed."""

    def __init__(self, sweep: Sweep, update_hz: float) -> None:
        self.inner = SweepOperator(sweep.session(0.0), sweep.duration)
        self.update_hz = update_hz
        self.percepts: list[Percept] = []

    def act(self, percept: Percept, t: np.ndarray):
        self.percepts.append(percept)
        return self.inner.act(percept, t)

    @property
    def finished(self) -> bool:
        return self.inner.finished


@pytest.fixture(scope="module")
def free_physics():
    physics = Physics(FREE)
    yield physics
    physics.close()


def _loop(physics: Physics, sinks=(), update_hz: float = 5.0, settings=None):
    physics.reset()
    master = MasterSettings()
    operator = Watcher(Sweep(master, RANDOM, 60.0), update_hz)
    return TeleopLoop(operator, MasterDevice(master), Slave(physics), sinks, settings)


def test_same_operator_same_trajectory(free_physics):
    runs = []
    for _ in range(2):
        trace = Trace()
        with _loop(free_physics, [trace]) as loop:
            loop.run(1.0)
        runs.append(np.array(trace.q))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert np.ptp(runs[0], axis=0).max() > 0.01  # the arm did move


def test_snapshot_resumes_the_identical_continuation(free_physics):
    loop = _loop(free_physics)
    loop.run(0.6)
    state = loop.snapshot()
    continuations = []
    for _ in range(2):
        trace = Trace()
        loop.sinks = (trace,)
        loop.restore(state)
        loop.run(0.6)
        continuations.append((np.array(trace.q), trace.stamps, free_physics.get_state()))
    (qa, sa, pa), (qb, sb, pb) = continuations
    np.testing.assert_array_equal(qa, qb)
    assert sa == sb and sa[0] == round(0.62 * 1e9)
    np.testing.assert_array_equal(pa, pb)


def test_every_sink_sees_every_period(free_physics):
    a, b = Trace(), Trace()
    with _loop(free_physics, [a, b], update_hz=5.0) as loop:
        seconds = loop.run(1.02)  # 51 periods: five whole windows of 10 and one of 1
    assert a.closed and b.closed
    assert seconds == pytest.approx(1.02) and loop.periods == 51
    assert a.periods == b.periods == list(range(1, 52))
    np.testing.assert_array_equal(np.diff(a.stamps), 20_000_000)
    assert a.window_ends == 6
    pen_t = np.concatenate(a.pen_t)  # each period its 20 pen samples, none twice
    assert all(len(t) == 20 for t in a.pen_t)
    np.testing.assert_allclose(pen_t, np.arange(51 * 20) / 1000.0, atol=1e-12)


def test_percepts_are_copies_not_views_of_the_simulator(free_physics):
    loop = _loop(free_physics)
    loop.run(0.4)
    first = loop.operator.percepts[0]
    kept = {
        "q": first.truth.q.copy(),
        "tcp": first.truth.T_base_tcp.copy(),
        "pen": first.master.T_m_pen.copy(),
    }
    d = free_physics.data
    buffers = (d.qpos, d.qvel, d.xpos, d.xmat, d.site_xpos, d.site_xmat, d.ctrl)
    for p in loop.operator.percepts:
        for array in (p.truth.q, p.truth.T_base_tcp, p.master.T_m_pen, p.master.force_m):
            assert not any(np.shares_memory(array, buf) for buf in buffers)
    assert first.truth.T_base_cup is None  # no cup in free space
    np.testing.assert_array_equal(first.truth.q, kept["q"])  # unchanged by the steps
    np.testing.assert_array_equal(first.truth.T_base_tcp, kept["tcp"])
    assert not np.array_equal(loop.operator.percepts[-1].truth.q, kept["q"])
    # the master state of an update is the last pen sample of the window before
    last = loop.operator.percepts[-1].master
    pen = loop.window_pen  # the final window's samples; the percept saw the one before
    assert last.coupled and not last.gripper
    assert not np.array_equal(last.T_m_pen, pen.poses()[-1])


def test_update_rate_must_give_whole_periods(free_physics):
    with pytest.raises(InvalidSetting, match="operator update"):
        _loop(free_physics, update_hz=7.0)
    with pytest.raises(InvalidSetting, match="master rate"):
        physics = free_physics
        operator = SweepOperator(Sweep(MasterSettings(), RANDOM, 10.0).session(0.0), 10.0)
        TeleopLoop(operator, MasterDevice(MasterSettings(rate_hz=1010.0)), Slave(physics))


def test_head_camera_frame_sees_the_cup_where_its_pose_projects_it():
    """Perception on: RGB and segmentation at each update; the cup's centre, projected
    with the frame's own pose and field of view, lands on a pixel of a cup geom."""
    check = ReachCheck()
    try:
        physics = check.physics
        T_goal = physics.in_base(physics.tcp_pose())
        phases = [Phase("hold", T_goal, 0.2, False)]
        settings = script_master(phases)
        seen = []

        class Looker(ScriptedOperator):
            def act(self, percept, t):
                seen.append(percept)
                return super().act(percept, t)

        operator = Looker(phases, settings, update_hz=10.0)
        loop = TeleopLoop(operator, MasterDevice(settings), check.slave, (), LoopSettings(True))
        loop.run(0.2)
        assert len(seen) == 2
        cam = seen[-1].camera
        assert cam.rgb.shape == (480, 640, 3) and cam.segmentation.shape == (480, 640, 2)
        p_cam = np.linalg.solve(cam.T_base_cam, seen[-1].truth.T_base_cup @ [0, 0, 0.045, 1])
        f = 240 / math.tan(cam.fovy / 2)  # focal length [px] of the 480-px-high image
        u, v = 320 + f * p_cam[0] / p_cam[2], 240 + f * p_cam[1] / p_cam[2]
        geom_id, geom_type = cam.segmentation[round(v), round(u)]
        assert geom_type == 5  # mjOBJ_GEOM
        assert physics.model.geom(int(geom_id)).name.startswith("cup_")
        assert not np.shares_memory(cam.rgb, physics.render())
        now = loop.percept().camera
        loop.settings = LoopSettings(perception=True, perception_rgb=False)
        only = loop.percept().camera
        assert only.rgb.shape == (0, 0, 3)
        np.testing.assert_array_equal(only.segmentation, now.segmentation)
    finally:
        check.close()


def test_master_feels_the_weight_of_the_lifted_cup():
    """Held still after the lift, the gripper carries the cup: the contact force on it
    is the cup's weight, downward in the master frame (base_footprint's axes)."""
    scene = SceneSettings()
    check = ReachCheck(scene)
    try:
        task = make_task(TaskSettings(grasp_yaws_deg=(0.0,)), GRID)
        base = _expert()
        check.place_robot(base, np.eye(4))
        T_base_task = np.linalg.inv(base.matrix())
        phases = pick_phases(approach_phases(T_base_task, task, 0, 0, 0.15, 2.0), 0.10)
        phases.append(Phase("hold", phases[-1].T_base_goal, 1.0, True))
        settings = script_master(phases)
        operator = ScriptedOperator(phases, settings)
        big = LoopSettings(force_scale=1.0, force_limit=1e3)
        loop = TeleopLoop(operator, MasterDevice(settings), check.slave, (), big)
        loop.run(operator.duration)
        f = loop.force_m()
        weight = scene.cup.mass * 9.81
        assert check.cup_z() > scene.table.height + 0.08  # lifted
        np.testing.assert_allclose(f, [0.0, 0.0, -weight], atol=0.05 * weight)
        limited = dataclasses.replace(big, force_scale=0.5, force_limit=1.0)
        loop.settings = limited
        np.testing.assert_allclose(np.linalg.norm(loop.force_m()), 1.0)
    finally:
        check.close()


def _expert() -> BasePose:
    s = SceneSettings()
    return BasePose(*base_pose_from_task(s.expert_task), s.lift, math.nan)


def test_metrics_sink_measures_the_pen_and_tcp_paths(free_physics):
    """The pen jumps once between two held poses: its path is that jump exactly; the
    TCP follows along at least the goals' distance and ends on the goal."""
    free_physics.reset()
    slave = Slave(free_physics)
    T_a = free_physics.in_base(free_physics.tcp_pose())
    T_b = T_a.copy()
    T_b[:3, 3] += [0.05, -0.10, 0.05]
    phases = [Phase("a", T_a, 0.4, False), Phase("b", T_b, 1.6, False)]
    settings = script_master(phases)
    metrics = MetricsSink()
    loop = TeleopLoop(ScriptedOperator(phases, settings), MasterDevice(settings), slave, [metrics])
    with loop:
        loop.run(2.0)
    summary = metrics.summary()
    jump = np.linalg.norm(T_b[:3, 3] - T_a[:3, 3]) / settings.scale
    assert summary["pen_path_m"] == pytest.approx(jump, rel=1e-12)
    distance = float(np.linalg.norm(T_b[:3, 3] - T_a[:3, 3]))
    assert distance - 0.01 <= summary["tcp_path_m"] <= 1.5 * distance
    assert summary["tracking_error_m"] < 0.01 < summary["max_tracking_error_m"]
    assert summary["max_force_n"] == 0.0  # free space: nothing touched
