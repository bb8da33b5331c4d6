"""The experimenter's verdict on a trial (`sim.operator.trial.verdict`), and a trial
with the master's indexing clutch."""

import dataclasses

import numpy as np
import pytest

from itcm.metrics import read_master
from itcm.taskmap import BasePose
from sim.operator.trial import TRIAL_MASTER, TrialScenario, TrialSettings, run_trial, verdict
from sim.scene import SceneSettings, base_pose_from_task

S = TrialSettings()


def test_a_placed_cup_and_a_retreat_is_a_success_timed_from_coupling():
    assert verdict(S, None, True, 0.01, 41.5, 1.25) == (None, pytest.approx(40.25))


def test_a_release_without_the_retreat_has_no_tct_and_fails():
    failure, tct = verdict(S, None, True, 0.01, None, 1.25)
    assert tct is None and failure == f"no retreat to {S.retreat_distance:.2f} m from the place"


@pytest.mark.parametrize(("upright", "distance"), [(False, 0.0), (True, S.circle_radius + 1e-3)])
def test_a_cup_fallen_or_outside_the_circle_fails(upright, distance):
    assert verdict(S, None, upright, distance, 41.5, 1.25) == (
        "cup outside the place circle",
        None,
    )


def test_an_earlier_failure_is_kept():
    assert verdict(S, "cup fell", True, 0.0, 41.5, 1.25) == ("cup fell", None)


class _Goals:
    """A watcher keeping the commanded goal's position and the coupling button per period."""

    def __init__(self) -> None:
        self.goal: list[np.ndarray] = []
        self.coupled: list[bool] = []

    def period(self, loop) -> None:
        self.goal.append(loop.goal[:3, 3].copy())
        self.coupled.append(bool(loop.period_pen.coupled[0]))

    def close(self) -> None:
        return None


def test_a_trial_with_indexing_clutches_and_its_bag_shows_each(tmp_path):
    """From the Expert pose with the pen at scale 6 (its 6-cm usable depth spans 0.36 m
    at the slave, the cup's pre-grasp beyond it) and indexing on, the operator clutches
    on its way to the pre-grasp (seed 3: released at 12.2 s, pressed at 14.7 s): the bag's
    `/master/buttons` releases the coupling button once per clutch and presses it once
    more (the first coupling), and the commanded goal never jumps after coupling."""
    expert = BasePose(*base_pose_from_task(SceneSettings().expert_task), 0.03, 0.0)
    scenario = dataclasses.replace(
        TrialScenario(),
        master=dataclasses.replace(TRIAL_MASTER, scale=6.0, indexing=True),
        trial=TrialSettings(max_seconds=15.0),
    )
    watch = _Goals()
    record = run_trial(scenario, expert, 0, 1, 3, tmp_path / "bag", watchers=[watch])
    assert record["clutches"] >= 1 and record["edge_hits"] >= record["clutches"]
    coupled = read_master(tmp_path / "bag").coupled.astype(int)
    toggles = np.diff(coupled)
    assert (toggles == -1).sum() == record["clutches"]
    assert (toggles == 1).sum() == record["clutches"] + 1
    goal, on = np.array(watch.goal), np.array(watch.coupled)
    first = int(np.argmax(on))
    step = np.linalg.norm(np.diff(goal[first:], axis=0), axis=1)
    assert step.max() < 0.01  # the operator's 0.45 m/s × a 20-ms period, and some noise
    static = dataclasses.replace(
        scenario, master=TRIAL_MASTER, trial=TrialSettings(max_seconds=0.5)
    )
    assert "clutches" not in run_trial(static, expert)  # the record as before indexing
