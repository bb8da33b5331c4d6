"""The pen's workspace edge, the operator's clutch strokes, and what touch tells it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from sim.master import Clutch, MasterDevice
from sim.operator.frames import FrameSettings
from sim.operator.human import HumanOperator, OperatorSettings, SceneKnowledge
from sim.operator.participant import Participant
from sim.operator.touch import (
    TouchSettings,
    back_off,
    felt,
    palm_contact,
    pressed_down,
    pushed_down,
)
from sim.operator.trial import TRIAL_MASTER
from sim.operator.workspace import WorkspaceSettings, limit_move, recentre
from sim.teleop import MasterState, Percept, Truth

HALF = np.array([0.035, 0.08, 0.06])


def test_move_inside_is_kept():
    delta, cut = limit_move(WorkspaceSettings(), HALF, np.zeros(3), np.array([0.01, 0.02, 0.0]))
    np.testing.assert_allclose(delta, [0.01, 0.02, 0.0])
    assert not cut


def test_move_past_the_edge_stops_at_it():
    delta, cut = limit_move(
        WorkspaceSettings(0.005), HALF, np.zeros(3), np.array([0.06, 0.03, 0.0])
    )
    assert cut
    np.testing.assert_allclose(delta, np.array([0.06, 0.03, 0.0]) * (0.03 / 0.06))


def test_recentre_centres_the_rest_of_the_move_inside_the_box():
    w = WorkspaceSettings(0.005)
    np.testing.assert_allclose(recentre(w, HALF, np.array([0.04, 0.0, -0.02])), [-0.02, 0, 0.01])
    np.testing.assert_allclose(recentre(w, HALF, np.array([0.2, -0.3, 0.0])), [-0.03, 0.075, 0])


def _transfer(indexing: bool, distance: float) -> HumanOperator:
    """An operator transferring a held cup `distance` [m] straight ahead (+x) from the
    pen's centre, with or without the master's indexing."""
    s = dataclasses.replace(OperatorSettings(), frames=FrameSettings(enabled=False))
    master = dataclasses.replace(TRIAL_MASTER, indexing=indexing)
    knowledge = SceneKnowledge(gripper=(1,), cup=(2,), place_marker=(3,), table=(4,), robot=(1,))
    op = HumanOperator(s, Participant(0), 1, master, knowledge, 3)
    start = np.asarray(master.slave_origin)
    op.a, op.gripper, op.coupled = np.array([1.0, 0.0, 0.0]), True, True
    op.held_z = start[2] - s.strategy.transfer_height
    op.place = start + np.array([distance, 0.0, -0.2])
    op._enter("transfer", 0.0)
    return op


def _drive(op: HumanOperator, seconds: float) -> tuple[np.ndarray, np.ndarray]:
    """Run the operator through its master against an ideal slave (the gripper seen where
    the goal is, at once); the goals (N, 3) [m] and coupling buttons (N,) at 1 kHz."""
    device, clutch = MasterDevice(op.master), Clutch(has_coupled=True, coupled=True)
    hold = device.goal(np.zeros((1, 3)), np.zeros((1, 3)))[0]
    nan = Truth(np.full((4, 4), np.nan), None, np.full(17, np.nan))
    goals, buttons = [], []
    op.gripper_belief = hold[:3, 3].copy()
    for k in range(round(seconds * op.update_hz)):
        t = k / op.update_hz + np.arange(100) / 1000.0
        percept = Percept(t[0], MasterState(np.eye(4), op.coupled, True, np.zeros(3)), None, nan)
        pen = op.act(percept, t)
        window, clutch = device.map_window(pen, hold, clutch)
        hold = window[-1]
        seen = hold[:3, 3].copy() if op.coupled else None
        before = op.gripper_belief
        op.moved = np.inf if before is None or seen is None else np.linalg.norm(seen - before)
        op.gripper_belief = seen
        goals.append(window[:, :3, 3])
        buttons.append(pen.coupled)
        if op.phase != "transfer":
            break
    return np.concatenate(goals), np.concatenate(buttons)


def test_a_target_beyond_the_pen_is_reached_by_clutch_strokes():
    """A transfer 2.2 m ahead, the pen's depth spanning 0.9 m at the slave (less the
    margins): with indexing the operator strokes to the edge, clutches (the coupling
    button released, the pen back, pressed again) and goes on, reaching the target with
    ≥ 2 clutches, the goal never jumping; with the static map it stops at the edge."""
    distance = 2.2
    op = _transfer(True, distance)
    goals, coupled = _drive(op, 40.0)
    target = op._place_point() + np.array([0.0, 0.0, op.settings.strategy.transfer_height])
    inner = (np.asarray(TRIAL_MASTER.workspace) / 2 - op.settings.workspace.margin)[0]
    strokes = np.ceil((distance - TRIAL_MASTER.scale * inner) / (2 * TRIAL_MASTER.scale * inner))
    assert op.phase == "lower"  # the transfer's target reached
    assert np.linalg.norm(goals[-1] - target) <= op.settings.strategy.coarse
    np.testing.assert_allclose(op.expected_gripper(), goals[-1], atol=1e-9)  # knows its offset
    assert strokes == 2 and strokes <= op.outcome.clutches <= strokes + 2
    toggles = np.diff(coupled.astype(int))
    assert (toggles == -1).sum() == (toggles == 1).sum() == op.outcome.clutches
    step = np.linalg.norm(np.diff(goals, axis=0), axis=1)
    assert step.max() <= 2 * op.movement.max_speed / 1000.0  # no jump: at the arm's pace
    run = np.r_[0, np.cumsum(toggles != 0)]  # uncoupled, the slave holds, each time
    for k in np.unique(run[~coupled]):
        assert np.ptp(goals[run == k], axis=0).max() == 0.0

    static = _transfer(False, distance)
    goals, coupled = _drive(static, 30.0)
    assert static.outcome.clutches == 0 and static.outcome.edge_hits > 10
    assert static.outcome.gave_up == "stuck in transfer for 25 s"
    assert coupled[: round(1000 * 25.0)].all()  # coupled until it gave up
    reach = TRIAL_MASTER.slave_origin[0] + TRIAL_MASTER.scale * TRIAL_MASTER.workspace[0] / 2
    assert goals[:, 0].max() <= reach + 1e-9


def test_touch_threshold_and_direction():
    s = TouchSettings(threshold=0.5)
    assert not felt(s, np.array([0.3, 0.3, 0.0]))
    assert felt(s, np.array([0.0, 0.0, 0.6])) and pushed_down(s, np.array([0.0, 0.1, 0.6]))
    assert not pushed_down(s, np.array([-0.6, 0.0, 0.1]))
    assert pressed_down(s, np.array([0.5, 0.0, -0.6])) and not pressed_down(s, [0.0, 0.0, 0.6])
    assert not pressed_down(s, np.array([0.0, 0.0, -0.4]))  # not felt


def test_back_off_shifts_the_way_it_was_pushed():
    s = TouchSettings(back_off=0.03)
    a = np.array([1.0, 0.0, 0.0])
    np.testing.assert_allclose(back_off(s, np.array([-2.0, 0.0, 0.0]), a), [-0.03, 0.0, 0.0])
    move = back_off(s, np.array([-2.0, -1.0, 0.0]), a)
    np.testing.assert_allclose(move, [-0.03, -0.015, 0.0])
    assert move[1] == pytest.approx(-0.5 * s.back_off)


def test_palm_contact_is_a_push_straight_back():
    s = TouchSettings(threshold=0.5)
    a = np.array([0.6, 0.8, 0.0])
    assert palm_contact(s, -2.0 * a + [0.0, 0.0, 0.5], a, 0.3)  # back, a little up
    side = np.array([-0.8, 0.6, 0.0])
    assert palm_contact(s, -2.0 * a + 0.5 * side, a, 0.3)  # across 0.25 of back
    assert not palm_contact(s, -2.0 * a + 0.7 * side, a, 0.3)  # a finger: pushed aside
    assert not palm_contact(s, -0.5 * a + [0.0, 0.0, 2.0], a, 0.3)  # mostly up: the table
    assert not palm_contact(s, 2.0 * a, a, 0.3)  # pulled forward
    assert not palm_contact(s, -0.3 * a, a, 0.3)  # not felt
