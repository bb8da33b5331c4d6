"""Conditions from the pipeline: Expert from the scene, ITCM-high/low from `itcm plan`."""

from __future__ import annotations

import math

import numpy as np
import pytest

from itcm.mapfile import load_map
from itcm.merge import plan
from itcm.scenario import load_task_settings
from itcm.stats import CONDITIONS
from sim.commands.trial import trial_scenario
from sim.experiment.conditions import markers_midpoint, pipeline_conditions
from sim.operator.trial import resolve_pose
from sim.physics import Physics
from sim.scene import base_pose_from_task
from tests.experiment_setup import ring_map_file, tiny_scenario


def test_conditions_come_from_the_plan_and_the_head_sees_both_markers(tmp_path):
    path = tiny_scenario(tmp_path)
    scenario = trial_scenario(str(path))
    itcm = load_map(ring_map_file(tmp_path))
    _, _, conditions = pipeline_conditions(path, scenario, itcm)
    assert [c.name for c in conditions] == list(CONDITIONS)
    expert, high, low = conditions
    _, again = plan(itcm, load_task_settings(path))
    assert (high.x, high.y, high.yaw) == pytest.approx(
        (again.best_world.x, again.best_world.y, again.best_world.yaw)
    )
    assert (low.x, low.y, low.yaw) == pytest.approx(
        (again.worst_world.x, again.worst_world.y, again.worst_world.yaw)
    )
    assert high.score > low.score
    assert (expert.x, expert.y, expert.yaw) == pytest.approx(
        base_pose_from_task(scenario.scene.expert_task)
    )
    assert expert.lift == high.lift == low.lift == pytest.approx(0.03)
    mid = markers_midpoint(scenario.scene)
    for c in conditions:
        physics = Physics(resolve_pose(c.pose, scenario))
        physics.set_joints({"head_1_joint": c.head[0], "head_2_joint": c.head[1]})
        physics.forward()
        T = physics.camera_pose()
        d = np.linalg.solve(T, np.append(mid, 1.0))[:3]  # midpoint in the optical frame
        physics.close()
        assert math.atan2(math.hypot(d[0], d[1]), d[2]) < math.radians(0.5)
    assert len({c.head for c in conditions}) == 3  # each its own head angles
