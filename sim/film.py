"""Film a planned base pose: the head camera while the arm picks the cup.

The robot stands at a base pose of a plan; the whole-body controller drives the
TCP to the pre-grasp and grasp of one task orientation, the gripper closes and the
cup is lifted. Frames of the head camera are written to an MP4 (imageio, ffmpeg)
and the last overview to a PNG, so a person can see what the map proposed.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import imageio.v2 as imageio
import numpy as np

from itcm.atomic import atomic_path
from itcm.merge import BasePose
from itcm.task import Task
from sim.physics import Physics
from sim.scene import SceneSettings
from sim.slave import Slave
from sim.views import overview_camera, write_png


@dataclass(frozen=True)
class Film:
    """What was filmed: files, the TCP error at the grasp ([m], [rad]), cup rise [m]."""

    video: str
    overview: str
    grasp_error: tuple[float, float]
    cup_rise: float


def film_pick(
    base: BasePose,
    task: Task,
    orientation: int,
    video: Path,
    overview: Path,
    scene: SceneSettings | None = None,
    fps: int = 15,
    lift_height: float = 0.10,
) -> Film:
    """Pick at task position 0 with grasp orientation `orientation` from `base`.

    Args:
        base: base pose in the task frame (= world of the testbed), with its lift.
        task: the task; position 0 is the pick.
        orientation: index of the grasp yaw of position 0.
        video, overview: output MP4 and PNG paths (written atomically).
        lift_height: how far [m] the closed gripper lifts the cup.
    """
    scene = dataclasses.replace(
        scene or SceneSettings(), base_pose=(base.x, base.y, base.yaw), lift=base.lift
    )
    physics = Physics(scene)
    slave = Slave(physics)
    T_base_task = np.linalg.inv(base.matrix())
    pick = task.positions[0]
    T_grasp = T_base_task @ pick.T_task_tcp[orientation]
    T_pre = T_base_task @ (pick.T_task_pre[orientation] if pick.T_task_pre is not None else T_grasp)
    T_up = T_grasp.copy()
    T_up[2, 3] += lift_height
    every = max(1, round(1.0 / (fps * slave.controller.dt)))
    cup_z = physics.cup_pose()[2, 3]
    phases = (  # goal, duration [s], gripper opening [m]
        ("approach", T_pre, 2.5, 0.05),
        ("grasp", T_grasp, 2.0, 0.05),
        ("close", T_grasp, 1.0, 0.0),
        ("lift", T_up, 2.0, 0.0),
    )
    errors = {}
    try:
        with atomic_path(video, ".mp4") as tmp:
            writer = imageio.get_writer(
                tmp, format="FFMPEG", fps=fps, codec="libx264", quality=7, macro_block_size=8
            )
            try:
                k = 0
                for name, goal, seconds, opening in phases:
                    physics.set_gripper(opening, teleport=False)
                    for _ in range(round(seconds / slave.controller.dt)):
                        slave.step(goal)
                        if k % every == 0:
                            writer.append_data(physics.render())
                        k += 1
                    errors[name] = slave.tcp_error(goal)
            finally:
                writer.close()
        write_png(overview, physics.render(overview_camera(physics), 960, 720))
        rise = float(physics.cup_pose()[2, 3] - cup_z)
    finally:
        physics.close()
    return Film(str(video), str(overview), errors["grasp"], rise)
