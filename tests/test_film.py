"""The film: the pick and place through the loop, head camera to MP4, overview to PNG."""

from __future__ import annotations

import math

import imageio.v2 as imageio
import imageio.v3 as iio
import numpy as np

from itcm.grid import Grid
from itcm.merge import BasePose
from itcm.task import TaskSettings, make_task
from sim.film import film_pick_place
from sim.scene import CameraSettings, SceneSettings, base_pose_from_task

GRID = Grid(step=0.05, rot_step=math.pi / 8, z_origin=-0.41)  # as tests/test_task.py


def test_film_of_the_pick_and_place_from_a_shifted_task_frame(tmp_path):
    """The scenario's [task.world] and [scene] are used: with the task frame moved
    in the world and the cup and markers moved with it, the cup is still placed."""
    shift = np.array([0.05, -0.04])
    small = CameraSettings(width=160, height=120)  # software rendering: keep it quick
    scene = SceneSettings(pick_xy=tuple(shift), place_xy=(shift[0], shift[1] - 0.15), camera=small)
    T_world_task = np.eye(4)
    T_world_task[:2, 3] = shift
    task = make_task(TaskSettings(grasp_yaws_deg=(0.0,)), GRID)
    base = BasePose(*base_pose_from_task(scene.expert_task), scene.lift, math.nan)
    film = film_pick_place(
        base, task, 0, tmp_path / "v.mp4", tmp_path / "o.png", scene, T_world_task, fps=1
    )
    assert film.placement.inside and film.placement.cup_distance < 0.02, film.placement
    frames = np.stack(imageio.mimread(tmp_path / "v.mp4", format="FFMPEG"))
    assert frames.shape == (18, 120, 160, 3)  # 18 s of simulated time at 1 fps
    assert iio.imread(tmp_path / "o.png").shape == (720, 960, 3)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o.png", "v.mp4"]
