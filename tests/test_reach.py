"""The reach check: one scene and controller for every pose, the pen through the master,
and the paper's pick and place from the Expert pose."""

from __future__ import annotations

import math

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from itcm.grid import Grid
from itcm.task import make_task
from itcm.task_settings import TaskSettings
from itcm.taskmap import BasePose
from sim.master import MasterDevice
from sim.reach import (
    ReachCheck,
    approach_phases,
    pick_and_place,
    pick_phases,
    reach_position,
    script_master,
)
from sim.scene import (
    BASE_JOINTS,
    GRIPPER_CLOSED,
    GRIPPER_OPEN,
    SceneSettings,
    base_pose_from_task,
)
from sim.scripted import Phase, ScriptedOperator
from sim.sinks import TRUTH_CUP_TOPIC, BagSink

SCENE = SceneSettings()
GRID = Grid(step=0.05, rot_step=math.pi / 8, z_origin=-0.41)  # as tests/test_task.py
TASK = make_task(TaskSettings(grasp_yaws_deg=(0.0,)), GRID)  # frontal grasp
EXPERT = BasePose(*base_pose_from_task(SCENE.expert_task), SCENE.lift, math.nan)


@pytest.fixture(scope="module")
def check():
    c = ReachCheck(SCENE)
    yield c
    c.close()


def test_a_base_pose_is_set_on_the_loaded_model(check):
    model, controller = check.physics.model, check.slave.controller
    other = BasePose(EXPERT.x - 0.1, EXPERT.y + 0.05, EXPERT.yaw + 0.2, 0.05, math.nan)
    T_world_task = np.eye(4)
    T_world_task[:2, 3] = (0.02, -0.03)
    check.place_robot(other, T_world_task)
    world = other.expressed_in(T_world_task)
    q = check.physics.joint_positions(BASE_JOINTS)
    np.testing.assert_allclose(q, [world.x, world.y, world.yaw], atol=1e-12)
    np.testing.assert_allclose(check.physics.base_pose()[:2, 3], [world.x, world.y], atol=1e-12)
    assert check.physics.joint_positions(("torso_lift_joint",))[0] == pytest.approx(0.05)
    assert check.physics.model is model and check.slave.controller is controller


def test_a_reused_check_gives_the_same_reach_as_a_fresh_one(check):
    reach_position(BasePose(EXPERT.x - 0.1, EXPERT.y, 0.3, 0.05, 0.0), TASK, 0, check=check)
    reused = reach_position(EXPERT, TASK, 0, pick=True, check=check)
    fresh = reach_position(EXPERT, TASK, 0, pick=True, scene=SCENE)
    assert reused == fresh
    (r,) = fresh
    assert r.reached(0.01, math.radians(2.0)) and r.cup_rise > 0.09


def test_pick_and_place_from_the_expert_pose_through_the_master(check, tmp_path):
    bag = BagSink(tmp_path / "bag", 50.0, master_log=True, truth=True)
    placed = pick_and_place(check, EXPERT, TASK, 0, sinks=[bag])
    assert placed.reach.reached() and placed.reach.cup_rise > 0.09
    assert placed.place_radius == pytest.approx(0.06)
    assert placed.inside and placed.cup_distance < 0.02, placed
    seconds = 3 * 2.0 + 1.0 + 2.0 + 2 * 2.0 + 1.0 + 2 * 2.0  # approach, pick, carry, release, away
    assert bag.master_samples == round(seconds * 1000) and bag.joint_states == round(seconds * 50)
    with AnyReader([tmp_path / "bag"]) as reader:
        topics = set(reader.topics)
        cup = [c for c in reader.connections if c.topic == TRUTH_CUP_TOPIC]
        *_, (_, _, raw) = reader.messages(connections=cup)
        last = reader.deserialize(raw, cup[0].msgtype).pose.position
    assert {"/master/pose", "/master/buttons", "/joint_states", "/truth/tcp_pose"} < topics
    T_base_cup = check.physics.in_base(check.physics.cup_pose())
    np.testing.assert_allclose([last.x, last.y, last.z], T_base_cup[:3, 3], atol=1e-6)


def test_the_pen_through_the_master_drives_the_slave_as_its_goals_would(check):
    """Independent of the loop: stepping the slave on the phases' goals directly gives
    the errors the scripted pen gives through the master's mapping (to roundoff)."""
    T_base_task = np.linalg.inv(EXPERT.matrix())
    phases = pick_phases(approach_phases(T_base_task, TASK, 0, 0, 0.15, 2.0), 0.10)
    check.place_robot(EXPERT, np.eye(4))
    direct = {}
    for phase in phases:
        check.physics.set_gripper(GRIPPER_CLOSED if phase.grip else GRIPPER_OPEN, teleport=False)
        for _ in range(round(phase.seconds / check.slave.controller.dt)):
            check.slave.step(phase.T_base_goal)
        direct[phase.name] = (*check.slave.tcp_error(phase.T_base_goal), check.cup_z())
    check.place_robot(EXPERT, np.eye(4))
    looped = check.run(phases)
    for name, (pos, ang, cup_z) in direct.items():
        end = looped[name]
        assert end.position_error == pytest.approx(pos, abs=1e-6), name
        assert end.orientation_error == pytest.approx(ang, abs=1e-6), name
        assert end.cup_z == pytest.approx(cup_z, abs=1e-6), name


def test_the_scripted_pen_reaches_every_goal_through_the_master():
    """Goals far apart and turned past the Touch's yaw stops come out of the master's
    mapping as they went into the script."""
    rng = np.random.default_rng(4)
    goals = np.tile(np.eye(4), (6, 1, 1))
    yaw = np.array([0.0, 2.9, -3.0, 1.0, -1.5, math.pi - 1e-9])
    goals[:, 0, 0], goals[:, 0, 1] = np.cos(yaw), -np.sin(yaw)
    goals[:, 1, 0], goals[:, 1, 1] = np.sin(yaw), np.cos(yaw)
    goals[:, :3, 3] = rng.uniform([-0.5, -1.0, 0.1], [1.5, 1.0, 1.4], (6, 3))
    phases = [Phase(str(i), T, 0.1, False) for i, T in enumerate(goals)]
    settings = script_master(phases)
    t = np.arange(0.0, 0.6, 0.001)
    pen = ScriptedOperator(phases, settings).act(None, t)
    out = MasterDevice(settings).goals(pen, np.eye(4))
    np.testing.assert_allclose(out[::100], goals, atol=1e-12)
