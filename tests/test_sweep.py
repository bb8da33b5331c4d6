"""Sweeps: inside the pen's reach, seeded; the edge operator backs off where the arm
lags, turns the yaw before the line, and its shards are deterministic sessions."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.ndimage import maximum_filter

from itcm.errors import InvalidSetting
from itcm.grid import matrix_from_rpy
from sim.master import MasterDevice, MasterSettings
from sim.sweep import Sweep, SweepSettings

MASTER = MasterSettings()
RASTER_MASTER = MasterSettings(scale=8.0)  # 1.28 m lines
RASTER = SweepSettings(strategy="raster", line_spacing=0.05)


def _run(session, seconds, error_of, period=0.2, rate=1000.0, yaw_lag_of=None):
    """Drive a session in closed loop: `error_of(goals, pen)` gives the error seen at
    the start of each period from the goals of the period before (and `yaw_lag_of`,
    if given, the gripper's yaw lag)."""
    device = MasterDevice(MASTER)
    pens, error, lag = [], 0.0, 0.0
    for start in np.arange(session.start, session.start + seconds, period):
        t = start + np.arange(round(period * rate)) / rate
        pen = session.pen(t, error, lag)
        pens.append(pen)
        error = error_of(device.goal(pen.position, pen.rpy), pen)
        lag = yaw_lag_of(pen) if yaw_lag_of else 0.0
    cat = {f: np.concatenate([getattr(p, f) for p in pens]) for f in ("t", "position", "rpy")}
    coupled = np.concatenate([p.coupled for p in pens])
    goals = device.goal(cat["position"], cat["rpy"])
    return cat, coupled, goals


def test_edge_operator_in_free_reach_sweeps_lines_across_the_device():
    s = SweepSettings()
    session = Sweep(MASTER, s, 600.0).session(0.0)
    pen, coupled, goals = _run(session, 150.0, lambda g, p: 0.0)
    h = MASTER.half_workspace
    assert np.all(np.abs(pen["position"]) <= h + 1e-12)
    np.testing.assert_array_equal(pen["position"][:, 2], 0.0)
    assert not coupled[pen["t"] < s.grab].any() and coupled[pen["t"] >= s.grab].all()
    speed = np.linalg.norm(np.diff(goals[:, :2, 3], axis=0), axis=1) / 1e-3
    assert np.percentile(speed, 99) == pytest.approx(s.speed, rel=1e-3)  # slave m/s
    assert np.ptp(goals[:, 1, 3]) == pytest.approx(2 * h[1] * MASTER.scale)  # whole lines
    x, held = np.unique(np.round(goals[:, 0, 3], 9), return_counts=True)
    lines = x[held > 3000]  # held for over 3 s: a line, not the step between two
    np.testing.assert_allclose(np.diff(lines), s.line_spacing, atol=1e-9)
    yaw = pen["rpy"][:, 2]
    assert np.ptp(yaw) > 0.95 * (MASTER.yaw_limits[1] - MASTER.yaw_limits[0])
    rate = np.abs(np.diff(yaw)) / 1e-3
    assert np.percentile(rate, 99) == pytest.approx(s.yaw_rate, rel=1e-3)


def test_edge_operator_backs_off_where_the_arm_lags():
    """A disc of reach: beyond it the slave falls short by the distance to it."""
    s = SweepSettings()
    centre, radius = np.array([0.45, 0.0]), 0.35

    def error_of(goals, pen):
        return float(max(0.0, np.linalg.norm(goals[-1, :2, 3] - centre) - radius))

    session = Sweep(MASTER, s, 900.0).session(0.0)  # one shard: starts on the middle line
    _, _, goals = _run(session, 900.0, error_of, rate=50.0)
    beyond = np.linalg.norm(goals[:, :2, 3] - centre, axis=1) - radius
    # The operator sees the error a reaction period late and turns the line back
    # `settle` later: the pen overshoots by at most that much travel, and by one
    # step to the next line where the line's end is felt.
    overshoot = s.feel_error + s.speed * (s.settle + 2 * s.reaction) + s.line_spacing
    assert beyond.max() <= overshoot, beyond.max()
    # It still explores the disc: most 5 cm cells inside it are visited.
    cells = {tuple(c) for c in np.floor(goals[:, :2, 3] / 0.05).astype(int)}
    g = np.arange(-0.5, 1.0, 0.05) + 0.025
    inside = [
        (x, y) for x in g for y in g if np.hypot(x - centre[0], y - centre[1]) < radius - 0.05
    ]
    visited = np.mean([tuple(np.floor(np.array(c) / 0.05).astype(int)) in cells for c in inside])
    assert visited > 0.8, visited


def test_edge_operator_turns_the_yaw_back_before_the_line():
    """Yaw beyond 0.5 rad is out of reach everywhere: the swing turns, the lines don't."""
    s = SweepSettings()

    def error_of(goals, pen):
        return 0.1 if pen.rpy[-1, 2] > 0.5 else 0.0

    session = Sweep(MASTER, s, 300.0).session(0.0)
    pen, _, goals = _run(session, 300.0, error_of, rate=100.0)
    yaw = pen["rpy"][:, 2]
    yaw = yaw[np.argmax(yaw <= 0.5) :]  # from the first time it is in reach
    assert yaw.max() <= 0.5 + s.yaw_rate * 2 * s.reaction + 1e-9
    assert yaw.min() < MASTER.yaw_limits[0] + 0.1
    assert np.ptp(goals[:, 1, 3]) == pytest.approx(2 * MASTER.half_workspace[1] * MASTER.scale)


def test_edge_operator_keeps_the_swing_to_the_yaws_the_gripper_follows():
    """The gripper turns no further than 0.5 rad (its wrist at a limit), without a
    position lag: the swing turns back where the gripper's yaw stays behind."""
    s = SweepSettings()

    def yaw_lag_of(pen):
        return float(pen.rpy[-1, 2] - min(pen.rpy[-1, 2], 0.5))

    session = Sweep(MASTER, s, 300.0).session(0.0)
    pen, _, _ = _run(session, 300.0, lambda g, p: 0.0, rate=100.0, yaw_lag_of=yaw_lag_of)
    yaw = pen["rpy"][:, 2]
    yaw = yaw[np.argmax(yaw <= 0.5) :]
    assert yaw.max() <= 0.5 + s.feel_yaw + s.yaw_rate * 2 * s.reaction + 1e-9
    assert yaw.max() > 0.5 + s.feel_yaw  # it turned on the lag it saw, not before
    assert yaw.min() < MASTER.yaw_limits[0] + 0.1
    unseen, _, _ = _run(Sweep(MASTER, s, 300.0).session(0.0), 300.0, lambda g, p: 0.0, rate=100.0)
    assert unseen["rpy"][:, 2].max() > MASTER.yaw_limits[1] - 0.1


def test_edge_sessions_are_seeded_and_shards_start_on_their_own_lines():
    sweep = Sweep(MASTER, SweepSettings(seed=4), 600.0)
    t = np.arange(0.0, 0.2, 1e-3)
    a, b = sweep.session(100.0, 1, 4), sweep.session(100.0, 1, 4)
    np.testing.assert_array_equal(a.pen(t + 100, 0.0).position, b.pen(t + 100, 0.0).position)
    first_x = [sweep.session(0.0, j, 4).pen(t, 0.0).position[0, 0] for j in range(4)]
    assert np.all(np.diff(first_x) > 0.2 * MASTER.workspace[0])  # spread over the depth
    other = Sweep(MASTER, SweepSettings(seed=5), 600.0).session(100.0, 1, 4)
    assert a.pen(t + 100.2, 0.0).rpy[0, 2] != other.pen(t + 100, 0.0).rpy[0, 2]


def test_every_branch_shard_starts_at_the_low_yaw_and_the_others_as_before():
    t = np.arange(0.0, 0.2, 1e-3)
    plain = Sweep(MASTER, SweepSettings(), 600.0)
    branched = Sweep(MASTER, SweepSettings(branch_every=4), 600.0)
    lo = MASTER.yaw_limits[0] * 0.98
    for j in range(8):
        a, b = plain.session(0.0, j, 8).pen(t, 0.0), branched.session(0.0, j, 8).pen(t, 0.0)
        np.testing.assert_array_equal(a.position, b.position)
        if j % 4:
            np.testing.assert_array_equal(a.rpy, b.rpy)
        else:
            assert b.rpy[0, 2] == pytest.approx(lo)
            assert np.all(np.diff(b.rpy[:, 2]) > 0)  # swinging up from the low end
            assert abs(a.rpy[0, 2] - lo) > 0.1


def test_the_low_start_yaw_brings_the_arm_onto_its_other_branch():
    """The thesis' controller run from the home pose toward a shard's first goal: a
    low start yaw turns the shoulder to the right-hand branch (arm_1 past 1.5 rad),
    a start at 0 keeps it on the usual one."""
    from sim.commands.record import record_settings
    from sim.controller import WholeBodyController
    from sim.scene import SceneSettings

    settings = record_settings("scenarios/workspace_sweep.toml")
    device = MasterDevice(settings.master)
    controller = WholeBodyController(settings.controller)
    arm_1, errors = [], []
    for yaw in (settings.master.yaw_limits[0] * 0.98, 0.0):
        goal = device.goal(np.zeros((1, 3)), np.array([[0.0, 0.0, yaw]]))[0]
        controller.reset(settings.lift, np.array(SceneSettings().arm_home))
        for _ in range(round(settings.approach * settings.controller.rate_hz)):
            controller.step(goal)
        arm_1.append(controller.q_arm[0])
        errors.append(controller.error(goal))
    assert arm_1[0] > 1.5 > arm_1[1], arm_1
    assert errors[0].position < 0.005 and errors[0].orientation < np.radians(1.0)


def test_edge_sweep_has_no_open_loop_schedule():
    with pytest.raises(InvalidSetting, match="session"):
        Sweep(MASTER, SweepSettings(), 10.0).pen(np.zeros(3))


@pytest.mark.parametrize("strategy", ["raster", "random"])
def test_open_loop_sweeps_stay_in_the_workspace_and_yaw_range(strategy):
    sweep = Sweep(RASTER_MASTER, SweepSettings(strategy=strategy, seed=3), 300.0)
    pen = sweep.pen(np.arange(0.0, 300.0, 0.05))
    h = RASTER_MASTER.half_workspace
    assert np.all(np.abs(pen.position) <= h + 1e-12)
    assert np.all(pen.rpy[:, 2] >= RASTER_MASTER.yaw_limits[0])
    assert np.all(pen.rpy[:, 2] <= RASTER_MASTER.yaw_limits[1])
    np.testing.assert_array_equal(pen.position[:, 2], 0.0)  # the filter: one plane
    assert pen.coupled.all() and not pen.gripper.any()


def test_raster_speed_spacing_and_yaw_swing():
    s = dataclasses.replace(RASTER, speed=0.03, yaw_period=3.0)
    sweep = Sweep(RASTER_MASTER, s, 400.0)
    t = np.arange(0.0, 400.0, 0.001)
    pen = sweep.pen(t)
    speed = np.linalg.norm(np.diff(pen.position, axis=0), axis=1) / 0.001 * RASTER_MASTER.scale
    assert np.percentile(speed, 99) == pytest.approx(0.03, rel=1e-6)  # slave m/s
    # A full line across the width, lines one slave cell apart.
    assert np.ptp(pen.position[:, 1]) == pytest.approx(2 * RASTER_MASTER.half_workspace[1])
    d = np.diff(pen.position, axis=0)
    along_y = (d[:, 0] == 0) & (d[:, 1] != 0)
    lines = np.unique(np.round(pen.position[1:][along_y, 0] * RASTER_MASTER.scale, 9))
    assert len(lines) >= 8  # 400 s at 0.03 m/s: nine 1.28 m lines of the first pass
    np.testing.assert_allclose(np.diff(lines), 0.05, atol=1e-9)
    yaw = pen.rpy[:, 2]
    assert yaw.max() - yaw.min() > 0.95 * (
        RASTER_MASTER.yaw_limits[1] - RASTER_MASTER.yaw_limits[0]
    )
    period = t[1:][np.diff(np.sign(yaw - yaw.mean())) > 0]
    assert np.median(np.diff(period)) == pytest.approx(3.0, abs=0.01)


def test_random_sweep_is_seeded_and_smooth():
    a = Sweep(RASTER_MASTER, SweepSettings(strategy="random", seed=1), 120.0)
    b = Sweep(RASTER_MASTER, SweepSettings(strategy="random", seed=1), 120.0)
    c = Sweep(RASTER_MASTER, SweepSettings(strategy="random", seed=2), 120.0)
    t = np.arange(0.0, 120.0, 0.001)
    pa = a.pen(t)
    np.testing.assert_array_equal(pa.position, b.pen(t).position)
    assert not np.array_equal(pa.position, c.pen(t).position)
    jump = np.abs(np.diff(pa.position, axis=0)).max()
    assert jump < 0.1 / RASTER_MASTER.scale * 0.01  # < 1 mm/ms at the slave: no jumps


def test_a_slice_of_time_is_the_same_raster_schedule():
    sweep = Sweep(RASTER_MASTER, RASTER, 200.0)
    t = np.arange(0.0, 200.0, 0.02)
    whole = sweep.pen(t).position
    np.testing.assert_array_equal(sweep.pen(t[5000:]).position, whole[5000:])
    session = sweep.session(100.0)
    pen = session.pen(t[5000:5010], 0.0)
    np.testing.assert_array_equal(pen.position, whole[5000:5010])
    assert not pen.coupled.any()  # the operator takes the pen first


def test_sweep_settings_are_checked():
    with pytest.raises(InvalidSetting):
        SweepSettings(speed=0.0)
    with pytest.raises(InvalidSetting):
        SweepSettings(yaw_span=1.5)
    with pytest.raises(InvalidSetting):
        SweepSettings(feel_error=0.0)
    with pytest.raises(InvalidSetting):
        SweepSettings(feel_yaw=-0.1)
    with pytest.raises(InvalidSetting):
        SweepSettings(grab=-1.0)
    with pytest.raises(InvalidSetting):
        SweepSettings(branch_every=-1)
    with pytest.raises(InvalidSetting):
        SweepSettings(revisit=1.0)
    with pytest.raises(InvalidSetting):
        SweepSettings(revisit_yaw=0.0)
    with pytest.raises(InvalidSetting):
        Sweep(MASTER, SweepSettings(), 0.0)


def test_sweep_operator_plays_the_session_until_its_end():
    """Open loop, the operator plays the schedule whatever lag it is told; it reads the
    lag from the percept's truth and reacts every reaction period."""
    from sim.sweep import SweepOperator
    from sim.teleop import MasterState, Percept, Truth

    sweep = Sweep(MASTER, SweepSettings(strategy="random", seed=3), 2.0)
    operator = SweepOperator(sweep.session(0.0), 2.0)
    assert operator.update_hz == pytest.approx(1.0 / sweep.settings.reaction)
    lagging = Truth(np.eye(4), None, np.zeros(17), goal_error=1.0)
    percept = Percept(0.0, MasterState(np.eye(4), False, False, np.zeros(3)), None, lagging)
    t = np.arange(0.0, 1.0, 0.001)
    pen = operator.act(percept, t)
    np.testing.assert_array_equal(pen.position, sweep.pen(t).position)
    assert not operator.finished
    operator.act(percept, t + 1.0)  # its last sample is the schedule's last before 2 s
    assert operator.finished


def test_sweep_operator_sees_the_gripper_yaw_behind_the_pen():
    """The yaw lag it reacts to is the pen's yaw minus the gripper's, seen in the
    percept: with the gripper 0.5 rad behind, the swing turns back toward it."""
    from sim.sweep import SweepOperator

    def yawed(angle):
        T = np.eye(4)
        T[:3, :3] = matrix_from_rpy(np.array([[0.0, 0.0, angle]]))[0]
        return T

    s = SweepSettings()
    yaws = {}
    for gripper in (1.0, 0.5, 1.5):
        session = Sweep(MASTER, s, 100.0).session(0.0)
        operator = SweepOperator(session, 100.0)
        t = 0.6 + np.arange(0.0, s.reaction, 0.001)  # after the grab
        start = operator.act(_percept(yawed(1.0), yawed(1.0)), t).rpy[-1, 2]
        pen = operator.act(_percept(yawed(1.0), yawed(gripper)), t + s.reaction)
        yaws[gripper] = (pen.rpy[-1, 2] - start) / s.reaction
    step = 0.01 / s.reaction * s.yaw_rate  # one 10-ms state step of the period
    assert yaws[0.5] == pytest.approx(-s.yaw_rate, abs=step + 1e-9)  # turned toward it
    assert yaws[1.5] == pytest.approx(s.yaw_rate, abs=step + 1e-9)
    assert abs(yaws[1.0]) == pytest.approx(s.yaw_rate, abs=step + 1e-9)


def _percept(T_m_pen, T_base_tcp):
    from sim.teleop import MasterState, Percept, Truth

    truth = Truth(T_base_tcp, None, np.zeros(17), goal_error=0.0)
    return Percept(0.0, MasterState(T_m_pen, True, False, np.zeros(3)), None, truth)


def _holes(pen, start, end, half, spacing, yaw_bin=np.pi / 8):
    """Yaw bins a place lacks (none within one line spacing, between yaws had there),
    on a grid of half a spacing, from the pen's own samples in [start, end) [s] (no
    lag: the gripper at the pen), counted with sets rather than arrays."""
    keep = (pen["t"] >= start) & (pen["t"] < end)
    ij = np.round((pen["position"][keep, :2] + half) / (spacing / 2)).astype(int)
    b = np.round(pen["rpy"][keep, 2] / yaw_bin).astype(int)
    had = {}
    for (i, j), k in zip(map(tuple, ij), b, strict=True):
        had.setdefault((i, j), set()).add(int(k))
    count = 0
    for i, j in had:
        near = set().union(
            *(had.get((i + di, j + dj), set()) for di in range(-2, 3) for dj in range(-2, 3))
        )
        count += sum(1 for k in range(min(near), max(near) + 1) if k not in near)
    return count


def test_the_revisiting_operator_goes_back_to_the_yaws_its_log_lacks():
    """The arm lags for 0.5 s of every 1.7 s in the first phase: the operator logs
    nothing while it lags and turns the swing back, which leaves yaws out along the
    lines; the second phase, in free reach, goes back to them and fills more of them
    than sweeping on would."""
    seconds, share = 300.0, 0.3
    switch = (1 - share) * seconds

    def error_of(goals, pen):
        return 0.1 if pen.t[-1] < switch and pen.t[-1] % 1.7 < 0.5 else 0.0

    s = SweepSettings(speed=0.045, yaw_rate=2.5, revisit=share)
    on = SweepSettings(speed=0.045, yaw_rate=2.5)
    pen, _, _ = _run(Sweep(MASTER, s, seconds).session(0.0), seconds, error_of, rate=100.0)
    ref, _, _ = _run(Sweep(MASTER, on, seconds).session(0.0), seconds, error_of, rate=100.0)
    first = pen["t"] < switch
    np.testing.assert_array_equal(pen["position"][first], ref["position"][first])  # as before
    h, sp = MASTER.half_workspace[:2], s.line_spacing / MASTER.scale
    lacked = _holes(pen, 0.0, switch, h, sp)
    assert lacked > 50, lacked
    revisited = _holes(pen, 0.0, seconds, h, sp)
    swept_on = _holes(ref, 0.0, seconds, h, sp)
    assert revisited < 0.2 * lacked and revisited < 0.5 * swept_on, (lacked, revisited, swept_on)
    assert np.all(np.abs(pen["position"]) <= MASTER.half_workspace + 1e-12)
    lo, hi = MASTER.yaw_limits
    assert np.all((pen["rpy"][:, 2] >= lo) & (pen["rpy"][:, 2] <= hi))


def test_the_revisiting_operator_gives_up_where_the_arm_lags():
    """A disc of reach: a revisit target the arm lags toward is given up `settle`
    after it was chosen, so the pen stays near the disc in the second phase too."""
    s = SweepSettings(revisit=0.5)
    centre, radius = np.array([0.45, 0.0]), 0.3

    def error_of(goals, pen):
        return float(max(0.0, np.linalg.norm(goals[-1, :2, 3] - centre) - radius))

    pen, _, goals = _run(Sweep(MASTER, s, 600.0).session(0.0), 600.0, error_of, rate=50.0)
    late = pen["t"] >= 300.0
    beyond = np.linalg.norm(goals[late, :2, 3] - centre, axis=1) - radius
    overshoot = s.feel_error + s.speed * (s.settle + 2 * s.reaction) + s.line_spacing
    assert beyond.max() <= overshoot, beyond.max()
    assert np.ptp(goals[late, 1, 3]) > radius  # it moved about, not stuck


def test_with_others_high_the_other_shards_start_in_the_upper_half():
    t = np.arange(0.0, 0.2, 1e-3)
    base = SweepSettings(branch_every=4)
    plain = Sweep(MASTER, base, 600.0)
    high = Sweep(MASTER, dataclasses.replace(base, others_high=True), 600.0)
    lo, hi = (y * 0.98 for y in MASTER.yaw_limits)
    for j in range(8):
        a, b = plain.session(0.0, j, 8).pen(t, 0.0), high.session(0.0, j, 8).pen(t, 0.0)
        np.testing.assert_array_equal(a.position, b.position)
        if j % 4:
            assert b.rpy[0, 2] == pytest.approx((a.rpy[0, 2] + hi) / 2)
            assert b.rpy[0, 2] >= (lo + hi) / 2
        else:
            np.testing.assert_array_equal(a.rpy, b.rpy)


def _lagging_half(goals, pen):
    """The arm lags for 0.5 s of every 1.7 s: the log gets holes along the lines."""
    return 0.1 if pen.t[-1] % 1.7 < 0.5 else 0.0


def test_with_log_gripper_the_operator_logs_where_the_gripper_trails():
    """Along a line (pen y rising) the arm trails the pen by 2 cm: with `log_gripper` the
    logged places lie 2 cm (at the slave; 1.6 steps of the log's grid) behind the
    pen's own."""
    s = SweepSettings(speed=0.045, yaw_rate=2.5, revisit=0.5)
    logs = []
    for log_gripper in (False, True):
        session = Sweep(MASTER, dataclasses.replace(s, log_gripper=log_gripper), 600.0).session(0.0)
        _run(session, 10.0, lambda g, p: 0.02, rate=100.0)
        logs.append(np.argwhere(session.log.any(axis=2)))
    step = s.line_spacing / MASTER.scale / 2  # the log's grid step [m of pen]
    shift = 0.02 / MASTER.scale / step  # [steps]
    plain, lagged = logs
    np.testing.assert_array_equal(np.unique(plain[:, 0]), np.unique(lagged[:, 0]))  # one line
    for end in (np.min, np.max):  # the grid rounds the 1.6 steps to 1 or 2
        assert np.floor(shift) <= end(plain[:, 1]) - end(lagged[:, 1]) <= np.ceil(shift)
    assert len(plain) == len(lagged) > 30


def test_with_log_gripper_the_operator_logs_the_yaw_the_gripper_has():
    """The gripper turns 0.3 rad behind the pen (over `feel_yaw` 0.2: the swing turns
    down, to the low end): the default log holds nothing; with `log_gripper` it holds
    the places it passed at the pen's yaw less 0.3 rad, as the pen's samples give them."""
    s = SweepSettings(speed=0.045, yaw_rate=2.5, revisit=0.5)
    logs = []
    for log_gripper in (False, True):
        settings = dataclasses.replace(s, log_gripper=log_gripper)
        session = Sweep(MASTER, settings, 600.0).session(0.0)
        pen, _, _ = _run(session, 20.0, lambda g, p: 0.0, rate=100.0, yaw_lag_of=lambda p: 0.3)
        logs.append(session.log)
    assert not logs[0].any()
    step, b = s.line_spacing / MASTER.scale / 2, np.pi / 8
    ij = np.round((pen["position"][:, :2] + MASTER.half_workspace[:2]) / step).astype(int)
    bins = np.round((pen["rpy"][:, 2] - 0.3) / b).astype(int) + 5  # bin 0 at −5π/8
    inside = (bins >= 0) & (bins < 11)
    expected = np.zeros_like(logs[1])
    expected[ij[inside, 0], ij[inside, 1], bins[inside]] = True
    assert logs[1].sum() > 20
    np.testing.assert_array_equal(logs[1] & ~expected, False)


def test_with_log_gripper_the_operator_logs_while_the_arm_lags():
    """The arm lags 10 cm (over `feel_error`) for 0.5 s of every 1.7 s: the default log
    skips those stretches, the `log_gripper` log holds them too (moved back by the
    lag), so it has more places, and every place of the default log near one of its."""
    s = SweepSettings(speed=0.045, yaw_rate=2.5, revisit=0.5)
    logs = []
    for log_gripper in (False, True):
        session = Sweep(MASTER, dataclasses.replace(s, log_gripper=log_gripper), 600.0).session(0.0)
        _run(session, 100.0, _lagging_half, rate=100.0)
        logs.append(session.log.any(axis=2))
    plain, seen = logs
    assert seen.sum() > 1.1 * plain.sum() > 100
    shift = int(np.ceil(0.1 / MASTER.scale / (s.line_spacing / MASTER.scale / 2)))  # steps
    near = maximum_filter(seen, size=2 * shift + 1)
    assert np.all(near[plain])
