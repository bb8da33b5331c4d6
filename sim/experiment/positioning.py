"""Positioning as in the thesis: the robot finds the table with its base laser and
drives to the condition's pose by that estimate (SPEC.md §5, §6).

Model: the robot stands at the scene's start pose (`SceneSettings.initial_base_pose`,
in front of the table), takes the laser's table estimate there (10 scans at 10 Hz,
`sim.laser.locate_table`), and drives exactly to where the estimate puts the
condition's pose; it really ends up off by the estimate's error
(`sim.laser.placement_error`). Driving itself is taken as exact (our choice: the
thesis' base controller corrected its odometry on the same laser).

Frames: poses of `base_footprint` in the world = task frame; metres, radians.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from itcm.taskmap import BasePose
from sim.experiment.conditions import Condition
from sim.laser import LaserSettings, locate_table, placement_error
from sim.physics import Physics
from sim.scene import SceneSettings


@dataclass(frozen=True)
class Placement:
    """Where the robot stands for a trial.

    Attributes:
        pose: the base pose reached (world = task frame) with the condition's lift.
        error_m: its distance from the condition's pose [m].
        error_rad: its yaw error [rad] in (-π, π].
        task_estimate: the laser's task frame (x [m], y [m], yaw [rad]) in the start
            pose's `base_footprint`.
    """

    pose: BasePose
    error_m: float
    error_rad: float
    task_estimate: tuple[float, float, float]


def task_in_base(base_world: tuple[float, float, float]) -> tuple[float, float, float]:
    """The world (= task) frame's (x, y, yaw) in `base_footprint` when the base stands at
    `base_world` = (x [m], y [m], yaw [rad]) in the world (the inverse planar pose)."""
    x, y, yaw = base_world
    c, s = math.cos(yaw), math.sin(yaw)
    return (-(c * x + s * y), -(-s * x + c * y), math.remainder(-yaw, 2 * math.pi))


def place_robot(
    condition: Condition,
    scene: SceneSettings,
    laser: LaserSettings,
    rng: np.random.Generator,
) -> Placement:
    """Scan for the table from the start pose and drive to `condition` by the estimate."""
    start = scene.initial_base_pose
    physics = Physics(dataclasses.replace(scene, base_pose=start))
    try:
        estimate = locate_table(physics, rng, laser)
    finally:
        physics.close()
    target = (condition.x, condition.y, condition.yaw)
    (x, y, yaw), error_m, error_rad = placement_error(estimate, task_in_base(start), target)
    return Placement(
        BasePose(x, y, yaw, condition.lift, condition.score),
        float(error_m),
        float(error_rad),
        tuple(float(v) for v in estimate),  # type: ignore[arg-type]
    )
