"""Top-down pictures for a person: an ITCM (`plot_map`) and a TS-ITCM (`plot_task_map`).

Drawn with matplotlib's Agg canvas directly (no pyplot, no global backend switch),
axes in metres with equal aspect; written atomically.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from itcm.atomic import atomic_path
from itcm.map import ItcmMap
from itcm.task import Task
from itcm.task_settings import KeepOut
from itcm.taskmap import BasePose, TaskMap


def _arrow(ax, pose: BasePose, length: float, **style) -> None:
    ax.annotate(
        "",
        xy=(pose.x + length * math.cos(pose.yaw), pose.y + length * math.sin(pose.yaw)),
        xytext=(pose.x, pose.y),
        arrowprops={"arrowstyle": "-|>", "lw": 2.0, **style},
    )


def plot_task_map(
    task_map: TaskMap,
    task: Task,
    path: str | Path,
    *,
    title: str | None = None,
    size_px: tuple[int, int] = (900, 750),
    dpi: int = 100,
    keep_out: Sequence[KeepOut] = (),
) -> Path:
    """Write a top-down PNG of `task_map` and `task` to `path` (atomically); returns it.

    Each base pose is a short line from its position along the robot's forward (x)
    direction, coloured by score; the TCP positions of the task are dots with an arrow
    per grasp along its approach (ending at the TCP), pre-grasps are rings; the best
    pose is a star with a thick arrow, the worst a cross; `keep_out` areas (tables)
    are grey. The picture is `size_px` (width, height) pixels.
    """
    path = Path(path)
    fig = Figure(figsize=(size_px[0] / dpi, size_px[1] / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    step = task_map.step
    order = np.argsort(task_map.score, kind="stable")
    x, y, yaw = task_map.x[order], task_map.y[order], task_map.yaw[order]
    ends = np.stack([x + 0.6 * step * np.cos(yaw), y + 0.6 * step * np.sin(yaw)], axis=1)
    segments = np.stack([np.stack([x, y], axis=1), ends], axis=1)
    lo, hi = float(task_map.score.min()), float(task_map.score.max())
    norm = Normalize(vmin=lo, vmax=hi if hi > lo else lo + 1e-9)
    lines = LineCollection(segments, cmap="viridis", norm=norm, linewidths=1.2)
    lines.set_array(task_map.score[order])
    ax.add_collection(lines)
    fig.colorbar(ScalarMappable(norm=norm, cmap="viridis"), ax=ax, label="TS-ITCM score")

    for i, pos in enumerate(task.positions):
        p = pos.T_task_tcp[:, :3, 3]
        a = pos.T_task_tcp[:, :2, 0]
        ax.quiver(
            p[:, 0] - step * a[:, 0],
            p[:, 1] - step * a[:, 1],
            step * a[:, 0],
            step * a[:, 1],
            angles="xy",
            scale_units="xy",
            scale=1,
            color="tab:red",
            width=0.004,
            label="grasp approach" if i == 0 else None,
        )
        ax.plot(p[:1, 0], p[:1, 1], "o", color="tab:red", ms=6, label="TCP" if i == 0 else None)
        if pos.T_task_pre is not None:
            q = pos.T_task_pre[:, :3, 3]
            ax.plot(
                q[:, 0],
                q[:, 1],
                "o",
                mfc="none",
                mec="tab:red",
                ms=5,
                label="pre-grasp" if i == 0 else None,
            )
        ax.annotate(str(i), p[0, :2], textcoords="offset points", xytext=(5, 5), color="tab:red")

    for i, box in enumerate(keep_out):
        ax.add_patch(
            Rectangle(
                box.xy_min,
                box.xy_max[0] - box.xy_min[0],
                box.xy_max[1] - box.xy_min[1],
                color="0.8",
                zorder=0,
                label="keep-out (table)" if i == 0 else None,
            )
        )

    best, worst = task_map.best, task_map.worst
    ax.plot(best.x, best.y, "*", color="tab:orange", mec="k", ms=16, label="best")
    _arrow(ax, best, 3 * step, color="tab:orange")
    ax.plot(worst.x, worst.y, "X", color="tab:purple", mec="k", ms=11, label="worst")
    _arrow(ax, worst, 3 * step, color="tab:purple")

    tcp = task.poses()[:, :2, 3]
    xs = np.concatenate([task_map.x, tcp[:, 0]])
    ys = np.concatenate([task_map.y, tcp[:, 1]])
    pad = 4 * step
    ax.set_xlim(xs.min() - pad, xs.max() + pad)
    ax.set_ylim(ys.min() - pad, ys.max() + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m] (task frame)")
    ax.set_ylabel("y [m] (task frame)")
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(
        title
        or (
            f"TS-ITCM of the {task.kind} task: {len(task_map)} base cells\n"
            f"from a {task_map.map_cells}-cell ITCM, {task.n_poses} TCP poses"
        ),
        fontsize=10,
    )
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    return path


def plot_map(itcm_map: ItcmMap, path: str | Path) -> None:
    """Top-down picture of a map for a person, written atomically as PNG.

    One square per base position (x, y) in the TCP frame, coloured by the best
    score over the cells at that position (all heights and orientations), and a
    short line from it along the robot's forward direction (the base's x axis)
    of that best cell. The TCP is the star at the origin.
    """
    fig = Figure(figsize=(7.0, 6.0), dpi=120)
    ax = fig.add_subplot()
    step = itcm_map.grid.step
    if len(itcm_map):
        xy = itcm_map.cells[:, :2]
        order = np.lexsort((-itcm_map.score, xy[:, 1], xy[:, 0]))
        first = np.ones(order.size, bool)
        first[1:] = np.any(np.diff(xy[order], axis=0) != 0, axis=1)
        best = order[first]
        centres = itcm_map.centres()[best]
        p = centres[:, :2, 3]
        forward = centres[:, :2, 0]
        norm = np.linalg.norm(forward, axis=1, keepdims=True)
        forward = np.divide(forward, norm, out=np.zeros_like(forward), where=norm > 1e-9)
        score = itcm_map.score[best]
        marker = ax.scatter(
            p[:, 0], p[:, 1], c=score, cmap="viridis", vmin=0, vmax=1, marker="s", s=30
        )
        segments = np.stack([p, p + 0.8 * step * forward], axis=1)
        ax.add_collection(LineCollection(segments, colors="black", linewidths=0.6))
        fig.colorbar(marker, ax=ax, label="best score at (x, y)")
    ax.plot([0.0], [0.0], marker="*", color="red", markersize=12, label="TCP")
    ax.set_aspect("equal")
    ax.set_xlabel("base x in the TCP frame [m]")
    ax.set_ylabel("base y in the TCP frame [m]")
    meta = itcm_map.meta
    ax.set_title(
        f"{meta.kind.upper()} at TCP height {meta.reference_height:g} m: "
        f"{len(itcm_map)} cells (lines: robot forward)",
        fontsize=10,
    )
    ax.legend(loc="upper right")
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, format="png")
