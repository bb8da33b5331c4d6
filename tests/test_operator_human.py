"""The simulated operator never reads the truth; its trials repeat exactly."""

from __future__ import annotations

import dataclasses
import filecmp
import json

import numpy as np
import pytest

from itcm.taskmap import BasePose
from sim.master import MasterDevice
from sim.operator import strategy as strat
from sim.operator.frames import FrameSettings
from sim.operator.human import HumanOperator, OperatorSettings, SceneKnowledge
from sim.operator.participant import Participant
from sim.operator.trial import (
    TRIAL_MASTER,
    SegmentationLoop,
    TrialScenario,
    TrialSettings,
    resolve_pose,
    run_trial,
    scene_knowledge,
)
from sim.physics import Physics
from sim.scene import SceneSettings, base_pose_from_task
from sim.slave import Slave
from sim.teleop import LoopSettings, MasterState, Percept, Truth

EXPERT = BasePose(*base_pose_from_task(SceneSettings().expert_task), 0.03, 0.0)


class _NanTruthLoop(SegmentationLoop):
    """Hands the operator a truth full of NaN."""

    def percept(self) -> Percept:
        p = super().percept()
        nan = Truth(np.full((4, 4), np.nan), np.full((4, 4), np.nan), np.full(17, np.nan))
        return dataclasses.replace(p, truth=nan)


def _drive(loop_class: type, seconds: float) -> list[np.ndarray]:
    physics = Physics(resolve_pose(EXPERT, TrialScenario()))
    physics.look_at(np.array([0.0, -0.075, 0.37]))
    operator = HumanOperator(
        OperatorSettings(), Participant(0), 1, TRIAL_MASTER, scene_knowledge(physics.model), 4
    )
    pens = []
    with loop_class(
        operator, MasterDevice(TRIAL_MASTER), Slave(physics), (), LoopSettings(perception=True)
    ) as loop:
        while loop.time < seconds:
            loop.update()
            pens.append(loop.window_pen.position.copy())
    physics.close()
    return pens


def test_operator_does_not_read_the_truth():
    """A NaN truth changes nothing the operator does (and its pen stays finite)."""
    real, nan = _drive(SegmentationLoop, 3.0), _drive(_NanTruthLoop, 3.0)
    assert all(np.isfinite(p).all() for p in nan)
    assert any(np.abs(p).max() > 1e-3 for p in nan)  # it moved
    for a, b in zip(real, nan, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.fixture(scope="module")
def short():
    return dataclasses.replace(TrialScenario(), trial=TrialSettings(max_seconds=2.0))


def test_same_seed_same_trial(tmp_path, short):
    a = run_trial(short, EXPERT, 1, 1, 5, tmp_path / "a" / "bag")
    b = run_trial(short, EXPERT, 1, 1, 5, tmp_path / "b" / "bag")
    assert json.dumps(a) == json.dumps(b)
    files = sorted(p.name for p in (tmp_path / "a" / "bag").iterdir())
    assert files
    same, differ, errors = filecmp.cmpfiles(
        tmp_path / "a" / "bag", tmp_path / "b" / "bag", files, shallow=False
    )
    assert same == files and not differ and not errors
    c = run_trial(short, EXPERT, 1, 1, 6)
    assert json.dumps(c) != json.dumps(a)  # another seed, another trial
    assert a["failure"] == "time limit 2 s" and a["sim_seconds"] == pytest.approx(2.0)


ITCM_HIGH = BasePose(-0.4, -0.05, -0.3927, 0.0297, 0.0)
"""ITCM-high of the demo map (`itcm plan` on a 4-min level sweep): the cup 0.40 m
from the base, the arm's home pose behind it."""


def test_coupling_does_not_sweep_the_cup():
    """The operator raises the pen before coupling: from ITCM-high the arm rises to
    `couple_at` over the cup instead of sweeping through it to the pen's centre."""
    physics = Physics(resolve_pose(ITCM_HIGH, TrialScenario()))
    physics.look_at(np.array([0.0, -0.075, 0.37]))
    cup0 = physics.cup_pose()[:3, 3].copy()
    settings = OperatorSettings()
    operator = HumanOperator(
        settings, Participant(0), 1, TRIAL_MASTER, scene_knowledge(physics.model), 0
    )
    tcp = []

    class Track:
        def period(self, loop) -> None:
            tcp.append(physics.in_base(physics.tcp_pose())[:3, 3].copy())

        def close(self) -> None:
            return None

    with SegmentationLoop(
        operator,
        MasterDevice(TRIAL_MASTER),
        Slave(physics),
        [Track()],
        LoopSettings(perception=True),
    ) as loop:
        while "watch" not in operator.outcome.phase_times:
            loop.update()
        loop.run(1.5)
        cup1 = physics.cup_pose()[:3, 3].copy()
    physics.close()
    assert np.linalg.norm(cup1 - cup0) < 1e-3
    assert operator.outcome.phase_times["watch"] >= settings.strategy.reaction
    closest = np.linalg.norm(np.array(tcp) - settings.strategy.couple_at, axis=1).min()
    assert closest < 0.05


def _knowledge() -> SceneKnowledge:
    return SceneKnowledge(gripper=(1,), cup=(2,), place_marker=(3,), table=(4,), robot=(1,))


def test_looks_aside_both_ways_then_trusts_its_placing():
    """In "check" with the cup never seen the operator moves the gripper aside, then to
    the other side (twice as far), `look_tries` times, then uncouples."""
    s = dataclasses.replace(OperatorSettings(), frames=FrameSettings(enabled=False))
    op = HumanOperator(s, Participant(0), 1, TRIAL_MASTER, _knowledge(), 0)
    op.a = np.array([1.0, 0.0, 0.0])
    op._enter("check", 0.0)
    ends, t = [], 1.0
    while op.phase == "check" and t < 60:
        op._check(t)
        if op.sub is not None and (not ends or op.sub is not ends[-1]):
            ends.append(op.sub)
        t += 0.1
    side = [sub.end[1] - sub.start[1] for sub in ends]
    step = s.strategy.look_aside / TRIAL_MASTER.scale
    assert len(side) == s.strategy.look_tries and op.phase == "uncouple"
    np.testing.assert_allclose(side, [step, -2 * step, 2 * step, -2 * step], atol=0.2 * step)


def _percept(t: float, force: np.ndarray) -> Percept:
    nan = Truth(np.full((4, 4), np.nan), None, np.full(17, np.nan))
    return Percept(t, MasterState(np.eye(4), True, False, np.asarray(force, float)), None, nan)


def test_reaching_down_in_front_of_the_table_steps_in():
    """At the touch-down depth with nothing felt the operator goes straight up by
    `clearance` and aims its pre-grasp `step_in` nearer the cup; pressed down (caught
    under the edge) it backs out along the approach and comes in again from above."""
    s = dataclasses.replace(OperatorSettings(), frames=FrameSettings(enabled=False))
    st = s.strategy
    op = HumanOperator(s, Participant(0), 1, TRIAL_MASTER, _knowledge(), 0)
    op.a, op.cup, op.place = np.array([1.0, 0.0, 0.0]), np.array([0.9, 0.2, 0.41]), np.zeros(3)
    op.gripper_belief = op.cup - st.pre_grasp * op.a - st.touch_depth * np.array([0, 0, 1.0])
    op._enter("touch-down", 0.0)
    op._move(_percept(1.0, np.zeros(3)), 1.0)
    assert op.phase == "pre-grasp" and op.step_in == pytest.approx(st.step_in)
    np.testing.assert_allclose(
        (op.sub.end - op.sub.start) * TRIAL_MASTER.scale, [0, 0, st.clearance], atol=0.02
    )
    op.gripper_belief = op.cup - (st.pre_grasp - st.step_in) * op.a
    op.ready, op.moved = 0.0, 0.0
    op._move(_percept(9.0, [0.0, 0.0, 0.0]), 9.0)
    assert op.phase == "touch-down"  # the nearer pre-grasp reached
    op._move(_percept(9.5, [0.3, 0.0, -2.0]), 9.5)  # pressed down from above
    assert op.phase == "above" and op.step_in == 0.0
    back = (op.sub.end - op.sub.start) * TRIAL_MASTER.scale
    np.testing.assert_allclose(back, [-2 * s.touch.back_off, 0, 0], atol=0.01)


def test_every_retreat_way_ends_as_far_from_the_place():
    """Each way of retreating ends ‖`retreat`‖ from the place point: back and up along
    the approach, straight up from where the gripper is, aside either way and up."""
    st = OperatorSettings().strategy
    place, a = np.array([0.2, 0.1, 0.41]), np.array([1.0, 0.0, 0.0])
    at = place + np.array([-0.05, 0.02, 0.08])
    ends = [strat.retreat_target(st, k, place, at, a) for k in range(strat.RETREAT_WAYS)]
    reach = np.hypot(*st.retreat)
    np.testing.assert_allclose(np.linalg.norm(np.array(ends) - place, axis=1), reach)
    np.testing.assert_allclose(ends[0], place + np.array([-st.retreat[0], 0, st.retreat[1]]))
    np.testing.assert_allclose(ends[1][:2], at[:2])
    np.testing.assert_allclose(ends[2] - place, [0, st.retreat[0], st.retreat[1]])
    np.testing.assert_allclose(ends[3] - place, [0, -st.retreat[0], st.retreat[1]])


def test_a_retreat_cut_at_the_pen_edge_goes_up_instead():
    """With the place near the base, the retreat back along the approach meets the
    pen's near edge: the operator then retreats straight up, where the pen has room,
    rather than stopping there (SPEC.md §6: tct ends at a distance, any direction)."""
    s = dataclasses.replace(OperatorSettings(), frames=FrameSettings(enabled=False))
    op = HumanOperator(s, Participant(0), 1, TRIAL_MASTER, _knowledge(), 0)
    op.a, op.place, op.held_z = np.array([1.0, 0.0, 0.0]), np.array([0.2, 0.0, 0.4]), 0.45
    op.pen = (np.array([0.2, 0.0, 0.5]) - TRIAL_MASTER.slave_origin) / TRIAL_MASTER.scale
    op.gripper_belief = op.expected_gripper()
    op._enter("retreat", 0.0)
    op._move(_percept(1.0, np.zeros(3)), 1.0)
    assert op.at_edge and op.retreat_way == 0
    op.pen = op.sub.end.copy()
    op.gripper_belief, op.ready, op.moved = op.expected_gripper(), 0.0, 0.0
    op._move(_percept(5.0, np.zeros(3)), 5.0)
    assert op.phase == "retreat" and op.retreat_way == 1
    step = (op.sub.end - op.sub.start) * TRIAL_MASTER.scale
    assert step[2] > 0.25 and np.linalg.norm(step[:2]) < 0.03
    end = TRIAL_MASTER.slave_origin + TRIAL_MASTER.scale * op.sub.end
    reach = np.linalg.norm(end - op._place_point())
    assert reach == pytest.approx(np.hypot(*s.strategy.retreat), abs=0.05)


def test_a_cup_seen_left_behind_while_transferring_is_grasped_again():
    """Transferring with the cup seen standing away from the gripper (the grasp missed
    it), the operator opens the gripper and goes for the cup where it is seen."""
    s = dataclasses.replace(OperatorSettings(), frames=FrameSettings(enabled=False))
    op = HumanOperator(s, Participant(0), 1, TRIAL_MASTER, _knowledge(), 0)
    op.a, op.place, op.gripper = np.array([1.0, 0.0, 0.0]), np.array([0.9, 0.0, 0.4]), True
    op.gripper_belief = np.array([0.9, 0.1, 0.5])
    op.left_behind = np.array([0.9, 0.2, 0.4])
    op._enter("transfer", 0.0)
    op._move(_percept(1.0, np.zeros(3)), 1.0)
    assert op.phase == "above" and not op.gripper and op.outcome.missed == 1
    np.testing.assert_allclose(op.cup, op.left_behind)


def test_feeling_the_table_mid_movement_stops_the_pen_there():
    """Reaching down (touch-down, lower) the operator stops the pen where it feels the
    table, a visuomotor delay before its next move, rather than pressing on to the
    planned depth (pressing on tipped the cup); moving away from a contact it goes on."""
    s = dataclasses.replace(OperatorSettings(), frames=FrameSettings(enabled=False))
    for phase in ("touch-down", "lower"):
        op = HumanOperator(s, Participant(0), 1, TRIAL_MASTER, _knowledge(), 0)
        op.a, op.cup, op.place = np.array([1.0, 0.0, 0.0]), np.array([0.9, 0.2, 0.41]), np.zeros(3)
        op.gripper_belief = op.expected_gripper()
        op._enter(phase, 0.0)
        op._plan(0.0, np.array([0.0, 0.0, -0.1]), 0.01, rotate=False)
        mid = 0.5 * op.sub.t_end
        op._move(_percept(mid, np.zeros(3)), mid)
        assert op.sub is not None  # nothing felt: it moves on
        op._move(_percept(mid, [0.0, 0.0, 1.0]), mid)
        assert op.sub is None and op.ready == pytest.approx(mid + op.movement.delay)
        assert op.phase == phase
        op._plan(mid, np.array([0.0, 0.0, 0.1]), 0.01, rotate=False)
        later = 0.5 * (mid + op.sub.t_end)
        op._move(_percept(later, [0.0, 0.0, 1.0]), later)
        assert op.sub is not None  # moving up, away from the table it rests on: on


def _coming_down(s: OperatorSettings, height: float) -> HumanOperator:
    """An operator coming down to its pre-grasp, the gripper believed at `height` [m],
    that feels a push up."""
    op = HumanOperator(s, Participant(0), 1, TRIAL_MASTER, _knowledge(), 0)
    op.a, op.cup = np.array([1.0, 0.0, 0.0]), np.array([0.9, 0.2, 0.41])
    op.place, op.judged_at = np.array([0.9, 0.0, 0.37]), np.array([0.8, 0.2, height])
    op.gripper_belief = np.array([0.8, 0.2, height])
    op._enter("pre-grasp", 0.0)
    op._move(_percept(1.0, [0.0, 0.0, 1.0]), 1.0)
    return op


def test_coming_down_onto_the_cup_backs_off_and_looks_again():
    """A push up felt while coming down to the pre-grasp, the gripper believed well above
    the table, is the fingers on the cup's rim: the operator backs off along the
    approach and up, aims its pre-grasp `step_in` further back and judges afresh; the
    same push at the table's height is the table: it goes on to feel it."""
    s = dataclasses.replace(OperatorSettings(), frames=FrameSettings(enabled=False))
    st = s.strategy
    assert _coming_down(s, 0.39).phase == "touch-down"
    op = _coming_down(s, 0.48)
    assert op.phase == "pre-grasp" and op.step_in == pytest.approx(-st.step_in)
    back = (op.sub.end - op.sub.start) * TRIAL_MASTER.scale
    np.testing.assert_allclose(back, [-s.touch.back_off, 0, 0.5 * st.clearance], atol=0.01)
    there = TRIAL_MASTER.slave_origin + TRIAL_MASTER.scale * op.sub.end
    np.testing.assert_allclose(op.judged_at, there)  # judged afresh where it goes
