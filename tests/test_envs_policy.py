"""OperatorPolicy (sim/envs/policy.py): the simulated participant drives the
environment as it drives `itcm trial`'s loop."""

from __future__ import annotations

import numpy as np
import pytest

from itcm.errors import InvalidSetting
from sim.envs import EnvSettings, OperatorPolicy, PickPlaceEnv
from sim.master import MasterDevice
from sim.operator.human import HumanOperator
from sim.operator.participant import draw_participant
from sim.operator.trial import SegmentationLoop, scene_knowledge
from sim.physics import Physics
from sim.slave import Slave
from sim.teleop import LoopSettings

SECONDS = 2.5  # raises the pen, couples at ~1.6 s and starts its first move after


def test_policy_reproduces_the_trial_loop_of_the_same_participant():
    env = PickPlaceEnv(settings=EnvSettings(cup_jitter=0.0))
    obs, _ = env.reset(seed=0)
    policy = OperatorPolicy(env, seed=4)
    steps = round(SECONDS * env.scenario.controller.rate_hz)
    for _ in range(steps):
        obs, *_ = env.step(policy(obs))
    assert policy.clipped == 0 and policy.operator.outcome.submovements >= 1

    sc = env.scenario
    physics = Physics(env.physics.settings)
    s = sc.scene
    mid = [(s.pick_xy[0] + s.place_xy[0]) / 2, (s.pick_xy[1] + s.place_xy[1]) / 2]
    physics.look_at(np.array([*mid, s.table.height]))
    human = HumanOperator(
        sc.operator,
        draw_participant(sc.operator.participants, 0, 4),
        1,
        sc.master,
        scene_knowledge(physics.model),
        (4, 0, 1),
    )
    slave = Slave(physics, sc.controller)
    loop = SegmentationLoop(human, MasterDevice(sc.master), slave, (), LoopSettings(True))
    loop.run(SECONDS)
    np.testing.assert_allclose(obs["joint_pos"], physics.joint_positions(), atol=1e-6)
    assert human.outcome.events == policy.operator.outcome.events
    physics.close()
    env.close()


def test_policy_needs_a_reset_pen_controlled_env():
    env = PickPlaceEnv(control="goal")
    env.reset(seed=0)
    with pytest.raises(InvalidSetting, match="pen control"):
        OperatorPolicy(env)
    env.close()
    with pytest.raises(InvalidSetting, match="reset"):
        OperatorPolicy(PickPlaceEnv())
