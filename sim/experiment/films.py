"""Pictures of the experiment: the three poses on the TS-ITCM, and per condition a
film of the head camera with snapshots at the start, the pick and the place.

The film of a condition re-runs one logged trial (participant 0's first
successful recorded one, else its first trial) from its seed and settings with
the head camera written to an MP4; the operator's view is the same as in the
logged trial, so its outcome is too. Snapshots are the film's frames at the
trial's start, at its first "close" (pick) and its last "release" (place).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import imageio.v2 as imageio
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from itcm.atomic import atomic_path
from itcm.merge import TaskMap
from sim.experiment.conditions import Condition
from sim.experiment.trials import replay_inputs
from sim.operator.trial import run_trial
from sim.views import write_png

COLOURS = {"Expert": "tab:gray", "ITCM-high": "tab:green", "ITCM-low": "tab:red"}
SNAPSHOTS = (("start", None), ("pick", "close"), ("place", "release"))
"""Snapshot name and the phase whose (last) start time it shows; None: the first frame."""


def plot_poses(
    task_map: TaskMap, conditions: Sequence[Condition], scene_xy: dict[str, tuple], path: Path
) -> None:
    """Top-down PNG: the TS-ITCM's base cells coloured by score, the three conditions'
    base poses as arrows along the base's x axis, and the pick/place positions (world)."""
    fig = Figure(figsize=(6.4, 5.6), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    T = task_map.T_world_task
    xy = np.column_stack(
        [task_map.x, task_map.y, np.zeros_like(task_map.x), np.ones_like(task_map.x)]
    )
    world = xy @ T.T
    dots = ax.scatter(world[:, 0], world[:, 1], c=task_map.score, s=6, cmap="viridis", lw=0)
    fig.colorbar(dots, ax=ax, label="TS-ITCM score")
    for c in conditions:
        ax.annotate(
            "",
            xy=(c.x + 0.15 * math.cos(c.yaw), c.y + 0.15 * math.sin(c.yaw)),
            xytext=(c.x, c.y),
            arrowprops={"arrowstyle": "-|>", "lw": 2.0, "color": COLOURS[c.name]},
        )
        ax.plot(c.x, c.y, "o", color=COLOURS[c.name], label=c.name)
    for name, (x, y) in scene_xy.items():
        ax.plot(x, y, "k+", ms=10)
        ax.annotate(name, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m] (task frame)")
    ax.set_ylabel("y [m]")
    ax.legend(fontsize=8, frameon=False)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    with atomic_path(path, ".png") as tmp:
        fig.savefig(tmp, format="png", metadata={"Software": None})


def film_record(records: Sequence[dict[str, Any]], condition: str) -> dict[str, Any]:
    """The trial a condition's film shows (see the module docstring)."""
    mine = [r for r in records if r["row"]["condition"] == condition]
    first = min(r["row"]["participant"] for r in mine)
    mine = [r for r in mine if r["row"]["participant"] == first]
    good = [r for r in mine if r["row"]["success"] and not r["row"]["practice"]]
    return (good or mine)[0]


def film_condition(record: dict[str, Any], out: Path, slug: str) -> list[Path]:
    """Re-run `record` with the head camera filmed: out/<slug>.mp4 and
    out/<slug>_{start,pick,place}.png; returns the paths written."""
    scenario, pose, participant, n, seed = replay_inputs(record)
    mp4 = out / f"{slug}.mp4"
    with atomic_path(mp4, ".mp4") as video:
        rerun = run_trial(scenario, pose, participant, n, seed, video=video)
    fps = scenario.trial.video_fps
    reader = imageio.get_reader(mp4, format="FFMPEG")
    try:
        frames = reader.count_frames()
        written = [mp4]
        for name, phase in SNAPSHOTS:
            t = 0.0 if phase is None else rerun["phase_times_s"].get(phase)
            if t is None:
                continue
            png = out / f"{slug}_{name}.png"
            write_png(png, reader.get_data(min(frames - 1, round(t * fps))))
            written.append(png)
    finally:
        reader.close()
    return written
