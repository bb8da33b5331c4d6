"""`itcm build`: recordings → ITCM file; `itcm export`: a map file → text and PNG.

    itcm build BAGS... --out MAP [--scenario FILE] [--topic NAME] [--png PATH]
               [--slices PATH] [--text PATH] [--overwrite]
    itcm export MAP [--text PATH] [--png PATH] [--slices PATH] [--overwrite]

A scenario file's `[build]` table sets `BuildSettings`, its `[robot]` table
`RobotSettings` and its `[robot.joints]` table the recording's joint names
(`JointNames`, for a robot that names its joints otherwise). Every output is
written atomically, and only after the whole map is built, so a bad recording
leaves no file behind. Recordings at several lifts are kept apart (`itcm.lifts`):
each file's lift and base layer is printed, and lifts that would share a layer are
refused. Outputs follow `itcm.outputs`: an existing one is an error
unless `--overwrite` is given and it is an earlier output of the same kind; an
input is never an output.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from itcm import outputs
from itcm.build_settings import BuildSettings
from itcm.builder import build_map, validate_samples
from itcm.errors import InvalidRecording, InvalidSetting
from itcm.inputs import read_recordings, recording_paths
from itcm.lifts import file_lifts
from itcm.map import ItcmMap
from itcm.mapfile import export_text, load_map, save_map
from itcm.recording import Recording
from itcm.robot import TiagoKinematics
from itcm.scenario import load_build, load_joint_names, load_robot
from itcm.selection import cell_offsets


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


def _pictures(itcm_map: ItcmMap, png: str | Path | None, slices: str | Path | None) -> None:
    """Draw the top-down picture and/or the slices; matplotlib is imported only then
    (it would be most of the start-up time of a build without pictures)."""
    if not (png or slices):
        return
    from itcm.plot import plot_map, plot_map_slices

    if png:
        plot_map(itcm_map, png)
    if slices:
        plot_map_slices(itcm_map, slices)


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
    _pictures(itcm_map, png, slices)
    return itcm_map, seconds


def check_samples(
    recording: Recording, kinematics: TiagoKinematics, settings: BuildSettings
) -> None:
    """`validate_samples` file by file, so that a bad sample names its file.

    Raises:
        InvalidRecording: "FILE: JOINT = value at sample i is outside its limits …",
            i counted within FILE.
    """
    arm, lift = recording.arm(), recording.lift()
    for source, rows in recording.parts():
        try:
            validate_samples(arm[rows], lift[rows], kinematics, settings)
        except InvalidRecording as err:
            raise InvalidRecording(f"{source}: {err}") from err


def run_build(args: argparse.Namespace) -> int:
    settings, robot = load_build(args.scenario), load_robot(args.scenario)
    joints = load_joint_names(args.scenario)
    paths = recording_paths(args.bags)
    inputs = [*args.bags, *paths, *([args.scenario] if args.scenario else [])]
    claims = [(args.png, outputs.PNG), (args.slices, outputs.PNG), (args.text, outputs.TEXT_MAP)]
    with outputs.claimed(
        [(args.out, outputs.MAP), *claims], overwrite=args.overwrite, inputs=inputs
    ):
        _stage(f"reading {len(paths)} recording(s), topic {args.topic}")
        recording = read_recordings(paths, args.topic, joints, warn=_stage)
        kinematics = TiagoKinematics(robot)
        check_samples(recording, kinematics, settings)
        parts = recording.parts()
        lift = recording.lift()
        reference_lift, per_file = file_lifts(
            [lift[rows] for _, rows in parts],
            [source for source, _ in parts],
            settings.grid.step,
            settings.lift_tolerance,
        )
        for f in per_file:
            _stage(f.line())
        _stage(
            f"building the map from {len(recording)} samples "
            f"({recording.duration_s / 60:.1f} min of recording)"
        )
        itcm_map, seconds = build_and_write(
            recording.arm(),
            lift,
            kinematics,
            settings,
            args.out,
            recording.sources,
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
    with outputs.claimed(
        [(args.png, outputs.PNG), (args.slices, outputs.PNG), (args.text, outputs.TEXT_MAP)],
        overwrite=args.overwrite,
        inputs=[args.map],
    ):
        itcm_map = load_map(args.map)
        if args.text:
            export_text(itcm_map, args.text)
        _pictures(itcm_map, args.png, args.slices)
    print(summary(itcm_map))
    return 0


def _add_overwrite(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace earlier outputs of the same kind (never other files or an input)",
    )


def add_build_command(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "build",
        help="build an ITCM from recorded joint states",
        description="Build an ITCM from recordings (ROS 1/ROS 2 bags or .npz).",
    )
    p.add_argument("bags", nargs="+", metavar="BAGS", help="recordings to read")
    p.add_argument("--out", required=True, metavar="MAP", help="map file to write (.npz)")
    p.add_argument(
        "--scenario", metavar="FILE", help="scenario TOML ([build], [robot], [robot.joints])"
    )
    p.add_argument(
        "--topic",
        default="/joint_states",
        metavar="NAME",
        help="sensor_msgs/JointState topic of the bags (default: %(default)s)",
    )
    p.add_argument("--png", metavar="PATH", help="also write a top-down picture (.png)")
    p.add_argument("--slices", metavar="PATH", help="also write one slice per grasp yaw (.png)")
    p.add_argument("--text", metavar="PATH", help="also write the thesis' text format (.txt)")
    _add_overwrite(p)
    p.set_defaults(func=run_build)


def add_export_command(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "export",
        help="write a map file as text and/or PNG",
        description="Convert a map file to the thesis' text format and/or a picture.",
    )
    p.add_argument("map", metavar="MAP", help="map file written by `itcm build`")
    p.add_argument("--text", metavar="PATH", help="text map to write (.txt)")
    p.add_argument("--png", metavar="PATH", help="picture to write (.png)")
    p.add_argument("--slices", metavar="PATH", help="one slice per grasp yaw to write (.png)")
    _add_overwrite(p)
    p.set_defaults(func=run_export)
