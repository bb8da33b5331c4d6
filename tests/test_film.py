"""The film: the pick and place through the loop, head camera to MP4, overview to PNG."""

from __future__ import annotations

import math

import imageio.v2 as imageio
import imageio.v3 as iio
import numpy as np
import pytest

from itcm.grid import Grid
from itcm.task import make_task
from itcm.task_settings import TaskSettings
from itcm.taskmap import BasePose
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
        base, task, 0, tmp_path / "v.mp4", tmp_path / "o.png", scene, T_world_task, fps=3
    )
    assert film.placement.inside and film.placement.cup_distance < 0.02, film.placement
    frames = np.stack(imageio.mimread(tmp_path / "v.mp4", format="FFMPEG"))
    # 3 fps asked at 50 Hz control: a frame every 17 periods, 50/17 frames per second
    # of simulated time, encoded at that rate so the 18 s play in 18 s
    rate = iio.immeta(tmp_path / "v.mp4")["fps"]
    assert rate == pytest.approx(50 / 17, rel=0.01)
    assert frames.shape[1:] == (120, 160, 3)
    assert frames.shape[0] / rate == pytest.approx(18.0, abs=1 / rate)
    assert iio.imread(tmp_path / "o.png").shape == (720, 960, 3)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o.png", "v.mp4"]
