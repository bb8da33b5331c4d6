"""The `itcm` command: every subcommand is there, and the simulator's ones run."""

from __future__ import annotations

import imageio.v3 as iio
import pytest

from itcm.cli import build_parser, main
from itcm.recording import load_recording
from sim.commands.record import record_settings
from tests.paths import SCENARIOS


def test_help_lists_every_subcommand(capsys):
    with pytest.raises(SystemExit) as done:
        main(["--help"])
    assert done.value.code == 0
    out = capsys.readouterr().out
    for name in ("scene", "record", "build", "export", "plan", "metrics", "demo"):
        assert name in out
    sub = build_parser()._subparsers._group_actions[0].choices
    for name, parser in sub.items():
        assert parser.format_help().startswith(f"usage: itcm {name}")


def test_record_settings_from_the_scenario_with_overrides():
    s = record_settings(
        str(SCENARIOS / "workspace_sweep.toml"), minutes=2.0, seed=9, no_filter=True
    )
    assert s.minutes == 2.0 and s.shards == 8 and s.sweep.seed == 9
    assert s.master.filter is False and s.master.filter_height == 0.41
    assert record_settings(None).minutes == 1.0


def test_record_then_build_from_the_command_line(tmp_path, capsys):
    bag, map_file = tmp_path / "bag", tmp_path / "m.npz"
    args = ["record", "--minutes", "0.05", "--out", str(bag), "--strategy", "random", "--seed", "4"]
    assert main(args) == 0
    assert '"joint_states": 150' in capsys.readouterr().out
    assert len(load_recording([bag])) == 150
    assert main(["build", str(bag), "--out", str(map_file)]) == 0
    assert map_file.is_file()


def test_scene_renders_pictures_and_mjcf(tmp_path):
    assert main(["scene", "--out", str(tmp_path)]) == 0
    head = iio.imread(tmp_path / "head_camera.png")
    assert head.shape == (480, 640, 3) and head.std() > 10
    assert "<mujoco" in (tmp_path / "scene.xml").read_text()


def test_bad_input_exits_2_with_a_message(tmp_path, capsys):
    assert main(["build", str(tmp_path / "none.bag"), "--out", str(tmp_path / "m.npz")]) == 2
    assert "none.bag" in capsys.readouterr().err
    assert not (tmp_path / "m.npz").exists()
