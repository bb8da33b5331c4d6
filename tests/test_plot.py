"""Top-down PNGs of an ITCM and of a TS-ITCM."""

from __future__ import annotations

import itertools
import math

import matplotlib.image as mpimg
import numpy as np

from itcm.grid import Grid
from itcm.map import ItcmMap, MapMeta
from itcm.merge import merge_task
from itcm.plot import plot_map, plot_task_map
from itcm.task import TaskSettings, make_task

GRID = Grid(step=0.05, rot_step=math.pi / 8, z_origin=-0.41)


def _ring_map() -> ItcmMap:
    """Base poses 0.45–0.70 m from the TCP facing it, score falling with the distance."""
    cells, score = [], []
    for ix, iy, iyaw in itertools.product(range(-15, 16), range(-15, 16), range(16)):
        r = math.hypot(ix, iy) * GRID.step
        off = math.remainder(iyaw * GRID.rot_step - math.atan2(-iy, -ix), 2 * math.pi)
        if 0.45 <= r <= 0.70 and abs(off) <= math.pi / 4 + 1e-9:
            cells.append([ix, iy, 0, 0, 0, iyaw])
            score.append(1.0 - (r - 0.45) * 2)
    cells = np.array(cells)
    score = np.array(score)
    return ItcmMap(GRID, cells, score, score, score, GRID.centres(cells), MapMeta(lift=0.2))


def test_plot_writes_a_png_of_the_expected_size(tmp_path):
    itcm = _ring_map()
    task = make_task(TaskSettings(), GRID)
    tm = merge_task(itcm, task)
    out = plot_task_map(tm, task, tmp_path / "plan.png", size_px=(640, 480), dpi=80)
    assert out == tmp_path / "plan.png"
    img = mpimg.imread(out)
    assert img.shape[:2] == (480, 640)
    rgb = img[..., :3].reshape(-1, 3)
    assert np.unique(rgb, axis=0).shape[0] > 50
    assert [p.name for p in tmp_path.iterdir()] == ["plan.png"]  # no temporary left


def test_map_picture_colours_the_best_score_per_position(tmp_path):
    itcm = _ring_map()
    plot_map(itcm, tmp_path / "map.png")
    img = mpimg.imread(tmp_path / "map.png")
    assert img.shape[:2] == (720, 840)  # 7 × 6 in at 120 dpi
    rgb = img[..., :3].reshape(-1, 3)
    assert np.unique(rgb, axis=0).shape[0] > 50
    assert [p.name for p in tmp_path.iterdir()] == ["map.png"]
