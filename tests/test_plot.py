"""Pictures of an ITCM and of a TS-ITCM: what each panel holds, and the PNG written."""

from __future__ import annotations

import math

import matplotlib.image as mpimg
import numpy as np
import pytest
from matplotlib.collections import LineCollection, PathCollection

from itcm.map import ItcmMap
from itcm.merge import merge_task
from itcm.plot import (
    map_figure,
    map_slices_figure,
    plot_map,
    plot_map_slices,
    plot_task_map,
    task_map_figure,
)
from itcm.task import make_task
from itcm.task_settings import KeepOut, TaskSettings
from tests.maps import GRID, level_map, ring_cells

TABLE = KeepOut(xy_min=(-0.10, -0.45), xy_max=(0.40, 0.30))


def _ring_map(extra_layer: bool = False) -> ItcmMap:
    """Base poses 0.45–0.70 m from the TCP facing it, score falling with the distance;
    with `extra_layer` a copy one layer up (a recording one step higher in lift)."""
    cells, r, _ = ring_cells()
    score = 1.0 - (r - 0.45) * 2
    if extra_layer:
        up = cells.copy()
        up[:, 2] = 1
        cells, score = np.vstack([cells, up]), np.concatenate([score, 0.5 * score])
    return level_map(cells, score, lift=0.2)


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


def test_plan_picture_has_a_panel_per_lift_the_whole_table_and_the_legend_outside():
    itcm = _ring_map(extra_layer=True)
    task = make_task(TaskSettings(keep_out=(TABLE,)), GRID)
    tm = merge_task(itcm, task, keep_out=(TABLE,))
    fig = task_map_figure(tm, task, keep_out=(TABLE,))
    panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    lifts = np.unique(np.round(tm.lift, 9))
    assert lifts.tolist() == [0.2, 0.25] and len(panels) == 2
    for ax, lift in zip(panels, lifts, strict=True):
        (lines,) = [c for c in ax.collections if isinstance(c, LineCollection)]
        here = np.abs(tm.lift - lift) < 1e-9
        assert len(lines.get_segments()) == here.sum()
        np.testing.assert_array_equal(np.sort(lines.get_array()), np.sort(tm.score[here]))
        x0, x1 = ax.get_xlim()
        y0, y1 = ax.get_ylim()
        assert x0 <= TABLE.xy_min[0] and x1 >= TABLE.xy_max[0]  # the whole table
        assert y0 <= TABLE.xy_min[1] and y1 >= TABLE.xy_max[1]
        assert ax.get_legend() is None
    (legend,) = fig.legends
    fig.canvas.draw()
    box = legend.get_window_extent()
    for ax in panels:
        assert not box.overlaps(ax.get_window_extent())  # the legend is off the cells
    labels = [t.get_text() for t in legend.get_texts()]
    assert {"best", "worst", "keep-out (table)", "TCP"} <= set(labels)


def test_map_slices_show_the_level_cells_of_each_grasp_yaw(tmp_path):
    itcm = _ring_map()
    fig = map_slices_figure(itcm)
    panels = [ax for ax in fig.axes if ax.get_visible() and ax.get_label() != "<colorbar>"]
    assert len(panels) == 16
    seen = 0
    for ax in panels:
        grasp = float(ax.get_title().split("°")[0].split()[-1])
        (dots,) = [c for c in ax.collections if isinstance(c, PathCollection)]
        # The cells whose base yaw in the TCP frame is minus this grasp yaw.
        iyaw = round(-math.radians(grasp) / GRID.rot_step) % 16
        here = itcm.cells[:, 5] == iyaw
        expected = itcm.centres()[here, :2, 3]
        np.testing.assert_allclose(
            np.sort(dots.get_offsets(), axis=0), np.sort(expected, axis=0), atol=1e-12
        )
        np.testing.assert_allclose(np.sort(dots.get_array()), np.sort(itcm.score[here]))
        seen += here.sum()
    assert seen == len(itcm)
    out = plot_map_slices(itcm, tmp_path / "slices.png")
    assert mpimg.imread(out).shape[2] in (3, 4)


def test_map_picture_colours_the_best_score_per_position(tmp_path):
    itcm = _ring_map(extra_layer=True)  # two cells per position: the better one counts
    (dots,) = [c for c in map_figure(itcm).axes[0].collections if isinstance(c, PathCollection)]
    xy = itcm.centres()[:, :2, 3].round(9)
    best = {}
    for p, s in zip(map(tuple, xy), itcm.score, strict=True):
        best[p] = max(best.get(p, -1.0), s)
    shown = dict(zip(map(tuple, dots.get_offsets().round(9)), dots.get_array(), strict=True))
    assert shown == pytest.approx(best)
    assert len(shown) == len(np.unique(xy, axis=0)) < len(itcm)
    plot_map(itcm, tmp_path / "map.png")
    img = mpimg.imread(tmp_path / "map.png")
    assert img.shape[:2] == (720, 840)  # 7 × 6 in at 120 dpi
    rgb = img[..., :3].reshape(-1, 3)
    assert np.unique(rgb, axis=0).shape[0] > 50
    assert [p.name for p in tmp_path.iterdir()] == ["map.png"]
