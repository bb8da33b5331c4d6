"""`itcm trial` from the command line: outputs, refusing to overwrite, bad input."""

from __future__ import annotations

import json

import pytest

from itcm.cli import main

SCENARIO = """
[task]
kind = "pick_and_place"
[trial]
max_seconds = 1.0
"""


def test_trial_writes_json_and_bag_and_keeps_earlier_output(tmp_path):
    scenario = tmp_path / "s.toml"
    scenario.write_text(SCENARIO)
    out = tmp_path / "t"
    assert main(["trial", str(scenario), "--pose=-1.0,-0.3,30", "--out", str(out)]) == 0
    record = json.loads((out / "trial.json").read_text())
    assert record["pose"] == "-1.0,-0.3,30" and record["pose_world"]["yaw_deg"] == pytest.approx(
        30.0
    )
    assert record["success"] is False and record["failure"] == "time limit 1 s"
    assert (out / "bag" / "metadata.yaml").is_file()
    assert main(["trial", str(scenario), "--out", str(out)]) == 2  # exists
    assert main(["trial", str(scenario), "--out", str(out), "--overwrite"]) == 0
    assert json.loads((out / "trial.json").read_text())["pose"] == "expert"
    other = tmp_path / "other"
    other.mkdir()
    (other / "mine.txt").write_text("keep")
    assert main(["trial", str(scenario), "--out", str(other), "--overwrite"]) == 2
    assert (other / "mine.txt").read_text() == "keep"


def test_bad_input_is_exit_2(tmp_path):
    scenario = tmp_path / "s.toml"
    scenario.write_text(SCENARIO)
    out = str(tmp_path / "t")
    assert main(["trial", str(scenario), "--pose", "nowhere", "--out", out]) == 2
    assert main(["trial", str(scenario), "--pose", "itcm-high", "--out", out]) == 2  # no --map
    assert main(["trial", str(scenario), "--pose", "nan,0,0", "--out", out]) == 2
    bad = tmp_path / "bad.toml"
    bad.write_text(SCENARIO + "[operator]\nupdate_hz = 'fast'\n")
    assert main(["trial", str(bad), "--out", out]) == 2
