"""Record → build → plan → reach: a map from our own recording plans the paper's task.

The map is built from a short simulated sweep (the chain as it really behaves),
merged for the paper's pick-and-place task with the table kept clear of the base
(frontal, left and right grasps), and for its table-aware variant (the grasps that
would put the wrist on the table left out); the table-aware task's best base pose is
then tried in the simulator: the whole-body controller drives the arm from its home
posture to the grasp, and picks the cup. (From the default task's best pose the
tilting chain of today does not pick it: see README-model.md.)
"""

from __future__ import annotations

import math

import pytest

from itcm.builder import build_map
from itcm.merge import plan
from itcm.recording import load_recording
from itcm.scenario import load_task_settings
from sim.reach import reach_position
from tests.paths import SCENARIOS


@pytest.fixture(scope="module")
def planned(sweep_bags, kin):
    rec = load_recording([sweep_bags])
    itcm = build_map(rec.arm(), rec.lift(), kin, sources=rec.sources)
    settings = load_task_settings(SCENARIOS / "pick_and_place.toml")
    task, task_map = plan(itcm, settings)
    return itcm, task, task_map


@pytest.fixture(scope="module")
def planned_table_aware(planned):
    itcm = planned[0]
    task, task_map = plan(itcm, load_task_settings(SCENARIOS / "pick_and_place_table_aware.toml"))
    return itcm, task, task_map


def test_the_paper_task_has_feasible_base_poses(planned):
    itcm, task, task_map = planned
    level = (itcm.cells[:, 3] == 0) & (itcm.cells[:, 4] == 0)
    assert level.sum() > 500 and level.mean() > 0.9  # the level-holding chain: ≈ 850, all level
    assert len(task.positions) == 2 and task.n_poses == 12  # frontal, left, right
    assert 0 < len(task_map) < len(itcm)
    best, worst = task_map.best, task_map.worst
    assert best.score > worst.score
    # The base footprint stays clear of the table (x ≥ -0.10 m in the task frame).
    assert best.x <= -0.10 - 0.30 + 1e-9


def test_the_robot_picks_the_cup_from_the_best_pose(planned_table_aware):
    """In the scene with the table and the cup: from above the pre-grasp, down, in,
    close, lift 10 cm; some grasp orientation of the pick lifts the cup."""
    _, task, task_map = planned_table_aware
    assert task.n_poses == 4
    reaches = reach_position(task_map.best, task, 0, pick=True)
    picked = [r for r in reaches if r.reached(0.01, math.radians(2.0)) and r.cup_rise > 0.09]
    assert picked, reaches
