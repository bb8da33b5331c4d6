"""`itcm build`: recordings → ITCM file; `itcm export`: a map file → text and PNG.

    itcm build BAGS... --out MAP [--scenario FILE] [--png PATH] [--slices PATH] [--text PATH]
    itcm export MAP [--text PATH] [--png PATH] [--slices PATH]

A scenario file's `[build]` table sets `BuildSettings`, its `[robot]` table
`RobotSettings`. Every output is written atomically, and only after the whole map
is built, so a bad recording leaves no file behind. Recordings at several lifts are
kept apart (`itcm.lifts`): each file's lift and base layer is printed, and lifts
that would share a layer are refused.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from itcm.builder import BuildSettings, build_map
from itcm.errors import InvalidSetting
from itcm.lifts import file_lifts
from itcm.map import ItcmMap
from itcm.mapfile import export_text, load_map, save_map
from itcm.plot import plot_map, plot_map_slices
from itcm.recording import expand_paths, load_recording
from itcm.robot import RobotSettings, TiagoKinematics
from itcm.selection import cell_offsets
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
    if len(itcm_map):
        dp, angle = cell_offsets(itcm_map.grid, itcm_map.cells, itcm_map.T_tcp_base)
        lines.append(
            "largest offset from the cell centres: x {:.4f} m, y {:.4f} m, z {:.4f} m, "
            "total {:.4f} m, rotation {:.3f} rad".format(
                *np.abs(dp).max(axis=0), np.linalg.norm(dp, axis=1).max(), angle.max()
            )
        )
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
    reference_lift: float | None = None,
    slices: str | Path | None = None,
) -> tuple[ItcmMap, float]:
    """Build the map of samples (see `build_map`), then write `out` and the extras.

    Nothing is written unless the build succeeds. Returns the map and the build
    time [s].
    """
    start = time.perf_counter()
    itcm_map = build_map(q_arm, lift, kinematics, settings, sources, reference_lift)
    seconds = time.perf_counter() - start
    _stage(f"writing {out}")
    save_map(itcm_map, out)
    if text:
        export_text(itcm_map, text)
    if png:
        plot_map(itcm_map, png)
    if slices:
        plot_map_slices(itcm_map, slices)
    return itcm_map, seconds


def run_build(args: argparse.Namespace) -> int:
    settings, robot = load_scenario(args.scenario)
    paths = expand_paths(args.bags)
    _stage(f"reading {len(paths)} recording(s)")
    recordings = [load_recording([p]) for p in paths]
    sources = [s for r in recordings for s in r.sources]
    lifts = [r.lift() for r in recordings]
    reference_lift, per_file = file_lifts(
        lifts, sources, settings.grid.step, settings.lift_tolerance
    )
    for f in per_file:
        _stage(f.line())
    n = sum(len(r) for r in recordings)
    minutes = sum(r.duration_s for r in recordings) / 60
    _stage(f"building the map from {n} samples ({minutes:.1f} min of recording)")
    itcm_map, seconds = build_and_write(
        np.concatenate([r.arm() for r in recordings]),
        np.concatenate(lifts),
        TiagoKinematics(robot),
        settings,
        args.out,
        sources,
        args.png,
        args.text,
        reference_lift,
        args.slices,
    )
    print(summary(itcm_map, seconds))
    return 0


def run_export(args: argparse.Namespace) -> int:
    if not (args.text or args.png or args.slices):
        raise InvalidSetting("give --text PATH, --png PATH and/or --slices PATH")
    itcm_map = load_map(args.map)
    if args.text:
        export_text(itcm_map, args.text)
    if args.png:
        plot_map(itcm_map, args.png)
    if args.slices:
        plot_map_slices(itcm_map, args.slices)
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
    p.add_argument("--slices", metavar="PATH", help="also write one slice per grasp yaw (PNG)")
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
    p.add_argument("--slices", metavar="PATH", help="one slice per grasp yaw to write (PNG)")
    p.set_defaults(func=run_export)
