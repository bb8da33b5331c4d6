"""Sinks of the teleoperation loop: what is kept of every control period.

- `BagSink`: a ROS 2 bag (`itcm.bags`): `/joint_states` at its rate, the master's
  own stream (`/master/pose`, `/master/buttons`, every pen sample), and optionally
  the simulator's ground truth `/truth/tcp_pose` and `/truth/cup_pose`
  (`geometry_msgs/PoseStamped` in `base_footprint`) at the joint-state rate.
- `VideoSink`: the head camera (or any camera) as an MP4 (imageio, ffmpeg).
- `MetricsSink`: running figures while the loop runs (path lengths, tracking error).
- `ProgressSink`: simulated seconds to a `put(seconds)` queue, once per operator update.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import imageio.v2 as imageio
import mujoco
import numpy as np

from itcm.bags import BagWriter
from itcm.errors import InvalidSetting
from itcm.transforms import norm
from sim.physics import ROBOT_JOINTS
from sim.scene import HEAD_CAMERA
from sim.teleop import TeleopLoop, Truth

TRUTH_TCP_TOPIC = "/truth/tcp_pose"
TRUTH_CUP_TOPIC = "/truth/cup_pose"
BASE_FRAME = "base_footprint"


class BagSink:
    """Writes the loop into a ROS 2 bag at `path` (closed, and renamed there, by `close`).

    The joint states of an operator update, each with the truth of its instant, are
    written together at its end (and at `close`), in the order of the periods, before
    that update's pen samples: the same messages in the same order as one at a time.

    Args:
        path: the bag's folder.
        joint_state_hz: `/joint_states` rate [Hz]; must divide the control rate.
        master_log: write every pen sample to `/master/pose` and `/master/buttons`
            (once per operator update, the whole window at once).
        truth: also write `/truth/tcp_pose` and (with furniture) `/truth/cup_pose`.

    Attributes:
        joint_states, master_samples: messages written so far.
    """

    def __init__(
        self, path: Path, joint_state_hz: float, master_log: bool = True, truth: bool = False
    ) -> None:
        if not joint_state_hz > 0:
            raise InvalidSetting(f"joint_state_hz must be > 0, got {joint_state_hz}")
        self.joint_state_hz, self.master_log, self.truth = joint_state_hz, master_log, truth
        self.bag = BagWriter(path, ROBOT_JOINTS)
        self.joint_states = self.master_samples = 0
        self._every: int | None = None
        # stamp, q, dq and, with `truth`, the loop's truth then
        self._pending: list[tuple[int, np.ndarray, np.ndarray, Truth | None]] = []

    def period(self, loop: TeleopLoop) -> None:
        if self._every is None:
            ratio = 1.0 / (self.joint_state_hz * loop.dt)
            self._every = round(ratio)
            if self._every < 1 or abs(ratio - self._every) > 1e-9:
                raise InvalidSetting(
                    f"joint_state_hz {self.joint_state_hz} must divide the control rate "
                    f"{1.0 / loop.dt:g} Hz"
                )
        if loop.periods % self._every == 0:
            physics = loop.physics
            truth = loop.truth() if self.truth else None
            self._pending.append(
                (loop.stamp_ns, physics.joint_positions(), physics.joint_velocities(), truth)
            )
        if loop.window_end:
            self._write_joint_states()
        if self.master_log and loop.window_end:
            pen = loop.window_pen
            self.bag.write_master_many(
                np.rint(pen.t * 1e9).astype(np.int64), pen.poses(), pen.coupled, pen.gripper
            )
            self.master_samples += len(pen.t)

    def _write_joint_states(self) -> None:
        """Write the joint states held since the last write, each with its truth."""
        if not self._pending:
            return
        stamps, q, dq, truths = zip(*self._pending, strict=True)
        self._pending = []
        poses = []
        if self.truth:
            poses.append((TRUTH_TCP_TOPIC, BASE_FRAME, np.stack([t.T_base_tcp for t in truths])))
            if truths[0].T_base_cup is not None:
                cups = np.stack([t.T_base_cup for t in truths])
                poses.append((TRUTH_CUP_TOPIC, BASE_FRAME, cups))
        self.bag.write_joint_states(stamps, np.stack(q), np.stack(dq), poses=poses)
        self.joint_states += len(stamps)

    def close(self) -> None:
        """Write the joint states held, then close the bag (twice does nothing)."""
        try:
            if not self.bag.closed:
                self._write_joint_states()
        finally:
            self.bag.close()


class VideoSink:
    """Frames of a camera to an MP4, one every `round(1 / (fps · dt))` control periods
    starting with the first, encoded at the rate that gives (1 / (every · dt)), so the
    video plays in real time whatever `fps` the control rate allows.

    Args:
        path: the MP4 to write (the caller makes it atomic, e.g. `atomic_path`).
        fps: frames per second of simulated time asked for.
        camera: a named or free camera (default: the head camera).
    """

    def __init__(
        self, path: Path, fps: float = 15, camera: str | mujoco.MjvCamera = HEAD_CAMERA
    ) -> None:
        if not fps > 0:
            raise InvalidSetting(f"video fps must be > 0, got {fps}")
        self.path, self.fps, self.camera = path, fps, camera
        self.writer: Any = None
        self.rate = 0.0  # [frames/s] of simulated time, known at the first period
        self.frames = 0

    def period(self, loop: TeleopLoop) -> None:
        every = max(1, round(1.0 / (self.fps * loop.dt)))
        if self.writer is None:
            self.rate = 1.0 / (every * loop.dt)
            self.writer = imageio.get_writer(
                self.path,
                format="FFMPEG",
                fps=self.rate,
                codec="libx264",
                quality=7,
                macro_block_size=8,
            )
        if (loop.periods - 1) % every == 0:
            self.writer.append_data(loop.physics.render(self.camera))
            self.frames += 1

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()


class MetricsSink:
    """Running figures of a trial, updated every control period.

    Attributes:
        tcp_path: path length of the simulated TCP [m] (in `base_footprint`).
        pen_path: path length of the pen [m] in the master frame (every sample).
        tracking_error: the last period's TCP position error to the goal [m].
        max_tracking_error: the largest of them so far [m].
        max_force: the largest force rendered at the pen so far [N].
    """

    def __init__(self) -> None:
        self.tcp_path = self.pen_path = 0.0
        self.tracking_error = self.max_tracking_error = self.max_force = 0.0
        self._tcp: np.ndarray | None = None
        self._pen: np.ndarray | None = None

    def period(self, loop: TeleopLoop) -> None:
        """Add the period's path lengths; its tracking error and force.

        The lengths are `numpy.linalg.norm`'s, bit for bit, without its argument
        handling (a fifth of this sink's time): `itcm.transforms.norm` of a (3,) vector, and
        √(Σ d²) along each row of the (n, 3) steps d of the pen, the step into the
        period's first sample from the last period's last.
        """
        tcp = loop.truth().T_base_tcp[:3, 3]
        if self._tcp is not None:
            self.tcp_path += norm(tcp - self._tcp)
        self._tcp = tcp
        pen = loop.period_pen.position
        if self._pen is None:
            steps = pen[1:] - pen[:-1]
        else:
            steps = np.empty_like(pen)
            np.subtract(pen[1:], pen[:-1], out=steps[1:])
            np.subtract(pen[0], self._pen, out=steps[0])
        self.pen_path += float(np.sqrt((steps * steps).sum(axis=1)).sum())
        self._pen = pen[-1]
        self.tracking_error = norm(loop.goal[:3, 3] - tcp)
        self.max_tracking_error = max(self.max_tracking_error, self.tracking_error)
        self.max_force = max(self.max_force, norm(loop.force_m()))

    def summary(self) -> dict[str, float]:
        """The figures as plain numbers [m], [N]."""
        return {
            "tcp_path_m": self.tcp_path,
            "pen_path_m": self.pen_path,
            "tracking_error_m": self.tracking_error,
            "max_tracking_error_m": self.max_tracking_error,
            "max_force_n": self.max_force,
        }

    def close(self) -> None:
        """Nothing to release."""


class ProgressSink:
    """Reports simulated seconds to `progress.put(seconds)` at the end of each update."""

    def __init__(self, progress: Any) -> None:
        self.progress = progress
        self._reported = 0

    def period(self, loop: TeleopLoop) -> None:
        if loop.window_end:
            self.progress.put((loop.periods - self._reported) * loop.dt)
            self._reported = loop.periods

    def close(self) -> None:
        """Nothing to release."""
