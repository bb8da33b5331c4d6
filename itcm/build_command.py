"""`itcm build`: recordings → ITCM file; `itcm export`: a map file → text and PNG.

    itcm build BAGS... --out MAP [--scenario FILE] [--png PATH] [--text PATH]
    itcm export MAP [--text PATH] [--png PATH]

A scenario file's `[build]` table sets `BuildSettings`, its `[robot]` table
`RobotSettings`. Every output is written atomically, and only after the whole map
is built, so a bad recording leaves no file behind.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from itcm.atomic import atomic_path
from itcm.builder import BuildSettings, build_map
from itcm.errors import InvalidSetting
from itcm.map import ItcmMap
from itcm.mapfile import export_text, load_map, save_map
from itcm.recording import expand_paths, load_recording
from itcm.robot import RobotSettings, TiagoKinematics
from itcm.settings import from_dict, load_toml


def _table(data: dict, name: str, path: str | Path) -> dict:
    table = data.get(name, {})
    if not isinstance(table, dict):
        raise InvalidSetting(f"{path}: [{name}] must be a table")
    return table


def load_robot(path: str | Path | None) -> RobotSettings:
    """Robot settings from a scenario file's `[robot]` table (defaults without one)."""
    if path is None:
        return RobotSettings()
    return from_dict(RobotSettings, _table(load_toml(path), "robot", path), f"{path} [robot]")


def load_scenario(path: str | Path | None) -> tuple[BuildSettings, RobotSettings]:
    """Build and robot settings from a scenario file's `[build]` and `[robot]` tables."""
    if path is None:
        return BuildSettings(), RobotSettings()
    build = _table(load_toml(path), "build", path)
    return from_dict(BuildSettings, build, f"{path} [build]"), load_robot(path)


def save_map_png(itcm_map: ItcmMap, path: str | Path) -> None:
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


def summary(itcm_map: ItcmMap, seconds: float | None = None) -> str:
    """A few lines describing a map: samples, cells, scores, extent, centre error."""
    meta = itcm_map.meta
    lo, hi = itcm_map.extent()
    score = itcm_map.score
    lines = [
        f"samples read {meta.n_samples}, in the height band {meta.n_kept}, "
        f"cells {len(itcm_map)} (lift {meta.lift:.3f} m)",
        f"score {score.min():.3f} … {score.max():.3f}" if len(score) else "score: no cells",
        "extent [m] " + ", ".join(f"{a} {lo[i]:.2f} … {hi[i]:.2f}" for i, a in enumerate("xyz")),
        "mean offset from the cell centres: x {:.4f} m, y {:.4f} m, z {:.4f} m, "
        "rotation {:.3f} rad".format(*meta.centre_error, meta.centre_angle),
    ]
    if seconds is not None:
        lines.append(f"built in {seconds:.2f} s")
    return "\n".join(lines)


def _stage(message: str) -> None:
    print(f"itcm build: {message}", file=sys.stderr, flush=True)


def build_and_write(
    q_arm: np.ndarray,
    lift: np.ndarray,
    kinematics: TiagoKinematics,
    settings: BuildSettings,
    out: str | Path,
    sources: Sequence[str] = (),
    png: str | Path | None = None,
    text: str | Path | None = None,
) -> tuple[ItcmMap, float]:
    """Build the map of samples (see `build_map`), then write `out` and the extras.

    Nothing is written unless the build succeeds. Returns the map and the build
    time [s].
    """
    start = time.perf_counter()
    itcm_map = build_map(q_arm, lift, kinematics, settings, sources)
    seconds = time.perf_counter() - start
    _stage(f"writing {out}")
    save_map(itcm_map, out)
    if text:
        export_text(itcm_map, text)
    if png:
        save_map_png(itcm_map, png)
    return itcm_map, seconds


def run_build(args: argparse.Namespace) -> int:
    settings, robot = load_scenario(args.scenario)
    paths = expand_paths(args.bags)
    _stage(f"reading {len(paths)} recording(s)")
    recording = load_recording(paths)
    _stage(
        f"building the map from {len(recording)} samples "
        f"({recording.duration_s / 60:.1f} min of recording)"
    )
    itcm_map, seconds = build_and_write(
        recording.arm(),
        recording.lift(),
        TiagoKinematics(robot),
        settings,
        args.out,
        recording.sources,
        args.png,
        args.text,
    )
    print(summary(itcm_map, seconds))
    return 0


def run_export(args: argparse.Namespace) -> int:
    if not (args.text or args.png):
        raise InvalidSetting("give --text PATH and/or --png PATH")
    itcm_map = load_map(args.map)
    if args.text:
        export_text(itcm_map, args.text)
    if args.png:
        save_map_png(itcm_map, args.png)
    print(summary(itcm_map))
    return 0


def add_build_command(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "build",
        help="build an ITCM from recorded joint states",
        description="Build an ITCM from recordings (ROS 1/ROS 2 bags or .npz).",
    )
    p.add_argument("bags", nargs="+", metavar="BAGS", help="recordings to read")
    p.add_argument("--out", required=True, metavar="MAP", help="map file to write (.npz)")
    p.add_argument("--scenario", metavar="FILE", help="scenario TOML ([build], [robot])")
    p.add_argument("--png", metavar="PATH", help="also write a top-down picture")
    p.add_argument("--text", metavar="PATH", help="also write the thesis' text format")
    p.set_defaults(func=run_build)


def add_export_command(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "export",
        help="write a map file as text and/or PNG",
        description="Convert a map file to the thesis' text format and/or a picture.",
    )
    p.add_argument("map", metavar="MAP", help="map file written by `itcm build`")
    p.add_argument("--text", metavar="PATH", help="text map to write")
    p.add_argument("--png", metavar="PATH", help="picture to write")
    p.set_defaults(func=run_export)
