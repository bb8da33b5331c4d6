"""Top-down PNGs of an ITCM and of a TS-ITCM."""

from __future__ import annotations

import math

import matplotlib.image as mpimg
import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure

import itcm.plot
from itcm.map import ItcmMap
from itcm.merge import merge_task
from itcm.plot import plot_map, plot_task_map
from itcm.task import TaskSettings, make_task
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


def _layered_map() -> tuple[ItcmMap, dict[tuple[int, int], float]]:
    """Ring cells scored by distance and facing, plus a second height layer that is
    better on the +y half; returns the map and the best score per (ix, iy)."""
    cells, r, off = ring_cells()
    score = 0.95 - (r - 0.45) * 2 - 0.2 * np.abs(off)
    upper = cells[cells[:, 1] > 0] + [0, 0, 1, 0, 0, 0]
    upper_score = score[cells[:, 1] > 0] + 0.04
    all_cells, all_score = np.concatenate([cells, upper]), np.concatenate([score, upper_score])
    best: dict[tuple[int, int], float] = {}
    for (ix, iy, *_), s in zip(all_cells.tolist(), all_score, strict=True):
        best[ix, iy] = max(best.get((ix, iy), -math.inf), float(s))
    return level_map(all_cells, all_score, lift=0.2), best


def test_map_picture_colours_the_best_score_per_position(tmp_path, monkeypatch):
    """Each (x, y) square carries, and shows in the PNG, the best score of its cells."""
    figures: list[Figure] = []

    class RecordedFigure(Figure):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            figures.append(self)

    monkeypatch.setattr(itcm.plot, "Figure", RecordedFigure)
    itcm_map, best = _layered_map()
    plot_map(itcm_map, tmp_path / "map.png")
    img = mpimg.imread(tmp_path / "map.png")
    assert img.shape[:2] == (720, 840)  # 7 × 6 in at 120 dpi
    assert [p.name for p in tmp_path.iterdir()] == ["map.png"]

    ax = figures[0].axes[0]
    squares = ax.collections[0]
    xy, drawn = squares.get_offsets(), squares.get_array()
    step = itcm_map.grid.step
    assert len(xy) == len(best)
    want = np.array([best[round(x / step), round(y / step)] for x, y in xy])
    np.testing.assert_allclose(drawn, want, rtol=0, atol=1e-12)

    viridis = colormaps["viridis"]
    height = img.shape[0]
    for (x, y), score in zip(xy[::7], want[::7], strict=True):
        px, py = ax.transData.transform((x, y))
        # 3 px beside the centre, inside the 9-px square and away from its forward line
        # (the base faces the TCP at the origin: the line points to -x where x > 0).
        u = round(px + (3 if x > 0 else -3))
        v = round(height - py)
        np.testing.assert_allclose(img[v, u, :3], viridis(score)[:3], atol=0.03, err_msg=(x, y))
