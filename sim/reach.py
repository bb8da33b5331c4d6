"""Try a planned base pose in the simulator: can the robot reach, pick and place from there?

The robot is put at the base pose (with the lift the plan asks for) on the loaded
scene with the table and cup: the base joints are set, nothing is recompiled, and
one whole-body controller serves every pose and grasp. A scripted operator
(`sim.scripted`) then moves the pen, through the master's mapping and clutch and the
one teleoperation loop, like an operator would: above the pre-grasp (clear of the
table top), down to the pre-grasp, in to the grasp; for a pick the gripper closes
and lifts; for a pick and place it then carries the cup along the table edge to the
place position, lowers it, releases it and backs away. Errors are measured on the
simulated robot, not on the controller's model.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from itcm.task import Task
from itcm.taskmap import BasePose
from sim.controller import ControllerSettings
from sim.master import MasterDevice, MasterSettings
from sim.physics import Physics
from sim.scene import SceneSettings
from sim.scripted import Phase, ScriptedOperator
from sim.slave import Slave
from sim.teleop import Sink, TeleopLoop

PLACE_MARKER = "room_place_marker"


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


@dataclass(frozen=True)
class PhaseEnd:
    """The state at the end of a phase: TCP errors to its goal [m], [rad], the cup's
    height [m] in the world (NaN without furniture)."""

    position_error: float
    orientation_error: float
    cup_z: float


@dataclass(frozen=True)
class Placement:
    """Outcome of a pick and place with one grasp.

    Attributes:
        reach: errors at the grasp and the cup's rise at the end of the lift.
        cup_distance: the cup's final distance [m] on the table from the place
            marker's centre (horizontal, in the world).
        place_radius: the place circle's radius [m] (the marker in the scene).
        cup_tilt: the cup's final tilt from upright [rad].
    """

    reach: Reach
    cup_distance: float
    place_radius: float
    cup_tilt: float

    @property
    def inside(self) -> bool:
        """The cup stands upright (tilt < 10°) with its centre inside the place circle."""
        return self.cup_distance <= self.place_radius and self.cup_tilt < math.radians(10.0)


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
        Phase("above", T_above, seconds, False),
        Phase("pre-grasp", T_pre, seconds, False),
        Phase("grasp", T_grasp, seconds, False),
    ]


def pick_phases(approach: list[Phase], lift_height: float) -> list[Phase]:
    """The approach, then close the gripper and lift the TCP by `lift_height` [m]."""
    T_grasp = approach[-1].T_base_goal
    return [
        *approach,
        Phase("close", T_grasp, 1.0, True),
        Phase("lift", _moved(T_grasp, [0.0, 0.0, lift_height]), 2.0, True),
    ]


def place_phases(pick: list[Phase], move: np.ndarray, seconds: float) -> list[Phase]:
    """The pick, then carry the cup by `move` (3,) [m] in `base_footprint` (at the lifted
    height), lower it to the grasp height there, open, and back away to the moved
    pre-grasp and above it (the approach reversed)."""
    by_name = {p.name: p.T_base_goal for p in pick}
    return [
        *pick,
        Phase("transfer", _moved(by_name["lift"], move), seconds, True),
        Phase("lower", _moved(by_name["grasp"], move), seconds, True),
        Phase("release", _moved(by_name["grasp"], move), 1.0, False),
        Phase("retreat", _moved(by_name["pre-grasp"], move), seconds, False),
        Phase("clear", _moved(by_name["above"], move), seconds, False),
    ]


def _moved(T: np.ndarray, d: Sequence[float] | np.ndarray) -> np.ndarray:
    out = T.copy()
    out[:3, 3] += np.asarray(d, float)
    return out


def script_master(phases: Sequence[Phase]) -> MasterSettings:
    """The master for a scripted trial, so that the master passes every goal unchanged.

    Unfiltered (full 6-D goals), its workspace centred on the middle of the phases'
    goals, the Touch's scale unless the goals need a larger one to lie in its
    workspace, and no yaw stops (the reach check tries the robot, not the pen's gimbal).
    """
    p = np.stack([ph.T_base_goal[:3, 3] for ph in phases])
    centre = (p.min(axis=0) + p.max(axis=0)) / 2
    touch = MasterSettings()
    need = float(np.max(np.abs(p - centre) / touch.half_workspace))
    return dataclasses.replace(
        touch,
        filter=False,
        slave_origin=tuple(float(v) for v in centre),
        scale=max(touch.scale, need),
        yaw_limits=(-math.pi, math.pi),
    )


class ReachCheck:
    """One scene and one whole-body controller, for trying many base poses and grasps.

    Args:
        scene: scene settings (its base pose and lift are replaced per try).
        controller: the whole-body controller's settings.
    """

    def __init__(
        self, scene: SceneSettings | None = None, controller: ControllerSettings | None = None
    ) -> None:
        self.physics = Physics(scene)
        try:
            self.slave = Slave(self.physics, controller)
        except BaseException:
            self.physics.close()
            raise

    def place_robot(self, base: BasePose, T_world_task: np.ndarray) -> None:
        """Reset the scene with the robot at `base` (task frame) and its lift."""
        world = base.expressed_in(T_world_task)
        self.physics.reset(base_pose=(world.x, world.y, world.yaw), lift=base.lift)
        self.slave.reset()

    def cup_z(self) -> float:
        """The cup's height [m] in the world (NaN without furniture)."""
        p = self.physics
        return float(p.cup_pose()[2, 3]) if p.settings.furniture else math.nan

    def run(self, phases: Sequence[Phase], sinks: Sequence[Sink] = ()) -> dict[str, PhaseEnd]:
        """Play `phases` through the loop (the sinks are closed at the end); the state at
        the end of each, by phase name."""
        settings = script_master(phases)
        master = MasterDevice(settings)
        operator = ScriptedOperator(phases, settings, start=0.0)
        out = {}
        with TeleopLoop(operator, master, self.slave, sinks) as loop:
            for phase in phases:
                loop.run(phase.seconds)
                out[phase.name] = PhaseEnd(*self.slave.tcp_error(phase.T_base_goal), self.cup_z())
        return out

    def cup_placement(self) -> tuple[float, float, float]:
        """The cup's horizontal distance [m] from the place marker's centre, the marker's
        radius [m], and the cup's tilt from upright [rad]."""
        p = self.physics
        marker = p.model.geom(PLACE_MARKER).id
        centre = p.data.geom_xpos[marker][:2]
        radius = float(p.model.geom_size[marker][0])
        cup = p.cup_pose()
        tilt = math.acos(float(np.clip(cup[2, 2], -1.0, 1.0)))
        return float(np.linalg.norm(cup[:2, 3] - centre)), radius, tilt

    def close(self) -> None:
        self.physics.close()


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
    check: ReachCheck | None = None,
) -> list[Reach]:
    """Drive to every grasp orientation of `task.positions[position]` from `base`.

    Args:
        base: base pose in the task frame (a `TaskMap` cell), with its lift.
        task: the task (TCP poses in the task frame).
        T_world_task: (4, 4) task frame in the world; identity: the testbed's world.
        scene, controller: settings of a new `ReachCheck` (ignored if `check` is given).
        seconds: time allowed for each move of the approach [s].
        clearance: height [m] above the pre-grasp where the approach starts.
        pick: also close the gripper and lift by `lift_height` [m]; the cup's rise
            is reported.
        check: the scene and controller to use (kept open); None: a new one.

    Returns:
        One `Reach` per orientation, errors measured at the grasp pose.
    """
    T_world_task = np.eye(4) if T_world_task is None else T_world_task
    own = check is None
    check = ReachCheck(scene, controller) if check is None else check
    T_base_task = np.linalg.inv(base.matrix())
    results = []
    try:
        for k, yaw in enumerate(task.positions[position].yaws):
            check.place_robot(base, T_world_task)
            phases = approach_phases(T_base_task, task, position, k, clearance, seconds)
            if pick:
                phases = pick_phases(phases, lift_height)
            results.append(_reach(check, phases, position, float(yaw)))
    finally:
        if own:
            check.close()
    return results


def _reach(
    check: ReachCheck, phases: list[Phase], position: int, yaw: float, sinks: Sequence[Sink] = ()
) -> Reach:
    """Run `phases`: the errors at the grasp, the cup's rise at the end of the lift."""
    cup_z = check.cup_z()
    out = check.run(phases, sinks)
    rise = out["lift"].cup_z - cup_z if "lift" in out and math.isfinite(cup_z) else 0.0
    grasp = out["grasp"]
    return Reach(position, yaw, grasp.position_error, grasp.orientation_error, float(rise))


def pick_and_place(
    check: ReachCheck,
    base: BasePose,
    task: Task,
    k: int,
    T_world_task: np.ndarray | None = None,
    seconds: float = 2.0,
    clearance: float = 0.15,
    lift_height: float = 0.10,
    sinks: Sequence[Sink] = (),
) -> Placement:
    """Pick the cup at task position 0 with grasp yaw index k from `base` and place it
    at task position 1: grasp, lift by `lift_height` [m], carry it to the place
    position (15 cm along the table edge in the paper's task), lower, release.

    Args:
        check: the scene (with furniture) and controller.
        base: base pose in the task frame, with its lift.
        task: a two-position task (pick, place).
        k: grasp yaw index of the pick.
        T_world_task: (4, 4) task frame in the world; identity: the testbed's world.
        seconds, clearance: as for `reach_position`.
        sinks: also see every period (e.g. a `VideoSink`).
    """
    T_world_task = np.eye(4) if T_world_task is None else T_world_task
    check.place_robot(base, T_world_task)
    T_base_task = np.linalg.inv(base.matrix())
    move = T_base_task[:3, :3] @ (task.positions[1].target - task.positions[0].target)
    approach = approach_phases(T_base_task, task, 0, k, clearance, seconds)
    phases = place_phases(pick_phases(approach, lift_height), move, seconds)
    reach = _reach(check, phases, 0, float(task.positions[0].yaws[k]), sinks)
    return Placement(reach, *check.cup_placement())
