"""itcm.scenario: every table of a scenario file, and the bad values of issue 7 as exit 2."""

from __future__ import annotations

import math
import re
import shutil

import numpy as np
import pytest

from itcm.build_settings import BuildSettings
from itcm.cli import main
from itcm.errors import InvalidSetting
from itcm.mapfile import save_map
from itcm.recording import JointNames
from itcm.robot import RobotSettings, TiagoKinematics
from itcm.scenario import (
    load_build,
    load_joint_names,
    load_robot,
    load_task_settings,
    robot_table,
    table,
)
from itcm.transforms import pose_xy_yaw
from sim.commands.record import record_settings
from sim.commands.scene import scene_settings
from tests.maps import level_map, ring_cells
from tests.paths import SCENARIOS

PICK_AND_PLACE = (SCENARIOS / "pick_and_place.toml").read_text()
TABLE_AWARE = (SCENARIOS / "pick_and_place_table_aware.toml").read_text()


def _files(folder):
    """Every file under `folder` and its bytes."""
    return {p: p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture
def ring(tmp_path):
    cells, r, _ = ring_cells()
    path = tmp_path / "ring.npz"
    save_map(level_map(cells, 1.0 - (r - 0.45), 0.1, TiagoKinematics().model_hash), path)
    return path


def test_loader_reads_only_the_task_table(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(
        "[scene]\nwhatever = 1\n[record]\nminutes = 3\n"
        '[task]\nkind = "linear"\nheight = 0.45\ngrasp_yaws_deg = [0]\n'
        "[task.linear]\ndistance = 0.2\nsamples = 3\n[task.world]\nx = 1.0\nyaw_deg = 90\n"
    )
    s = load_task_settings(f)
    assert s.kind == "linear" and s.height == 0.45 and s.linear.distance == 0.2
    np.testing.assert_allclose(s.world.matrix(), pose_xy_yaw(1.0, 0.0, math.pi / 2))
    f.write_text("[task]\nhieght = 0.4\n")
    with pytest.raises(InvalidSetting, match="hieght"):
        load_task_settings(f)
    f.write_text("[scene]\nx = 1\n")
    with pytest.raises(InvalidSetting, match=r"no \[task\] table"):
        load_task_settings(f)


@pytest.mark.parametrize("path", sorted(SCENARIOS.glob("*.toml")), ids=lambda p: p.name)
def test_every_shipped_scenario_reads(path):
    assert isinstance(load_build(path), BuildSettings)
    assert isinstance(load_robot(path), RobotSettings)
    assert load_joint_names(path) == JointNames()
    if "[task]" in path.read_text():
        load_task_settings(path)
    scene_settings(str(path))
    record_settings(str(path))


def test_robot_joints_table_is_a_name_map_apart_from_the_robot(tmp_path):
    f = tmp_path / "tiago++.toml"
    lines = [f'arm_{i}_joint = "arm_left_{i}_joint"' for i in range(1, 8)]
    f.write_text("[robot]\ntcp_offset = 0.13\n[robot.joints]\n" + "\n".join(lines) + "\n")
    assert load_robot(f) == RobotSettings(tcp_offset=0.13)
    assert robot_table(f) == {"tcp_offset": 0.13}
    joints = load_joint_names(f)
    assert joints.arm_3_joint == "arm_left_3_joint"
    assert joints.torso_lift_joint == "torso_lift_joint"
    assert scene_settings(str(f)).robot == RobotSettings(tcp_offset=0.13)
    f.write_text('[robot.joints]\narm_1_joint = "a"\narm_2_joint = "a"\n')
    with pytest.raises(InvalidSetting, match=r"\['a'\] are given for more than one joint"):
        load_joint_names(f)
    f.write_text('[robot.joints]\narm_8_joint = "a"\n')
    with pytest.raises(InvalidSetting, match=r"\[robot\.joints\]: unknown setting.*arm_8_joint"):
        load_joint_names(f)


@pytest.mark.parametrize(
    ("text", "name", "message"),
    [
        ("task = 3\n", "task", r"\[task\] must be a table, got 3"),
        ("record = 5\n", "record", r"\[record\] must be a table, got 5"),
        ("[record]\nsweep = 2\n", "record.sweep", r"\[record\.sweep\] must be a table, got 2"),
        ('robot = "tiago"\n', "robot", r"\[robot\] must be a table, got 'tiago'"),
    ],
)
def test_a_scalar_where_a_table_belongs_is_refused(tmp_path, text, name, message):
    f = tmp_path / "s.toml"
    f.write_text(text)
    with pytest.raises(InvalidSetting, match=r"s\.toml: " + message):
        table(f, name)


# Issue 7, cases 5 and 6: each input, the command, the words of its message.
PLAN_CASES = [
    ("top = 0.37", "top = nan", r"\[task\]\.keep_out\[0\]\.top: must be a number, got nan"),
    ("pick_xy = [0.0, 0.0]", "pick_xy = [nan, 0]", r"pick_xy\[0\]: must be a number, got nan"),
    ("pick_xy = [0.0, 0.0]", "pick_xy = [inf, 0]", r"pick_xy\[0\]: must be finite, got inf"),
    ("pick_xy = [0.0, 0.0]", "pick_xy = [1e308, 0]", r"pick_xy\[0\]: 1e\+308 is out of range"),
    ("grasp_yaws_deg = [0.0, 90.0, -90.0]", "grasp_yaws_deg = [nan]", r"grasp_yaws_deg\[0\]"),
    ("height = 0.41", "height = -inf", r"\[task\]\.height: must be finite, got -inf"),
]


@pytest.mark.parametrize(("old", "new", "message"), PLAN_CASES, ids=[c[1] for c in PLAN_CASES])
def test_plan_refuses_bad_numbers_and_writes_nothing(tmp_path, ring, capsys, old, new, message):
    scenario = tmp_path / "bad.toml"
    text = PICK_AND_PLACE if old in PICK_AND_PLACE else TABLE_AWARE
    assert old in text
    scenario.write_text(text.replace(old, new, 1))
    before = _files(tmp_path)
    assert main(["plan", str(scenario), "--map", str(ring)]) == 2
    err = capsys.readouterr().err
    assert "itcm plan: error: " in err and "bad.toml" in err and "Traceback" not in err
    assert re.search(message, err), err
    assert _files(tmp_path) == before  # nothing written, nothing changed


def test_a_task_table_given_as_a_number_exits_2(tmp_path, ring, capsys):
    scenario = tmp_path / "task3.toml"
    scenario.write_text("task = 3\n")
    before = _files(tmp_path)
    assert main(["plan", str(scenario), "--map", str(ring)]) == 2
    assert "task3.toml: [task] must be a table, got 3" in capsys.readouterr().err
    assert _files(tmp_path) == before


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--minutes", "inf"], "argument --minutes: must be a finite number"),
        (["--minutes", "nan"], "argument --minutes: must be a finite number"),
        (["--minutes", "0"], "argument --minutes: must be > 0, got '0'"),
        (["--workers", "-1", "--shards", "2"], "argument --workers: must be ≥ 0, got '-1'"),
        (["--shards", "0"], "argument --shards: must be ≥ 1, got '0'"),
        (["--seed", "-5"], "argument --seed: must be ≥ 0, got '-5'"),
        (["--seed", "1.5"], "argument --seed: expected a whole number, got '1.5'"),
    ],
)
def test_record_flags_are_checked_before_anything_runs(tmp_path, capsys, argv, message):
    with pytest.raises(SystemExit) as done:
        main(["record", "--out", str(tmp_path / "bag"), *argv])
    assert done.value.code == 2
    assert message in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("record = 5\n", r"\[record\] must be a table, got 5"),
        ("[record]\nminutes = inf\n", r"\[record\]\.minutes: must be finite, got inf"),
        ("[record]\nworkers = -1\nshards = 2\n", r"record workers must be ≥ 0"),
        ("[record.sweep]\nseed = -5\n", r"\[record\]\.sweep: sweep seed must be ≥ 0"),
        ("[record.master]\nfilter_height = nan\n", r"master\.filter_height: must be a number"),
    ],
)
def test_record_scenario_values_exit_2(tmp_path, capsys, text, message):
    scenario = tmp_path / "r.toml"
    scenario.write_text(text)
    before = _files(tmp_path)
    assert main(["record", str(scenario), "--out", str(tmp_path / "bag")]) == 2
    err = capsys.readouterr().err
    assert "itcm record: error: " in err and "r.toml" in err
    assert re.search(message, err), err
    assert _files(tmp_path) == before


def test_scene_base_pose_with_a_string_exits_2(tmp_path, capsys):
    scenario = tmp_path / "s.toml"
    scenario.write_text('[scene]\nbase_pose = [0.0, "a", 0.0]\n')
    assert main(["scene", str(scenario), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "s.toml [scene].base_pose[1]: expected a number, got 'a'" in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[build]\npenalty_k = nan\n", "b.toml [build].penalty_k: must be a number, got nan"),
        ("[build.grid]\nrot_step = 1e-300\n", "grid rot_step must be ≥ 2π/512 rad"),
        ("[build.grid]\nstep = inf\n", "b.toml [build].grid.step: must be finite, got inf"),
        ("build = []\n", "b.toml: [build] must be a table, got []"),
        ("[robot]\njoints = 4\n", "b.toml: [robot.joints] must be a table, got 4"),
        ("[robot]\ntcp_offset = -inf\n", "b.toml [robot].tcp_offset: must be finite"),
    ],
)
def test_build_scenario_values_exit_2(tmp_path, capsys, text, message):
    scenario = tmp_path / "b.toml"
    scenario.write_text(text)
    shutil.copy(SCENARIOS / "pick_and_place.toml", tmp_path / "unrelated.toml")
    before = _files(tmp_path)
    argv = ["build", str(tmp_path / "x.npz"), "--out", str(tmp_path / "m.npz")]
    assert main([*argv, "--scenario", str(scenario)]) == 2
    assert message in capsys.readouterr().err
    assert _files(tmp_path) == before


@pytest.mark.parametrize("limits", [["nan", "0.3"], ["0", "inf"], ["0", "x"]])
def test_plan_lift_limits_must_be_finite(tmp_path, ring, capsys, limits):
    scenario = tmp_path / "pp.toml"
    scenario.write_text(PICK_AND_PLACE)
    with pytest.raises(SystemExit) as done:
        main(["plan", str(scenario), "--map", str(ring), "--lift-limits", *limits])
    assert done.value.code == 2
    assert "argument --lift-limits: " in capsys.readouterr().err
