"""Evaluating a policy (sim/envs/evaluation.py) and `itcm evaluate` (sim/commands/evaluate.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from itcm.cli import main
from itcm.errors import InvalidSetting
from itcm.metrics import MasterSignals, trial_metrics
from sim.envs import PickPlaceEnv
from sim.envs.evaluation import load_policy, run_episode, summary

SCENARIO = """
[task]
kind = "pick_and_place"
[trial]
max_seconds = 0.2
"""


class _Sway:
    """Couples and sways the pen along y for `steps` steps, then says it is finished."""

    def __init__(self, steps: int) -> None:
        self.k, self.steps = 0, steps

    def __call__(self, observation):
        self.k += 1
        a = np.zeros(8, np.float32)
        a[1] = 0.5 if (self.k // 10) % 2 == 0 else -0.5
        a[6], a[7] = -1.0, 1.0
        return a

    @property
    def finished(self) -> bool:
        return self.k >= self.steps


def sway_policy(env, seed):
    return _Sway(40 + seed)


def still_policy(env, seed):
    return lambda observation: np.zeros(8, np.float32)


def test_episode_metrics_are_those_of_the_pen_it_logged():
    env = PickPlaceEnv()
    episode = run_episode(env, sway_policy, 2)
    assert episode.steps == 42 and episode.failure == "policy finished" and not episode.success
    dt = env.loop.dt
    # the pen: 0.5 × pen_step per step along y, turning every 10 steps
    k = np.arange(42)
    y = np.concatenate([[0.0], np.cumsum(np.where((k[1:] // 10) % 2 == 0, 1, -1))])
    y = y * 0.5 * env.settings.pen_step
    pen = np.zeros((42, 3))
    pen[:, 1] = y
    master = MasterSignals(k * dt, pen, np.zeros((42, 3)), np.ones(42, bool), np.zeros(42, bool), 0)
    expected = trial_metrics(master)
    assert episode.metrics["cst"] == pytest.approx(expected.cst)
    assert episode.metrics["cst"] == pytest.approx(np.abs(np.diff(y)).sum(), rel=1e-6)
    assert episode.metrics["failure"] == "never closed" and episode.metrics["tct"] is None
    env.close()


def test_summary_counts_successes_and_failures():
    from sim.envs.evaluation import Episode

    eps = [
        Episode(0, True, True, "", 10, 0.2, {"tct": 2.0, "csa": 1.0, "cst": 0.5, "sal": -3.0}),
        Episode(1, True, True, "", 10, 0.2, {"tct": 4.0, "csa": 3.0, "cst": 0.7, "sal": -5.0}),
        Episode(2, False, False, "cup fell", 10, 0.2, None),
    ]
    s = summary(eps)
    assert s["success_rate"] == pytest.approx(2 / 3) and s["failures"] == {"cup fell": 1}
    assert s["placed_rate"] == pytest.approx(2 / 3)
    assert s["tct"] == {"mean": 3.0, "sd": pytest.approx(np.sqrt(2.0))}


def test_load_policy_refuses_bad_specs():
    assert load_policy("tests.test_envs_evaluation:still_policy") is still_policy
    for bad in ("no_colon", "nonexistent_module_xyz:f", "tests.test_envs_evaluation:missing"):
        with pytest.raises(InvalidSetting):
            load_policy(bad)


def test_evaluate_command_writes_summary_and_keeps_earlier_output(tmp_path, capsys):
    scenario = tmp_path / "s.toml"
    scenario.write_text(SCENARIO)
    out = tmp_path / "eval.json"
    args = ["evaluate", "tests.test_envs_evaluation:still_policy", "--episodes", "2"]
    args += ["--scenario", str(scenario), "--out", str(out)]
    assert main(args) == 0
    assert json.loads(capsys.readouterr().out)["successes"] == 0
    result = json.loads(out.read_text())
    assert result["episodes"] == 2 and result["success_rate"] == 0.0
    assert result["failures"] == {"time limit": 2}
    assert [e["steps"] for e in result["episode_list"]] == [10, 10]  # 0.2 s at 50 Hz
    assert main(args) == 2  # exists
    assert main([*args, "--overwrite"]) == 0
    other = tmp_path / "other.json"
    other.write_text("{}")
    assert main([*args[:-1], str(other), "--overwrite"]) == 2
    assert main(["evaluate", "nocolon", "--scenario", str(scenario)]) == 2
