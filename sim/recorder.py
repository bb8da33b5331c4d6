"""Record a workspace sweep through the whole telemanipulation chain into ROS 2 bags.

Operator (reacting to the tracking error it sees) → pen (1 kHz) → static scaled
mapping (+ recording filter) → whole-body controller (50 Hz) → position servos →
MuJoCo physics (500 Hz) → `/joint_states` (50 Hz, all robot joints, sim-time
stamps) and the pen's own stream on `/master/pose`, all through the one
teleoperation loop (`sim.teleop`). A long sweep is cut into shards, each an
independent process with its own bag (time slices of one schedule, or one operator
session each: `sim/sweep.py`); the builder reads the shards as one recording.

Outputs follow the rule of `itcm.outputs`: an existing `out` is replaced only with
`overwrite` and only if it holds an earlier recording, and then whole (a folder
never mixes two recordings). The recording is written in `out.partial/` (created
exclusively: a second `record` into the same path is refused) and moved onto `out`
when every bag is closed. SIGINT and SIGTERM close every bag with what was
recorded and move it onto `out` before the interrupt goes on; a SIGKILL leaves
`out.partial/` with the samples committed up to a few seconds before
(`itcm.partial`). Shard workers die with their parent (PR_SET_PDEATHSIG) and stop
within a simulated second when the parent is interrupted.
"""

from __future__ import annotations

import contextlib
import dataclasses
import multiprocessing as mp
import os
import queue
import shutil
import signal
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.rosbag2 import Reader
from tqdm import tqdm

from itcm.atomic import replace_path
from itcm.bags import JOINT_STATES_TOPIC, MASTER_POSE_TOPIC
from itcm.errors import InvalidSetting, ItcmError
from itcm.executor import die_with_parent, map_tasks, resolve_cluster
from itcm.interrupts import Terminated, raise_signal, signals_raise, uninterrupted
from itcm.outputs import RECORDING, claimed, create_partial, partial_path, write_manifest
from itcm.robot import TiagoKinematics
from sim.controller import LEVEL_HOLDING, ControllerSettings
from sim.master import MasterDevice, MasterSettings
from sim.physics import Physics
from sim.scene import SceneSettings
from sim.sinks import BagSink, ProgressSink
from sim.slave import Slave
from sim.sweep import Sweep, SweepOperator, SweepSettings
from sim.teleop import TeleopLoop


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
    controller: ControllerSettings = LEVEL_HOLDING

    def __post_init__(self) -> None:
        if not self.minutes > 0:
            raise InvalidSetting(f"record minutes must be > 0, got {self.minutes}")
        if self.shards < 1:
            raise InvalidSetting(f"record shards must be ≥ 1, got {self.shards}")
        if self.workers < 0:
            raise InvalidSetting(f"record workers must be ≥ 0 (0: all cores), got {self.workers}")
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
    physics = Physics(recording_scene(scene, record))
    start, end = shard_window(record, index)
    sweep = Sweep(record.master, record.sweep, record.duration)
    session = sweep.session(start, index, record.shards)
    device = MasterDevice(record.master)
    slave = Slave(physics, record.controller)
    if record.approach > 0:  # unrecorded: the arm brought to where the sweep starts
        first = session.pen(np.array([start]), 0.0)
        slave.hold(device.goal(first.position, first.rpy)[0], record.approach)
    bag = BagSink(path, record.joint_state_hz, master_log=record.master_log)
    sinks = [bag] if progress is None else [bag, ProgressSink(progress)]
    try:
        operator = SweepOperator(session, end)
        with TeleopLoop(operator, device, slave, sinks, start=start) as loop:
            seconds = loop.run(end - start)
    finally:
        bag.close()  # also when the loop could not start (closing twice does nothing)
        physics.close()
    return ShardResult(
        str(path), bag.joint_states, bag.master_samples, seconds, time.perf_counter() - wall
    )


def shard_paths(out: Path, shards: int) -> list[Path]:
    """One bag at `out` for a single shard, else `out/shard_000`, `out/shard_001`, …"""
    return [out] if shards == 1 else [out / f"shard_{i:03d}" for i in range(shards)]


def record(
    scene: SceneSettings,
    settings: RecordSettings,
    out: Path,
    show_progress: bool = True,
    overwrite: bool = False,
    cluster: str | None = None,
) -> list[ShardResult]:
    """Record the whole sweep into `out`; shards run in parallel processes on the local cores.

    Args:
        overwrite: replace an earlier recording at `out` (a bag folder, or a folder
            of shard bags that `record` wrote); anything else there is kept.
        cluster: where the shards run (`itcm.executor`; None: local processes, or
            Ray if `RAY_ADDRESS` is set). On Ray every shard writes its bag into
            `out.partial/` itself, so `out` must be on a filesystem every node
            shares; a shard whose worker was lost is run again by Ray
            (`retried_shard`). A single shard runs in this process.

    Raises:
        itcm.outputs.OutputExists: `out` exists and may not be replaced, or
            `out.partial` exists (a recording into `out` is running or was killed).
        KeyboardInterrupt: SIGINT, or `itcm.interrupts.Terminated` for SIGTERM,
            after the bags were closed and moved onto `out`.
    """
    lo, hi = TiagoKinematics(scene.robot).lift_limits
    if not lo <= settings.lift <= hi:
        raise InvalidSetting(
            f"record lift {settings.lift} m is outside the lift's range [{lo}, {hi}] m"
        )
    out = Path(out)
    bar = tqdm(
        total=settings.duration,
        unit="sim s",
        disable=not show_progress,
        bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} sim s [{elapsed}<{remaining}]",
    )
    try:
        with claimed([(out, RECORDING)], overwrite=overwrite), signals_raise():
            if settings.shards == 1:
                return [record_shard(scene, settings, 0, out, _BarQueue(bar))]
            return _record_shards(scene, settings, out, bar, cluster)
    finally:
        bar.close()


def _record_shards(
    scene: SceneSettings, settings: RecordSettings, out: Path, bar: tqdm, cluster: str | None
) -> list[ShardResult]:
    """The shards in worker processes, into `out.partial/`, then moved onto `out`."""
    partial = create_partial(out)
    paths = shard_paths(partial, settings.shards)
    address = resolve_cluster(cluster)
    try:
        if address is None:
            results = _run_workers(scene, settings, paths, bar)
        else:
            results = _run_on_cluster(scene, settings, paths, bar, address)
    except KeyboardInterrupt:
        _finish(partial, out, paths)
        raise
    _finish(partial, out, paths)
    return [dataclasses.replace(r, path=str(out / Path(r.path).name)) for r in results]


def _finish(partial: Path, out: Path, paths: list[Path]) -> None:
    """Move the closed shard bags in `partial` onto `out` (a failure leaves them there)."""
    if any(partial.glob("*.partial")):
        raise ItcmError(f"{partial}: a shard was not closed; what it committed stays there")
    if any(p.is_dir() for p in paths):
        with uninterrupted():  # a second Ctrl-C waits until the recording is in place
            write_manifest(partial, "record")
            replace_path(partial, out)
    elif not any(partial.iterdir()):  # stopped before any shard began: nothing to keep
        partial.rmdir()


def _run_workers(
    scene: SceneSettings, settings: RecordSettings, paths: list[Path], bar: tqdm
) -> list[ShardResult]:
    """Each shard's bag at its path, by worker processes; an interrupt stops them all."""
    workers = settings.workers or os.cpu_count() or 1
    ctx = mp.get_context("spawn")
    # One shard per core: keep each worker's BLAS to one thread (inherited at spawn).
    for var in _THREAD_VARS:
        os.environ.setdefault(var, "1")
    progress, stop = ctx.Queue(), ctx.Event()
    with ProcessPoolExecutor(
        min(workers, len(paths)),
        ctx,
        initializer=_init_worker,
        initargs=(progress, stop, os.getpid()),
    ) as pool:
        futures = [pool.submit(_worker_shard, scene, settings, i, p) for i, p in enumerate(paths)]
        pids: set[int] = set()
        try:
            while not all(f.done() for f in futures):
                _drain(progress, bar, pids, timeout=0.2)
        except BaseException:
            stop.set()  # a shard not yet begun never begins
            for f in futures:
                f.cancel()
            _drain(progress, bar, pids, timeout=0.0)
            for pid in pids:  # a running shard closes its bag now
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGTERM)
            raise
        _drain(progress, bar, pids, timeout=0.0)
        return [f.result() for f in futures]


def _run_on_cluster(
    scene: SceneSettings, settings: RecordSettings, paths: list[Path], bar: tqdm, address: str
) -> list[ShardResult]:
    """Each shard's bag at its path, by Ray tasks (`itcm.executor`); the bar moves per shard.

    An interrupt writes the stop marker beside the shards (the recording's partial
    folder, which every node sees); each running shard then closes its bag within a
    simulated second, and this waits for that (Ray ends a job's tasks with its driver).
    The tasks are not cancelled: Ray's cancel interrupts a task anywhere, once between
    a message's write and its count (a bag of 2,808 messages whose metadata said 2,807).
    """
    jobs = [(scene, settings, i, p) for i, p in enumerate(paths)]
    stop = paths[0].parent / STOP_MARKER
    results: list[ShardResult] = []
    try:
        shards = map_tasks(_retried_job, jobs, workers=len(jobs), cluster=address, cancel=False)
        for result in shards:
            bar.update(result.sim_seconds)
            results.append(result)
    except BaseException:
        stop.touch()
        _await_closed(paths, CLOSE_WAIT_S)
        stop.unlink(missing_ok=True)
        raise
    return results


STOP_MARKER = ".stop"  # in OUT.partial/: the shards on a cluster stop when it appears
# [s] for the stopped shards to close their bags (each within a simulated second of
# sweep, i.e. well under this at the real-time factors of bench_record.py)
CLOSE_WAIT_S = 30.0


def _await_closed(paths: list[Path], timeout: float) -> None:
    """Wait until every begun shard has closed its bag and moved it out of its partial
    folder (`BagWriter.close` writes `metadata.yaml`, then renames: waiting only for the
    metadata raced with the rename), or until `timeout` [s]."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and any(partial_path(p).exists() for p in paths):
        time.sleep(0.1)


class _StopMarker:
    """A cluster shard's progress: stops the shard once the stop marker exists."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def put(self, seconds: float) -> None:
        if self.marker.exists():
            raise Terminated("the recording was stopped")


def _retried_job(job: tuple[SceneSettings, RecordSettings, int, Path]) -> ShardResult:
    return retried_shard(*job)


def retried_shard(
    scene: SceneSettings, record: RecordSettings, index: int, path: Path
) -> ShardResult:
    """`record_shard` as a task that may run again after its worker was lost.

    A closed bag at `path` (the lost attempt finished it) is kept and counted; what
    a lost attempt left unfinished in `path.partial/` is dropped (it lies in the
    recording's own partial folder, which this recording created exclusively) and
    the shard is recorded again from its start, with the same seed. The shard stops
    (its bag closed) once `STOP_MARKER` appears beside `path`.
    """
    path = Path(path)
    if (path / "metadata.yaml").is_file():
        with Reader(path) as reader:
            counts = {c.topic: c.msgcount for c in reader.connections}
        start, end = shard_window(record, index)
        return ShardResult(
            str(path),
            counts.get(JOINT_STATES_TOPIC, 0),
            counts.get(MASTER_POSE_TOPIC, 0),
            end - start,
            0.0,
        )
    stop = path.parent / STOP_MARKER
    if stop.exists():
        raise Terminated("the recording was stopped before this shard began")
    shutil.rmtree(partial_path(path), ignore_errors=True)
    return record_shard(scene, record, index, path, _StopMarker(stop))


_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


class _WorkerProgress:
    """A worker's progress: `put(seconds)` to the parent; stops the shard once asked to
    (in case the parent's SIGTERM to this worker went astray)."""

    def __init__(self, progress: Any, stop: Any) -> None:
        self.progress, self.stop = progress, stop

    def put(self, seconds: float) -> None:
        self.progress.put(seconds)
        if self.stop.is_set():
            raise Terminated("the recording was stopped")


_worker: dict[str, Any] = {}  # the worker process's progress sink and state


def _on_sigterm(signum: int, frame: Any) -> None:
    if _worker.get("running"):
        raise_signal(signum, frame)  # the shard's bag closes on the way out
    else:
        os._exit(128 + signum)  # idle: nothing to close


def _init_worker(progress: Any, stop: Any, parent: int) -> None:
    """Set up a shard worker: dies with its parent, SIGTERM closes the bag, Ctrl-C to the parent."""
    die_with_parent(parent)  # the parent's death sends this process SIGTERM
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent stops the workers (`stop`)
    signal.signal(signal.SIGTERM, _on_sigterm)
    progress.cancel_join_thread()  # never block at exit on progress nobody reads
    progress.put(("pid", os.getpid()))
    _worker.update(progress=_WorkerProgress(progress, stop), stop=stop, parent=parent)


def _worker_shard(scene: SceneSettings, record: RecordSettings, index: int, path: Path) -> Any:
    """`record_shard` in a worker process, unless the recording was stopped meanwhile."""
    if _worker["stop"].is_set():
        raise Terminated("the recording was stopped before this shard began")
    _worker["running"] = True
    try:
        return record_shard(scene, record, index, path, _worker["progress"])
    except KeyboardInterrupt:  # stopped: the bag is closed; nothing more to do or report
        os._exit(128 + signal.SIGTERM)
    finally:
        _worker["running"] = False


def kept_joint_states(out: Path) -> int:
    """`/joint_states` messages in the bag (or the folder of shard bags) at `out`."""
    bags = [out] if (out / "metadata.yaml").is_file() else sorted(out.glob("shard_*"))
    count = 0
    for bag in bags:
        with Reader(bag) as reader:
            count += sum(c.msgcount for c in reader.connections if c.topic == JOINT_STATES_TOPIC)
    return count


class _BarQueue:
    """`put(seconds)` straight into a tqdm bar (the single-process case)."""

    def __init__(self, bar: tqdm) -> None:
        self.bar = bar

    def put(self, seconds: float) -> None:
        self.bar.update(seconds)


def _drain(progress: Any, bar: tqdm, pids: set[int], timeout: float) -> None:
    """Move every report waiting in `progress` into the bar (seconds) or `pids` (a worker's)."""
    try:
        report = progress.get(timeout=timeout) if timeout else progress.get_nowait()
        while True:
            if isinstance(report, tuple):
                pids.add(report[1])
            else:
                bar.update(report)
            report = progress.get_nowait()
    except queue.Empty:
        pass
