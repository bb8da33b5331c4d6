"""The three conditions of the experiment, taken from the pipeline (SPEC.md §6).

Expert: the pose an experienced operator drove to (the task frame at
`SceneSettings.expert_task` in `base_footprint`); ITCM-high and ITCM-low: the best
and the worst base pose of the TS-ITCM that `itcm.merge.plan` makes of the map and
the scenario's `[task]`. All three share one lift (ITCM-high's, the map's lift);
each has its own head pan/tilt, pointing the head camera at the midpoint of the
pick and place markers from the condition's pose so both markers are in view.

Frames: poses are of `base_footprint` in the world, which is the task frame of
the testbed (`[task.world]` at the origin); metres, radians.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from itcm.errors import InvalidSetting
from itcm.map import ItcmMap
from itcm.merge import BasePose, TaskMap, plan
from itcm.scenario import load_task_settings
from itcm.stats import EXPERT, ITCM_HIGH, ITCM_LOW
from itcm.task import Task
from sim.operator.trial import TrialScenario, resolve_pose
from sim.physics import Physics
from sim.scene import SceneSettings, base_pose_from_task


@dataclass(frozen=True)
class Condition:
    """One condition: where the base stands and where the head looks.

    Attributes:
        name: one of `itcm.stats.CONDITIONS`.
        x, y, yaw: the base's pose in the world = task frame [m, m, rad].
        lift: torso lift [m] (the same in every condition).
        head: (pan, tilt) [rad] of the head from this pose.
        score: TS-ITCM score of the pose (NaN for Expert, which the map did not give).
    """

    name: str
    x: float
    y: float
    yaw: float
    lift: float
    head: tuple[float, float]
    score: float

    @property
    def slug(self) -> str:
        """The name in file names: "expert", "itcm-high", "itcm-low"."""
        return self.name.lower()

    @property
    def pose(self) -> BasePose:
        """The base pose with its lift (world = task frame)."""
        return BasePose(self.x, self.y, self.yaw, self.lift, self.score)


def markers_midpoint(scene: SceneSettings) -> np.ndarray:
    """(3,) midpoint of the pick and place markers on the table top, in the world [m]."""
    return np.array(
        [
            (scene.pick_xy[0] + scene.place_xy[0]) / 2,
            (scene.pick_xy[1] + scene.place_xy[1]) / 2,
            scene.table.height,
        ]
    )


def head_angles(pose: BasePose, scenario: TrialScenario) -> tuple[float, float]:
    """Head (pan, tilt) [rad] that points the head camera at `markers_midpoint` from `pose`."""
    physics = Physics(resolve_pose(pose, scenario))
    try:
        pan, tilt = physics.look_at(markers_midpoint(scenario.scene))
    finally:
        physics.close()
    return float(pan), float(tilt)


def pipeline_conditions(
    scenario_path: str | Path, scenario: TrialScenario, itcm_map: ItcmMap
) -> tuple[Task, TaskMap, tuple[Condition, ...]]:
    """The task, its TS-ITCM on `itcm_map` and the three conditions in `CONDITIONS` order.

    Raises:
        InvalidSetting: the map's best pose has no finite lift.
    """
    task, task_map = plan(itcm_map, load_task_settings(scenario_path))
    high, low = task_map.best_world, task_map.worst_world
    if not math.isfinite(high.lift):
        raise InvalidSetting(f"{scenario_path}: the TS-ITCM's best pose has no lift ({high})")
    ex, ey, eyaw = base_pose_from_task(scenario.scene.expert_task)
    poses = {
        EXPERT: BasePose(ex, ey, eyaw, high.lift, math.nan),
        ITCM_HIGH: high,
        ITCM_LOW: dataclasses.replace(low, lift=high.lift),
    }
    conditions = tuple(
        Condition(
            name,
            float(p.x),
            float(p.y),
            float(p.yaw),
            float(p.lift),
            head_angles(p, scenario),
            float(p.score),
        )
        for name, p in poses.items()
    )
    return task, task_map, conditions
