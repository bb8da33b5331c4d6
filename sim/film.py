"""Film a pick from a planned base pose: the head camera while the arm picks the cup.

The scripted operator of `sim.reach` (above the pre-grasp, down, in, close, lift)
drives the robot; head-camera frames go to an MP4 (imageio, ffmpeg) and the last
overview to a PNG, so a person can see what the map proposed.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from pathlib import Path

import imageio.v2 as imageio
import numpy as np

from itcm.atomic import atomic_path
from itcm.task import Task
from itcm.taskmap import BasePose
from sim.reach import approach_phases, physics_at, pick_phases, run_phases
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
) -> Film:
    """Pick at task position 0 with grasp yaw index `orientation` from `base`.

    Args:
        base: base pose in the task frame (= world of the testbed), with its lift.
        task: the task; position 0 is the pick.
        video, overview: output MP4 and PNG paths (written atomically).
        fps: frames per second of the video (simulated time); a frame is taken
            every whole number of control periods, so the video's rate is the one
            nearest `fps` that the control rate allows, and plays in real time.
    """
    physics = physics_at(base, scene, np.eye(4))
    slave = Slave(physics)
    approach = approach_phases(np.linalg.inv(base.matrix()), task, 0, orientation, 0.15, 2.0)
    every = max(1, round(1.0 / (fps * slave.controller.dt)))
    rate = 1.0 / (every * slave.controller.dt)  # [frames/s] of simulated time
    cup_z = physics.cup_pose()[2, 3]
    ticks = itertools.count()
    try:
        with atomic_path(video, ".mp4") as tmp:
            writer = imageio.get_writer(
                tmp, format="FFMPEG", fps=rate, codec="libx264", quality=7, macro_block_size=8
            )

            def frame() -> None:
                if next(ticks) % every == 0:
                    writer.append_data(physics.render())

            try:
                errors = run_phases(slave, pick_phases(approach, 0.10), frame)
            finally:
                writer.close()
        write_png(overview, physics.render(overview_camera(physics), 960, 720))
        rise = float(physics.cup_pose()[2, 3] - cup_z)
    finally:
        physics.close()
    return Film(str(video), str(overview), errors["grasp"], rise)
