"""Task maps of several capability maps side by side (the thesis' Fig. 5).

Each map (an ITCM, an ICM, an IHCM, ...) is merged for the same task
(`itcm.merge.plan`); the result lists per map its kind, cell count, the extent of
its base poses in the task frame, and its best and worst pose, and a picture
shows one panel per map on the same axes.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from itcm.atomic import atomic_path
from itcm.errors import NoFeasibleBase
from itcm.map import ItcmMap
from itcm.merge import plan
from itcm.plot import draw_keep_out
from itcm.task import Task
from itcm.task_settings import TaskSettings
from itcm.taskmap import TaskMap


@dataclass(frozen=True)
class Compared:
    """One map's task map, or why it has none.

    Attributes:
        name: the map's label (its file name).
        kind: `MapMeta.kind` ("itcm", "icm", "ihcm", ...).
        map_cells: cells of the map.
        task_map: its TS map, None when no base pose does the task.
        reason: the `NoFeasibleBase` message when `task_map` is None.
    """

    name: str
    kind: str
    map_cells: int
    task_map: TaskMap | None
    reason: str = ""

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON values: counts, extents [m] in the task frame, best and worst."""
        d: dict[str, Any] = {"name": self.name, "kind": self.kind, "map_cells": self.map_cells}
        tm = self.task_map
        if tm is None:
            return {**d, "cells": 0, "reason": self.reason}
        return {
            **d,
            "cells": len(tm),
            "extent_task_frame": {
                "x": [float(tm.x.min()), float(tm.x.max())],
                "y": [float(tm.y.min()), float(tm.y.max())],
                "lift": [float(tm.lift.min()), float(tm.lift.max())],
            },
            "positions": len(np.unique(tm.cells[:, :2], axis=0)),
            "best": {"task": tm.best.as_dict(), "world": tm.best_world.as_dict()},
            "worst": {"task": tm.worst.as_dict(), "world": tm.worst_world.as_dict()},
        }


def compare_maps(
    maps: dict[str, ItcmMap], settings: TaskSettings
) -> tuple[Task | None, list[Compared]]:
    """Merge every map for the task of `settings`; a map that can't do it is kept with why."""
    out, task = [], None
    for name, m in maps.items():
        try:
            task, tm = plan(m, settings)
        except NoFeasibleBase as err:
            out.append(Compared(name, m.meta.kind, len(m), None, str(err)))
            continue
        out.append(Compared(name, m.meta.kind, len(m), tm))
    return task, out


def plot_compare(
    compared: list[Compared],
    task: Task | None,
    settings: TaskSettings,
    path: str | Path,
    dpi: int = 100,
) -> Path:
    """One top-down panel per map, same axes and colour scale, written atomically.

    Each base cell is a short line along the robot's forward axis coloured by its
    score (the best yaw of a position drawn last), the task's TCP positions are
    red dots, the keep-out areas grey, the best pose a star and the worst a cross.
    """
    maps = [c.task_map for c in compared if c.task_map is not None]
    xs = np.concatenate([tm.x for tm in maps] + [np.zeros(1)])
    ys = np.concatenate([tm.y for tm in maps] + [np.zeros(1)])
    pad = 0.15
    xlim, ylim = (xs.min() - pad, xs.max() + pad), (ys.min() - pad, ys.max() + pad)
    n = len(compared)
    fig = Figure(figsize=(4.2 * n + 1.0, 4.6), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, n, sharex=True, sharey=True, squeeze=False)[0]
    norm = Normalize(0.0, 1.0)
    mappable = None
    for ax, c in zip(axes, compared, strict=True):
        draw_keep_out(ax, settings.keep_out, "0.85")
        tm = c.task_map
        if tm is not None:
            order = np.argsort(tm.score, kind="stable")
            x, y, yaw, s = tm.x[order], tm.y[order], tm.yaw[order], tm.score[order]
            step = tm.step
            mappable = ax.quiver(
                x,
                y,
                np.cos(yaw) * step * 0.6,
                np.sin(yaw) * step * 0.6,
                s,
                cmap="viridis",
                norm=norm,
                angles="xy",
                scale_units="xy",
                scale=1,
                width=0.006,
            )
            for pose, marker, colour in (
                (tm.best, "*", "tab:orange"),
                (tm.worst, "X", "tab:purple"),
            ):
                ax.plot(pose.x, pose.y, marker, color=colour, mec="k", ms=12)
            title = f"{c.name} ({c.kind}): {len(tm)} base cells"
        else:
            ax.text(0.5, 0.5, "no base pose\ndoes the task", ha="center", transform=ax.transAxes)
            title = f"{c.name} ({c.kind}): 0 base cells"
        if task is not None:
            tcp = task.poses()[:, :2, 3]
            ax.plot(tcp[:, 0], tcp[:, 1], "o", color="tab:red", ms=5)
        ax.set_title(title, fontsize=9)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal")
        ax.grid(True, lw=0.3, alpha=0.5)
        ax.set_xlabel("x [m] (task frame)")
    axes[0].set_ylabel("y [m] (task frame)")
    if mappable is not None:
        fig.colorbar(mappable, ax=list(axes), label="task-map score", shrink=0.8)
    path = Path(path)
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    return path
