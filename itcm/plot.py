"""Top-down pictures for a person: an ITCM (`plot_map`, and one slice per grasp yaw,
`plot_map_slices`) and a TS-ITCM (`plot_task_map`, one panel per lift).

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


def draw_keep_out(ax, keep_out: Sequence[KeepOut], color: str, label: str | None = None) -> None:
    """The keep-out rectangles (tables) under everything else; `label` on the first."""
    for i, box in enumerate(keep_out):
        ax.add_patch(
            Rectangle(
                box.xy_min,
                box.xy_max[0] - box.xy_min[0],
                box.xy_max[1] - box.xy_min[1],
                color=color,
                zorder=0,
                label=label if i == 0 else None,
            )
        )


def _save(fig: Figure, path: Path, dpi: int) -> Path:
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    return path


def task_map_figure(
    task_map: TaskMap,
    task: Task,
    *,
    title: str | None = None,
    size_px: tuple[int, int] = (900, 750),
    dpi: int = 100,
    keep_out: Sequence[KeepOut] = (),
) -> Figure:
    """The top-down picture of `task_map` and `task`, one panel per lift.

    In each panel a base pose of that lift is a short line from its position along
    the robot's forward (x) direction, coloured by score (one scale for all panels);
    the TCP positions of the task are dots with an arrow per grasp along its
    approach (ending at the TCP), pre-grasps are rings; the best pose is a star with
    a thick arrow, the worst a cross, each in its lift's panel; `keep_out` areas
    (tables) are grey and drawn whole. The legend sits below the panels, off the
    cells. The figure is `size_px` (width, height) pixels.
    """
    fig = Figure(figsize=(size_px[0] / dpi, size_px[1] / dpi), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    step = task_map.step
    lifts = np.unique(np.round(task_map.lift, 9))
    cols = min(lifts.size, 2)
    rows = math.ceil(lifts.size / cols)
    grid = fig.subplots(rows, cols, sharex=True, sharey=True, squeeze=False).ravel()
    for ax in grid[lifts.size :]:
        ax.set_visible(False)
    axes = grid[: lifts.size]
    lo, hi = float(task_map.score.min()), float(task_map.score.max())
    norm = Normalize(vmin=lo, vmax=hi if hi > lo else lo + 1e-9)
    best, worst = task_map.best, task_map.worst
    for ax, lift in zip(axes, lifts, strict=True):
        here = np.flatnonzero(np.abs(task_map.lift - lift) < 1e-9)
        here = here[np.argsort(task_map.score[here], kind="stable")]
        x, y, yaw = task_map.x[here], task_map.y[here], task_map.yaw[here]
        ends = np.stack([x + 0.6 * step * np.cos(yaw), y + 0.6 * step * np.sin(yaw)], axis=1)
        segments = np.stack([np.stack([x, y], axis=1), ends], axis=1)
        lines = LineCollection(segments, cmap="viridis", norm=norm, linewidths=1.2)
        lines.set_array(task_map.score[here])
        ax.add_collection(lines)
        _draw_task(ax, task, step)
        draw_keep_out(ax, keep_out, "0.8", "keep-out (table)")
        for pose, marker, colour, size, name in (
            (best, "*", "tab:orange", 16, "best"),
            (worst, "X", "tab:purple", 11, "worst"),
        ):
            if abs(pose.lift - lift) < 1e-9:
                ax.plot(pose.x, pose.y, marker, color=colour, mec="k", ms=size, label=name)
                _arrow(ax, pose, 3 * step, color=colour)
        ax.set_title(f"lift {lift:.3f} m: {here.size} cells", fontsize=9)
        ax.set_aspect("equal")
        ax.grid(True, lw=0.3, alpha=0.5)
    for ax in axes:
        ax.set_xlabel("x [m] (task frame)", fontsize=9)
        ax.set_ylabel("y [m] (task frame)", fontsize=9)
    xs = [task_map.x, task.poses()[:, 0, 3]]
    ys = [task_map.y, task.poses()[:, 1, 3]]
    for box in keep_out:
        xs.append(np.array([box.xy_min[0], box.xy_max[0]]))
        ys.append(np.array([box.xy_min[1], box.xy_max[1]]))
    xs, ys = np.concatenate(xs), np.concatenate(ys)
    pad = 2 * step
    axes[0].set_xlim(xs.min() - pad, xs.max() + pad)
    axes[0].set_ylim(ys.min() - pad, ys.max() + pad)
    fig.colorbar(
        ScalarMappable(norm=norm, cmap="viridis"),
        ax=axes.tolist(),
        label="TS-ITCM score",
        shrink=0.8,
    )
    handles: dict[str, object] = {}
    for ax in axes:
        for h, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, h)
    fig.legend(
        list(handles.values()), list(handles), loc="outside lower center", ncols=6, fontsize=8
    )
    fig.suptitle(
        title
        or (
            f"TS-ITCM of the {task.kind} task: {len(task_map)} base cells "
            f"from a {task_map.map_cells}-cell ITCM, {task.n_poses} TCP poses"
        ),
        fontsize=10,
    )
    return fig


def _draw_task(ax, task: Task, step: float) -> None:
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
    """Write `task_map_figure` as a PNG to `path` (atomically); returns the path."""
    fig = task_map_figure(task_map, task, title=title, size_px=size_px, dpi=dpi, keep_out=keep_out)
    return _save(fig, Path(path), dpi)


def map_slices_figure(itcm_map: ItcmMap, dpi: int = 100) -> Figure:
    """One panel per grasp yaw (the thesis' Fig. 34): for a level TCP at the origin,
    approaching along +x, the base positions in the TCP frame of the map's level
    cells at the reference lift (layer 0), coloured by score (0–1); the base's
    forward direction is the same in a panel, drawn as the panel's arrow.

    A panel's grasp yaw is the TCP's yaw seen from the base, −(base yaw in the TCP
    frame). Panels in increasing grasp yaw from −180°.
    """
    g = itcm_map.grid
    c = itcm_map.cells
    level = (c[:, 3] == 0) & (c[:, 4] == 0) & (c[:, 2] == 0)
    n = g.rot_bins
    cols = math.ceil(math.sqrt(n))
    rows = math.ceil(n / cols)
    fig = Figure(figsize=(2.6 * cols + 1.2, 2.6 * rows + 0.6), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, sharex=True, sharey=True, squeeze=False).ravel()
    centres = itcm_map.centres()
    p = centres[level, :2, 3]
    span = np.abs(p).max() + g.step if p.size else 10 * g.step
    grasp_bins = (-c[:, 5]) % n  # the TCP's yaw bin in the base frame
    norm = Normalize(vmin=0.0, vmax=1.0)
    order = sorted(range(n), key=lambda j: math.remainder(j * g.rot_step, 2 * math.pi))
    for ax, j in zip(axes, order, strict=False):
        here = np.flatnonzero(level & (grasp_bins == j))
        grasp = math.degrees(math.remainder(j * g.rot_step, 2 * math.pi))
        ax.scatter(
            centres[here, 0, 3],
            centres[here, 1, 3],
            c=itcm_map.score[here],
            cmap="viridis",
            norm=norm,
            marker="s",
            s=12,
            linewidths=0,
        )
        ax.plot([0.0], [0.0], "*", color="red", ms=8)
        ax.annotate(
            "", xy=(0.15, 0.0), xytext=(0.0, 0.0), arrowprops={"arrowstyle": "-|>", "color": "red"}
        )
        heading = -j * g.rot_step  # the base's x axis in the TCP frame
        corner = np.array([-0.75 * span, 0.75 * span])
        ax.annotate(
            "",
            xy=corner + 0.2 * span * np.array([math.cos(heading), math.sin(heading)]),
            xytext=corner,
            arrowprops={"arrowstyle": "-|>", "color": "0.3"},
        )
        ax.set_title(f"grasp yaw {grasp:+.1f}°: {here.size} cells", fontsize=8)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=7)
    for ax in axes[n:]:
        ax.set_visible(False)
    axes[0].set_xlim(-span, span)
    axes[0].set_ylim(-span, span)
    fig.supxlabel("base x in the TCP frame [m] (the TCP, red, approaches along +x)", fontsize=9)
    fig.supylabel("base y in the TCP frame [m]", fontsize=9)
    fig.colorbar(ScalarMappable(norm=norm, cmap="viridis"), ax=axes.tolist(), label="score")
    meta = itcm_map.meta
    fig.suptitle(
        f"{meta.kind.upper()} slices for a level TCP at {meta.reference_height:g} m, lift "
        f"{meta.lift:.3f} m (grey arrow: the base's forward direction)",
        fontsize=10,
    )
    return fig


def plot_map_slices(itcm_map: ItcmMap, path: str | Path, dpi: int = 100) -> Path:
    """Write `map_slices_figure` as a PNG to `path` (atomically); returns the path."""
    return _save(map_slices_figure(itcm_map, dpi), Path(path), dpi)


def map_figure(itcm_map: ItcmMap) -> Figure:
    """Top-down picture of a map for a person.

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
    return fig


def plot_map(itcm_map: ItcmMap, path: str | Path) -> Path:
    """Write `map_figure` as a PNG to `path` (atomically); returns the path."""
    return _save(map_figure(itcm_map), Path(path), 120)
