"""BagSink: the joint states of an operator update, written at its end, are the loop's
periods; a loop stopped within an update keeps every period it ran."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from itcm.bags import JOINT_STATES_TOPIC, MASTER_POSE_TOPIC
from sim.master import MasterDevice, MasterSettings
from sim.physics import Physics
from sim.scene import SceneSettings
from sim.sinks import BagSink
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
