"""Try a planned base pose in the simulator: can the robot reach, and pick, from there?

The robot is put at the base pose (with the lift the plan asks for) in the full
scene with the table and cup. The whole-body controller then drives the TCP like an
operator would: above the pre-grasp (clear of the table top), down to the
pre-grasp, in to the grasp; for a pick the gripper then closes and lifts. Errors
are measured on the simulated robot, not on the controller's model.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from itcm.task import Task
from itcm.taskmap import BasePose
from sim.controller import ControllerSettings
from sim.physics import Physics
from sim.scene import GRIPPER_CLOSED, GRIPPER_OPEN, SceneSettings
from sim.slave import Slave


@dataclass(frozen=True)
class Phase:
    """A move of the scripted operator: goal `T_base_goal` (4, 4), duration [s], fingers [m]."""

    name: str
    T_base_goal: np.ndarray
    seconds: float
    opening: float


@dataclass(frozen=True)
class Reach:
    """Outcome at one grasp: TCP errors [m], [rad] at the grasp; cup rise [m] if picked."""

    position: int
    yaw: float
    position_error: float
    orientation_error: float
    cup_rise: float = 0.0

    def reached(self, tolerance: float = 0.01, angle: float = math.radians(2.0)) -> bool:
        return self.position_error <= tolerance and self.orientation_error <= angle


def approach_phases(
    T_base_task: np.ndarray, task: Task, position: int, k: int, clearance: float, seconds: float
) -> list[Phase]:
    """Above the pre-grasp by `clearance` [m], the pre-grasp, the grasp of yaw index k."""
    here = task.positions[position]
    T_grasp = T_base_task @ here.T_task_tcp[k]
    T_pre = T_base_task @ here.T_task_pre[k] if here.T_task_pre is not None else T_grasp
    T_above = T_pre.copy()
    T_above[2, 3] += clearance
    return [
        Phase("above", T_above, seconds, GRIPPER_OPEN),
        Phase("pre-grasp", T_pre, seconds, GRIPPER_OPEN),
        Phase("grasp", T_grasp, seconds, GRIPPER_OPEN),
    ]


def pick_phases(approach: list[Phase], lift_height: float) -> list[Phase]:
    """The approach, then close the gripper and lift the TCP by `lift_height` [m]."""
    T_grasp = approach[-1].T_base_goal
    T_up = T_grasp.copy()
    T_up[2, 3] += lift_height
    return [
        *approach,
        Phase("close", T_grasp, 1.0, GRIPPER_CLOSED),
        Phase("lift", T_up, 2.0, GRIPPER_CLOSED),
    ]


def run_phases(
    slave: Slave, phases: list[Phase], on_period: Callable[[], None] | None = None
) -> dict[str, tuple[float, float]]:
    """Drive through `phases`; the TCP error ([m], [rad]) at the end of each, by name.

    `on_period`, if given, is called after every control period (e.g. to film).
    """
    errors = {}
    for phase in phases:
        slave.physics.set_gripper(phase.opening, teleport=False)
        for _ in range(round(phase.seconds / slave.controller.dt)):
            slave.step(phase.T_base_goal)
            if on_period is not None:
                on_period()
        errors[phase.name] = slave.tcp_error(phase.T_base_goal)
    return errors


def physics_at(base: BasePose, scene: SceneSettings | None, T_world_task: np.ndarray) -> Physics:
    """The scene with the robot at `base` (task frame) and the lift it asks for."""
    world = base.expressed_in(T_world_task)
    scene = dataclasses.replace(
        scene or SceneSettings(), base_pose=(world.x, world.y, world.yaw), lift=base.lift
    )
    return Physics(scene)


def reach_position(
    base: BasePose,
    task: Task,
    position: int,
    T_world_task: np.ndarray | None = None,
    scene: SceneSettings | None = None,
    controller: ControllerSettings | None = None,
    seconds: float = 2.0,
    clearance: float = 0.15,
    pick: bool = False,
    lift_height: float = 0.10,
) -> list[Reach]:
    """Drive to every grasp orientation of `task.positions[position]` from `base`.

    Args:
        base: base pose in the task frame (a `TaskMap` cell), with its lift.
        task: the task (TCP poses in the task frame).
        T_world_task: (4, 4) task frame in the world; identity: the testbed's world.
        scene: scene settings; the base pose and lift are replaced by `base`'s.
        seconds: time allowed for each move of the approach [s].
        clearance: height [m] above the pre-grasp where the approach starts.
        pick: also close the gripper and lift by `lift_height` [m]; the cup's rise
            is reported.

    Returns:
        One `Reach` per orientation, errors measured at the grasp pose.
    """
    T_world_task = np.eye(4) if T_world_task is None else T_world_task
    physics = physics_at(base, scene, T_world_task)
    T_base_task = np.linalg.inv(base.matrix())
    results = []
    try:
        for k, yaw in enumerate(task.positions[position].yaws):
            physics.reset()
            slave = Slave(physics, controller)
            phases = approach_phases(T_base_task, task, position, k, clearance, seconds)
            if pick:
                phases = pick_phases(phases, lift_height)
            cup_z = physics.cup_pose()[2, 3] if physics.settings.furniture else 0.0
            errors = run_phases(slave, phases)
            rise = physics.cup_pose()[2, 3] - cup_z if physics.settings.furniture else 0.0
            results.append(Reach(position, float(yaw), *errors["grasp"], float(rise)))
    finally:
        physics.close()
    return results
