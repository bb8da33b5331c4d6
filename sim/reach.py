"""Check a planned base pose in the simulator: can the arm reach the task from there?

The robot is put at the base pose (with the lift the plan asks for) in the full
scene, and the whole-body controller drives the TCP to each grasp orientation of a
task position: first the pre-grasp, then the grasp. The TCP error measured in the
physics (not in the controller's model) says whether the pose was reachable.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from itcm.merge import BasePose
from itcm.task import Task
from sim.controller import ControllerSettings
from sim.physics import Physics
from sim.scene import SceneSettings
from sim.slave import Slave


@dataclass(frozen=True)
class Reach:
    """Outcome at one TCP goal: errors [m], [rad] measured in the physics."""

    position: int
    yaw: float
    position_error: float
    orientation_error: float

    def reached(self, tolerance: float = 0.01, angle: float = math.radians(2.0)) -> bool:
        return self.position_error <= tolerance and self.orientation_error <= angle


def reach_position(
    base: BasePose,
    task: Task,
    position: int,
    T_world_task: np.ndarray | None = None,
    scene: SceneSettings | None = None,
    controller: ControllerSettings | None = None,
    seconds: float = 2.0,
) -> list[Reach]:
    """Drive to every grasp orientation of `task.positions[position]` from `base`.

    Args:
        base: base pose in the task frame (a `TaskMap` cell), with its lift.
        task: the task (TCP poses in the task frame).
        T_world_task: (4, 4) task frame in the world; identity: the testbed's world.
        scene: scene settings; the base pose and lift are replaced by `base`'s.
        seconds: time allowed for the pre-grasp and again for the grasp [s].

    Returns:
        One `Reach` per orientation, errors measured at the grasp pose.
    """
    T_world_task = np.eye(4) if T_world_task is None else T_world_task
    world = base.expressed_in(T_world_task)
    scene = dataclasses.replace(
        scene or SceneSettings(), base_pose=(world.x, world.y, world.yaw), lift=base.lift
    )
    physics = Physics(scene)
    T_task_base = base.matrix()
    here = task.positions[position]
    results = []
    try:
        T_base_task = np.linalg.inv(T_task_base)
        for k, yaw in enumerate(here.yaws):
            physics.reset()
            slave = Slave(physics, controller)
            if here.T_task_pre is not None:
                slave.hold(T_base_task @ here.T_task_pre[k], seconds)
            err = slave.hold(T_base_task @ here.T_task_tcp[k], seconds)
            results.append(Reach(position, float(yaw), *err))
    finally:
        physics.close()
    return results
