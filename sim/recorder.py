"""Record a workspace sweep through the whole telemanipulation chain into ROS 2 bags.

Operator (reacting to the tracking error it sees) → pen (1 kHz) → static scaled
mapping (+ recording filter) → whole-body controller (50 Hz) → position servos →
MuJoCo physics (500 Hz) → `/joint_states` (50 Hz, all robot joints, sim-time
stamps) and the pen's own stream on `/master/pose`. A long sweep is cut into
shards, each an independent process with its own bag (time slices of one schedule,
or one operator session each: `sim/sweep.py`); the builder reads the shards as one
recording.
"""

from __future__ import annotations

import dataclasses
import multiprocessing as mp
import os
import queue
import shutil
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from itcm.bags import BagWriter
from itcm.errors import InvalidSetting
from itcm.robot import TiagoKinematics
from sim.controller import ControllerSettings
from sim.master import MasterDevice, MasterSettings
from sim.physics import ROBOT_JOINTS, Physics
from sim.scene import GRIPPER_CLOSED, GRIPPER_OPEN, SceneSettings
from sim.slave import Slave
from sim.sweep import Sweep, SweepSettings


@dataclass(frozen=True)
class RecordSettings:
    """A recording session (a scenario's `[record]` table).

    Attributes:
        minutes: sweep duration [min] (the thesis swept 53 min 17 s).
        shards: independent time slices, run in parallel processes.
        workers: processes (0: all local cores).
        joint_state_hz: `/joint_states` rate [Hz].
        master_log: also write the pen stream (`master.rate_hz`) to `/master/pose`.
        lift: lift [m], fixed during the sweep.
        approach: [s] before each shard's bag starts, the arm tracks the sweep's first
            goal from the home pose (as the thesis' operator started the recording
            with the gripper on the plane); not recorded.
        master, sweep, controller: the chain's parts.
    """

    minutes: float = 1.0
    shards: int = 1
    workers: int = 0
    joint_state_hz: float = 50.0
    master_log: bool = True
    lift: float = 0.03
    approach: float = 5.0
    master: MasterSettings = field(default_factory=MasterSettings)
    sweep: SweepSettings = field(default_factory=SweepSettings)
    controller: ControllerSettings = field(default_factory=ControllerSettings)

    def __post_init__(self) -> None:
        if not self.minutes > 0:
            raise InvalidSetting(f"record minutes must be > 0, got {self.minutes}")
        if self.shards < 1:
            raise InvalidSetting(f"record shards must be ≥ 1, got {self.shards}")
        ratio = self.controller.rate_hz / self.joint_state_hz
        if abs(ratio - round(ratio)) > 1e-9 or ratio < 1:
            raise InvalidSetting(
                f"joint_state_hz {self.joint_state_hz} must divide the control rate "
                f"{self.controller.rate_hz} Hz"
            )

    @property
    def duration(self) -> float:
        return 60.0 * self.minutes


@dataclass(frozen=True)
class ShardResult:
    """What one shard wrote: path, message counts, simulated and wall time [s]."""

    path: str
    joint_states: int
    master_samples: int
    sim_seconds: float
    wall_seconds: float


def recording_scene(scene: SceneSettings, record: RecordSettings) -> SceneSettings:
    """The scene of a recording: free space (no furniture), base at the origin."""
    return dataclasses.replace(scene, furniture=False, base_pose=(0.0, 0.0, 0.0), lift=record.lift)


def shard_window(record: RecordSettings, index: int) -> tuple[float, float]:
    """[start, end) [s] of shard `index`, on the control period's grid."""
    periods = round(record.duration * record.controller.rate_hz)
    bounds = np.linspace(0, periods, record.shards + 1).round().astype(int)
    dt = 1.0 / record.controller.rate_hz
    return bounds[index] * dt, bounds[index + 1] * dt


def record_shard(
    scene: SceneSettings,
    record: RecordSettings,
    index: int,
    path: Path,
    progress: Any = None,
) -> ShardResult:
    """Run shard `index` of the sweep and write its bag to `path`.

    `progress`, if given, receives `put(seconds)` of simulated time as it advances.
    On an exception (or Ctrl-C) the bag is closed with what was recorded so far.
    """
    wall = time.perf_counter()
    scene = recording_scene(scene, record)
    physics = Physics(scene)
    slave = Slave(physics, record.controller)
    device = MasterDevice(record.master)
    sweep = Sweep(record.master, record.sweep, record.duration)
    start, end = shard_window(record, index)
    operator = sweep.session(start, index, record.shards)
    dt = slave.controller.dt
    js_every = round(record.controller.rate_hz / record.joint_state_hz)
    per_period = max(1, round(record.master.rate_hz * dt))
    periods = round((end - start) / dt)
    chunk = max(1, round(record.controller.rate_hz * record.sweep.reaction))  # operator's period
    n_js = n_master = 0
    if record.approach > 0:  # unrecorded: the arm brought to where the sweep starts
        first_pen = operator.pen(np.array([start]), 0.0)
        T_first = device.goal(first_pen.position, first_pen.rpy)[0]
        for _ in range(round(record.approach / dt)):
            slave.step(T_first)
    hold = slave.controller.frame_pose()  # the controlled frame's goal until first coupled
    with BagWriter(path, ROBOT_JOINTS) as bag:
        for first in range(0, periods, chunk):
            count = min(chunk, periods - first)
            t = start + (first + np.arange(count * per_period) / per_period) * dt
            pen = operator.pen(t, slave.controller.error(hold).position)
            at_control = pen.at(slice(None, None, per_period))
            goals = device.goals(at_control, hold)
            hold = goals[-1]
            T_pen = pen.poses() if record.master_log else None
            for k in range(count):
                physics.set_gripper(
                    GRIPPER_CLOSED if at_control.gripper[k] else GRIPPER_OPEN, teleport=False
                )
                slave.step(goals[k])
                stamp_ns = round((start + (first + k + 1) * dt) * 1e9)
                if (first + k + 1) % js_every == 0:
                    bag.write_joint_state(
                        stamp_ns, physics.joint_positions(), physics.joint_velocities()
                    )
                    n_js += 1
            if T_pen is not None:
                bag.write_master_many(
                    np.rint(t * 1e9).astype(np.int64), T_pen, pen.coupled, pen.gripper
                )
                n_master += len(t)
            if progress is not None:
                progress.put(count * dt)
    physics.close()
    return ShardResult(str(path), n_js, n_master, periods * dt, time.perf_counter() - wall)


def shard_paths(out: Path, shards: int) -> list[Path]:
    """One bag at `out` for a single shard, else `out/shard_000`, `out/shard_001`, …"""
    return [out] if shards == 1 else [out / f"shard_{i:03d}" for i in range(shards)]


def record(
    scene: SceneSettings, settings: RecordSettings, out: Path, show_progress: bool = True
) -> list[ShardResult]:
    """Record the whole sweep; shards run in parallel processes on the local cores.

    Shard bags of an earlier recording at `out` that this one would not overwrite
    are removed first, so the folder never mixes two recordings.
    """
    lo, hi = TiagoKinematics(scene.robot).lift_limits
    if not lo <= settings.lift <= hi:
        raise InvalidSetting(
            f"record lift {settings.lift} m is outside the lift's range [{lo}, {hi}] m"
        )
    paths = shard_paths(Path(out), settings.shards)
    if settings.shards > 1 and Path(out).is_dir():
        for stale in set(Path(out).glob("shard_*")) - set(paths):
            shutil.rmtree(stale)
    bar = tqdm(
        total=settings.duration,
        unit="sim s",
        disable=not show_progress,
        bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} sim s [{elapsed}<{remaining}]",
    )
    try:
        if settings.shards == 1:
            return [record_shard(scene, settings, 0, paths[0], _BarQueue(bar))]
        workers = settings.workers or os.cpu_count() or 1
        ctx = mp.get_context("spawn")
        # One shard per core: keep each worker's BLAS to one thread (inherited at spawn).
        for var in _THREAD_VARS:
            os.environ.setdefault(var, "1")
        with (
            ctx.Manager() as manager,
            ProcessPoolExecutor(min(workers, settings.shards), ctx) as pool,
        ):
            queue = manager.Queue()
            futures = [
                pool.submit(record_shard, scene, settings, i, p, queue) for i, p in enumerate(paths)
            ]
            while not all(f.done() for f in futures):
                _drain(queue, bar, timeout=0.2)
            _drain(queue, bar, timeout=0.0)
            return [f.result() for f in futures]
    finally:
        bar.close()


_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


class _BarQueue:
    """`put(seconds)` straight into a tqdm bar (the single-process case)."""

    def __init__(self, bar: tqdm) -> None:
        self.bar = bar

    def put(self, seconds: float) -> None:
        self.bar.update(seconds)


def _drain(progress: Any, bar: tqdm, timeout: float) -> None:
    """Move every progress report waiting in `progress` into the bar."""
    try:
        bar.update(progress.get(timeout=timeout) if timeout else progress.get_nowait())
        while True:
            bar.update(progress.get_nowait())
    except queue.Empty:
        pass
