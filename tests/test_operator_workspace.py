"""The pen's workspace edge and what touch tells the operator."""

from __future__ import annotations

import numpy as np
import pytest

from sim.operator.touch import (
    TouchSettings,
    back_off,
    felt,
    palm_contact,
    pressed_down,
    pushed_down,
)
from sim.operator.workspace import WorkspaceSettings, limit_move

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
