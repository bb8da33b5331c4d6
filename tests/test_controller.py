"""Whole-body controller: tracking in the physics, position before orientation."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from itcm.errors import InvalidSetting
from itcm.robot import ARM_JOINTS, LIFT_JOINT, TCP_FRAME
from sim.controller import ControllerSettings
from sim.physics import Physics
from sim.scene import SceneSettings
from sim.slave import Slave

FREE_SPACE = SceneSettings(furniture=False, base_pose=(0.0, 0.0, 0.0))
LIFT = FREE_SPACE.lift


@pytest.fixture(scope="module")
def physics():
    p = Physics(FREE_SPACE)
    yield p
    p.close()


def _reachable_goals(kin, rng, n):
    """Goals made by FK of in-limit configurations in front of the robot, each paired
    with a start configuration 0.25 rad away (an operator's step)."""
    pairs = []
    while len(pairs) < n:
        q = rng.uniform(kin.arm_lower + 0.3, kin.arm_upper - 0.3)
        T = kin.fk(TCP_FRAME, q, LIFT)
        if T[0, 3] > 0.45 and 0.3 < T[2, 3] < 1.0 and T[1, 3] < 0.1:
            start = np.clip(q + rng.uniform(-0.25, 0.25, 7), kin.arm_lower, kin.arm_upper)
            pairs.append((start, T))
    return pairs


def test_reachable_goals_tracked_within_1cm_2deg_in_1s(physics, kin, rng):
    worst = (0.0, 0.0)
    for start, T_goal in _reachable_goals(kin, rng, 6):
        physics.set_joints({LIFT_JOINT: LIFT} | dict(zip(ARM_JOINTS, start, strict=True)))
        physics.forward()
        pos, ang = Slave(physics).hold(T_goal, 1.0)
        worst = (max(worst[0], pos), max(worst[1], ang))
    assert worst[0] < 0.01, worst
    assert worst[1] < np.radians(2.0), worst


def test_unreachable_goal_keeps_position_before_orientation(physics, kin):
    T_goal = np.eye(4)
    T_goal[:3, :3] = Rotation.from_euler("y", -np.pi / 2).as_matrix()  # pointing up
    T_goal[:3, 3] = [1.3, -0.2, 0.6]  # beyond the arm's reach
    errors = {}
    for name, (wp, wo) in {"position_first": (1.0, 0.05), "orientation_first": (0.01, 1.0)}.items():
        physics.reset()
        settings = dataclasses.replace(ControllerSettings(), position_cost=wp, orientation_cost=wo)
        errors[name] = Slave(physics, settings).hold(T_goal, 4.0)
    assert errors["position_first"][0] < errors["orientation_first"][0] - 0.02, errors
    assert errors["orientation_first"][1] < errors["position_first"][1], errors


def test_lift_frozen_unless_solved_for(physics):
    T_goal = np.eye(4)
    T_goal[:3, 3] = [0.6, -0.3, 1.05]  # high: the lift helps
    heights = {}
    for use_lift in (False, True):
        physics.reset()
        slave = Slave(physics, ControllerSettings(use_lift=use_lift))
        slave.hold(T_goal, 2.0)
        heights[use_lift] = slave.controller.lift
    assert heights[False] == pytest.approx(LIFT, abs=1e-9)
    assert heights[True] > LIFT + 0.02


def test_controller_settings_are_checked():
    with pytest.raises(InvalidSetting, match="frame"):
        ControllerSettings(frame="arm_tool_link")
    with pytest.raises(InvalidSetting, match="posture"):
        ControllerSettings(posture=(0.0,))
