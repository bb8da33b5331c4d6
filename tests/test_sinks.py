"""BagSink: the joint states of an operator update, written at its end, are the loop's
periods; a loop stopped within an update keeps every period it ran. MetricsSink: its
figures are numpy's norms, bit for bit."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from itcm.bags import JOINT_STATES_TOPIC, MASTER_POSE_TOPIC
from sim.master import MasterDevice, MasterSettings
from sim.physics import Physics
from sim.scene import SceneSettings
from sim.sinks import BagSink, MetricsSink
from sim.slave import Slave
from sim.sweep import Sweep, SweepOperator, SweepSettings
from sim.teleop import TeleopLoop

FREE = SceneSettings(furniture=False, base_pose=(0.0, 0.0, 0.0))
RANDOM = SweepSettings(strategy="random", seed=3, grab=0.0)


class StopAt:
    """A sink that keeps each period's stamp and joints and interrupts after `periods`."""

    def __init__(self, periods: int) -> None:
        self.stop, self.seen = periods, []

    def period(self, loop: TeleopLoop) -> None:
        self.seen.append((loop.stamp_ns, loop.physics.joint_positions()))
        if loop.periods == self.stop:
            raise KeyboardInterrupt

    def close(self) -> None:
        """Nothing to release."""


def _joint_states(path: Path) -> tuple[list[int], np.ndarray, list[str]]:
    with AnyReader([path]) as reader:
        conns = [c for c in reader.connections if c.topic == JOINT_STATES_TOPIC]
        msgs = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(conns)]
        topics = sorted(reader.topics)
    stamps = [m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m in msgs]
    return stamps, np.stack([m.position for m in msgs]), topics


@pytest.mark.parametrize("stop", [10, 27])  # at an update's end, and within one
def test_a_stopped_loop_keeps_every_period_it_ran(tmp_path: Path, stop: int) -> None:
    physics = Physics(FREE)
    master = MasterSettings()
    operator = SweepOperator(Sweep(master, RANDOM, 60.0).session(0.0), 60.0)
    bag, watch = BagSink(tmp_path / "bag", 50.0), StopAt(stop)
    loop = TeleopLoop(operator, MasterDevice(master), Slave(physics), [bag, watch])
    assert loop.periods_per_update == 10
    with pytest.raises(KeyboardInterrupt), loop:
        loop.run(2.0)
    physics.close()
    stamps, q, topics = _joint_states(tmp_path / "bag")
    assert bag.joint_states == len(stamps) == stop
    assert stamps == [s for s, _ in watch.seen]
    np.testing.assert_array_equal(q, np.stack([qk for _, qk in watch.seen]))
    assert np.ptp(q, axis=0).max() > 0.001  # the arm moved: each period its own joints
    assert MASTER_POSE_TOPIC in topics  # the pen of each whole update


def test_metrics_sink_gives_numpy_norms_bit_for_bit() -> None:
    """MetricsSink's lengths, tracking error and force against `np.linalg.norm` of each
    vector and of the pen's path (the samples of all periods in one array), summed
    period by period in the same order: equal to the last bit."""
    rng = np.random.default_rng(21)
    periods, n = 200, 20
    pens = rng.normal(scale=0.05, size=(periods, n, 3))
    tcps, goals = np.tile(np.eye(4), (periods, 1, 1)), np.tile(np.eye(4), (periods, 1, 1))
    tcps[:, :3, 3], goals[:, :3, 3] = rng.normal(size=(periods, 3)), rng.normal(size=(periods, 3))
    forces = rng.normal(scale=3.0, size=(periods, 3))
    sink = MetricsSink()
    for k in range(periods):
        loop = SimpleNamespace(
            truth=lambda k=k: SimpleNamespace(T_base_tcp=tcps[k]),
            period_pen=SimpleNamespace(position=pens[k]),
            goal=goals[k],
            force_m=lambda k=k: forces[k],
        )
        sink.period(loop)  # type: ignore[arg-type]
    path = pens.reshape(-1, 3)
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    pen_path = tcp_path = 0.0
    for k in range(periods):  # period k adds the steps into its samples
        pen_path += float(steps[max(k * n - 1, 0) : (k + 1) * n - 1].sum())
        if k:
            tcp_path += float(np.linalg.norm(tcps[k, :3, 3] - tcps[k - 1, :3, 3]))
    errors = [float(np.linalg.norm(goals[k, :3, 3] - tcps[k, :3, 3])) for k in range(periods)]
    assert sink.summary() == {
        "tcp_path_m": tcp_path,
        "pen_path_m": pen_path,
        "tracking_error_m": errors[-1],
        "max_tracking_error_m": max(errors),
        "max_force_n": max(float(np.linalg.norm(f)) for f in forces),
    }
