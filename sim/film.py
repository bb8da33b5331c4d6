"""Film a pick and place from a planned base pose: the head camera while the arm works.

The scripted operator of `sim.reach` (above the pre-grasp, down, in, close, lift,
carry, lower, release, back away) drives the robot through the teleoperation loop;
a video sink writes the head-camera frames to an MP4 (imageio, ffmpeg) and the last
overview goes to a PNG, so a person can see what the map proposed.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from itcm.atomic import atomic_path
from itcm.task import Task
from itcm.taskmap import BasePose
from sim.reach import Placement, ReachCheck, pick_and_place
from sim.scene import SceneSettings
from sim.sinks import VideoSink
from sim.views import overview_camera, write_png


@dataclass(frozen=True)
class Film:
    """What was filmed: the files and the pick and place's outcome."""

    video: str
    overview: str
    placement: Placement


def film_pick_place(
    base: BasePose,
    task: Task,
    orientation: int,
    video: Path,
    overview: Path,
    scene: SceneSettings | None = None,
    T_world_task: np.ndarray | None = None,
    fps: int = 15,
) -> Film:
    """Pick at task position 0 with grasp yaw index `orientation` from `base`, place at 1.

    Args:
        base: base pose in the task frame, with its lift.
        task: the task; position 0 is the pick, 1 the place.
        video, overview: output MP4 and PNG paths (written atomically).
        scene: scene settings (a scenario's `[scene]`); None: the defaults.
        T_world_task: (4, 4) task frame in the world (a scenario's `[task.world]`);
            None: identity.
        fps: frames per second of the video (simulated time).
    """
    check = ReachCheck(scene)
    try:
        with atomic_path(video, ".mp4") as tmp:
            sink = VideoSink(tmp, fps)
            try:
                placement = pick_and_place(
                    check, base, task, orientation, T_world_task, sinks=[sink]
                )
            finally:
                sink.close()  # closed by the loop already, unless it never ran
        physics = check.physics
        write_png(overview, physics.render(overview_camera(physics), 960, 720))
    finally:
        check.close()
    return Film(str(video), str(overview), placement)
