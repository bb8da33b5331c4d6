"""The simulated operator never reads the truth; its trials repeat exactly."""

from __future__ import annotations

import dataclasses
import filecmp
import json

import numpy as np
import pytest

from itcm.merge import BasePose
from sim.master import MasterDevice
from sim.operator.human import HumanOperator, OperatorSettings
from sim.operator.participant import Participant
from sim.operator.trial import (
    TRIAL_MASTER,
    SegmentationLoop,
    TrialScenario,
    TrialSettings,
    resolve_pose,
    run_trial,
    scene_knowledge,
)
from sim.physics import Physics
from sim.scene import SceneSettings, base_pose_from_task
from sim.slave import Slave
from sim.teleop import LoopSettings, Percept, Truth

EXPERT = BasePose(*base_pose_from_task(SceneSettings().expert_task), 0.03, 0.0)


class _NanTruthLoop(SegmentationLoop):
    """Hands the operator a truth full of NaN."""

    def percept(self) -> Percept:
        p = super().percept()
        nan = Truth(np.full((4, 4), np.nan), np.full((4, 4), np.nan), np.full(17, np.nan))
        return dataclasses.replace(p, truth=nan)


def _drive(loop_class: type, seconds: float) -> list[np.ndarray]:
    physics = Physics(resolve_pose(EXPERT, TrialScenario()))
    physics.look_at(np.array([0.0, -0.075, 0.37]))
    operator = HumanOperator(
        OperatorSettings(), Participant(0), 1, TRIAL_MASTER, scene_knowledge(physics.model), 4
    )
    pens = []
    with loop_class(
        operator, MasterDevice(TRIAL_MASTER), Slave(physics), (), LoopSettings(perception=True)
    ) as loop:
        while loop.time < seconds:
            loop.update()
            pens.append(loop.window_pen.position.copy())
    physics.close()
    return pens


def test_operator_does_not_read_the_truth():
    """A NaN truth changes nothing the operator does (and its pen stays finite)."""
    real, nan = _drive(SegmentationLoop, 3.0), _drive(_NanTruthLoop, 3.0)
    assert all(np.isfinite(p).all() for p in nan)
    assert any(np.abs(p).max() > 1e-3 for p in nan)  # it moved
    for a, b in zip(real, nan, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.fixture(scope="module")
def short():
    return dataclasses.replace(TrialScenario(), trial=TrialSettings(max_seconds=2.0))


def test_same_seed_same_trial(tmp_path, short):
    a = run_trial(short, EXPERT, 1, 1, 5, tmp_path / "a" / "bag")
    b = run_trial(short, EXPERT, 1, 1, 5, tmp_path / "b" / "bag")
    assert json.dumps(a) == json.dumps(b)
    files = sorted(p.name for p in (tmp_path / "a" / "bag").iterdir())
    assert files
    same, differ, errors = filecmp.cmpfiles(
        tmp_path / "a" / "bag", tmp_path / "b" / "bag", files, shallow=False
    )
    assert same == files and not differ and not errors
    c = run_trial(short, EXPERT, 1, 1, 6)
    assert json.dumps(c) != json.dumps(a)  # another seed, another trial
    assert a["failure"] == "time limit 2 s" and a["sim_seconds"] == pytest.approx(2.0)
