"""`itcm metrics BAG`: JSON of a trial's metrics; bad input exits 2 with a message."""

from __future__ import annotations

import json

import pytest

from itcm.cli import main
from tests.trial_bags import trial_bag


def test_metrics_prints_the_bags_metrics_as_json(tmp_path, capsys, kin):
    place = trial_bag(tmp_path / "trial", kin)
    assert main(["metrics", str(tmp_path / "trial"), "--place", *map(str, place)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["tct"] == pytest.approx(6.0, abs=1e-6)
    assert out["gripper_actions"] == 2 and out["failure"] == ""
    assert main(["metrics", str(tmp_path / "trial")]) == 0
    assert json.loads(capsys.readouterr().out)["tct"] is None


def test_metrics_reads_the_scenarios_metrics_table(tmp_path, capsys, kin):
    place = trial_bag(tmp_path / "trial", kin)
    (tmp_path / "s.toml").write_text("[metrics]\nretreat_distance = 0.2\n")
    argv = ["metrics", str(tmp_path / "trial"), "--place", *map(str, place)]
    assert main([*argv, "--scenario", str(tmp_path / "s.toml")]) == 0
    assert json.loads(capsys.readouterr().out)["tct"] == pytest.approx(5.0, abs=1e-6)
    (tmp_path / "s.toml").write_text("[metrics]\nrate = 10\n")
    assert main([*argv, "--scenario", str(tmp_path / "s.toml")]) == 2
    assert "unknown setting" in capsys.readouterr().err


def test_metrics_of_a_missing_bag_exits_2(tmp_path, capsys):
    assert main(["metrics", str(tmp_path / "none")]) == 2
    assert "bag not found" in capsys.readouterr().err
