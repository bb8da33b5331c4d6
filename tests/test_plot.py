"""Top-down PNGs of an ITCM and of a TS-ITCM."""

from __future__ import annotations

import matplotlib.image as mpimg
import numpy as np

from itcm.map import ItcmMap
from itcm.merge import merge_task
from itcm.plot import plot_map, plot_task_map
from itcm.task import make_task
from itcm.task_settings import TaskSettings
from tests.maps import GRID, level_map, ring_cells


def _ring_map() -> ItcmMap:
    """Base poses 0.45–0.70 m from the TCP facing it, score falling with the distance."""
    cells, r, _ = ring_cells()
    return level_map(cells, 1.0 - (r - 0.45) * 2, lift=0.2)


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
