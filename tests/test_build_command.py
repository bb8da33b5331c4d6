"""`itcm build` and `itcm export`: files written only on success, and what they hold."""

from __future__ import annotations

import re
import subprocess
import sys

import numpy as np
import pytest
from rosbags.rosbag2 import Writer as Ros2Writer
from rosbags.typesys import Stores, get_typestore

from itcm.bags import BagWriter
from itcm.build_settings import BuildSettings
from itcm.builder import build_map
from itcm.cli import main
from itcm.commands.build import build_and_write
from itcm.errors import InvalidRecording, InvalidSetting
from itcm.mapfile import load_map
from itcm.robot import ARM_JOINTS, LIFT_JOINT, TCP_FRAME, RobotSettings
from itcm.scenario import load_build, load_robot
from tests.paths import ROOT

JS = "sensor_msgs/msg/JointState"


def _samples(kin, rng, n, height=0.41, lift=0.10):
    """n random arm samples at one lift [m] whose TCP is within 2 cm of height [m]."""
    q = rng.uniform(kin.arm_lower, kin.arm_upper, (40 * n, 7))
    ok = np.abs(kin.fk(TCP_FRAME, q, lift)[:, 2, 3] - height) <= 0.02
    assert ok.sum() >= n
    return q[ok][:n], np.full(n, lift) + rng.uniform(-0.001, 0.001, n)


def _write_npz(path, q, lift):
    names = np.array([*ARM_JOINTS, LIFT_JOINT, "head_1_joint"])
    positions = np.concatenate([q, lift[:, None], np.zeros((len(q), 1))], axis=1)
    stamps = np.arange(len(q), dtype=np.int64) * 20_000_000
    np.savez(path, names=names, positions=positions, stamps=stamps)


def test_a_bad_recording_writes_nothing(kin, rng, tmp_path):
    q, lift = _samples(kin, rng, 100)
    nan = q.copy()
    nan[3, 0] = np.nan
    out_of_limits = q.copy()
    out_of_limits[5, 6] = kin.arm_lower[6] - 0.1
    q_high, lift_high = _samples(kin, rng, 100, height=1.0, lift=0.3)
    for arm, lf in (
        (nan, lift),
        (out_of_limits, lift),
        (np.zeros((0, 7)), np.zeros(0)),
        (q_high, lift_high),
    ):
        with pytest.raises(InvalidRecording):
            build_and_write(
                arm,
                lf,
                kin,
                BuildSettings(),
                tmp_path / "m.npz",
                png=tmp_path / "m.png",
                text=tmp_path / "m.txt",
            )
        assert list(tmp_path.iterdir()) == []


def test_build_command_writes_the_map_png_and_text(kin, rng, tmp_path, capsys):
    q, lift = _samples(kin, rng, 2000)
    bags = [tmp_path / "a.npz", tmp_path / "b.npz"]
    _write_npz(bags[0], q[:1200], lift[:1200])
    _write_npz(bags[1], q[1200:], lift[1200:])
    out, png, text = tmp_path / "out" / "map.npz", tmp_path / "map.png", tmp_path / "map.txt"
    argv = ["build", *map(str, bags), "--out", str(out), "--png", str(png), "--text", str(text)]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "samples read 2000, in the height band 2000" in printed
    m = load_map(out, robot_hash=kin.model_hash)
    ref = float(np.median(lift[:1200]))  # the lower of the two files' median lifts
    ref = min(ref, float(np.median(lift[1200:])))
    expected = build_map(q, lift, kin, BuildSettings(), reference_lift=ref)
    np.testing.assert_array_equal(m.cells, expected.cells)
    np.testing.assert_array_equal(m.score, expected.score)
    assert m.meta.sources == tuple(map(str, bags))
    assert f"cells {len(m)}" in printed
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(text.read_text().splitlines()) == len(m)
    scores = np.loadtxt(text)[:, 0]
    np.testing.assert_array_equal(scores, m.score)

    export_text, slices = tmp_path / "again.txt", tmp_path / "slices.png"
    assert main(["export", str(out), "--text", str(export_text), "--slices", str(slices)]) == 0
    assert export_text.read_text() == text.read_text()
    assert slices.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_build_keeps_recordings_at_two_lifts_apart_and_reports_each(kin, rng, tmp_path, capsys):
    q_low, lift_low = _samples(kin, rng, 400, lift=0.03)
    q_high, lift_high = _samples(kin, rng, 400, lift=0.13)
    low, high = tmp_path / "low.npz", tmp_path / "high.npz"
    _write_npz(low, q_low, lift_low)
    _write_npz(high, q_high, lift_high)
    out = tmp_path / "map.npz"
    assert main(["build", str(high), str(low), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert f"{high}: 400 samples at lift 0.130 m" in err and "layer +2" in err
    assert f"{low}: 400 samples at lift 0.030 m" in err and "layer +0" in err
    m = load_map(out)
    assert m.meta.lift == pytest.approx(np.median(lift_low))
    level = (m.cells[:, 3] == 0) & (m.cells[:, 4] == 0)
    assert set(np.unique(m.cells[level, 2])) <= {-1, 0, 1, 2, 3}
    # Lifts 7 cm apart would share a layer: refused, naming both files.
    q_mid, lift_mid = _samples(kin, rng, 100, lift=0.10)
    mid = tmp_path / "mid.npz"
    _write_npz(mid, q_mid, lift_mid)
    assert main(["build", str(low), str(mid), "--out", str(tmp_path / "mixed.npz")]) == 2
    err = capsys.readouterr().err
    assert re.search(
        rf"{re.escape(str(mid))} at lift 0\.099\d m and {re.escape(str(low))}", err
    ) or (re.search(rf"{re.escape(str(mid))} at lift 0\.100\d m and {re.escape(str(low))}", err))
    assert not (tmp_path / "mixed.npz").exists()


def test_build_command_reads_the_scenario_and_reports_errors(kin, rng, tmp_path, capsys):
    q, lift = _samples(kin, rng, 300, height=0.6)
    bag = tmp_path / "high.npz"
    _write_npz(bag, q, lift)
    out = tmp_path / "map.npz"
    assert main(["build", str(bag), "--out", str(out)]) == 2
    assert "no sample has its TCP within 0.41 ± 0.025 m" in capsys.readouterr().err
    assert not out.exists()
    scenario = tmp_path / "task.toml"
    scenario.write_text("[build]\nreference_height = 0.6\n[build.grid]\nstep = 0.1\n")
    assert main(["build", str(bag), "--out", str(out), "--scenario", str(scenario)]) == 0
    m = load_map(out)
    assert m.meta.reference_height == 0.6 and m.grid.step == 0.1 and m.grid.z_origin == -0.6
    assert m.meta.settings["grid"]["step"] == 0.1


def test_scenario_errors_are_clear(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[build]\nreference_hieght = 0.6\n")
    with pytest.raises(InvalidSetting, match=r"bad\.toml \[build\]: unknown setting"):
        load_build(bad)
    assert load_build(None) == BuildSettings() and load_robot(None) == RobotSettings()
    assert main(["export", str(tmp_path / "none.npz")]) == 2


def _files(folder):
    return {p: p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_an_out_of_limit_sample_names_its_file(kin, rng, tmp_path, capsys):
    q, lift = _samples(kin, rng, 60)
    bad = q[30:].copy()
    bad[4, 3] = kin.arm_upper[3] + 0.2
    _write_npz(tmp_path / "a.npz", q[:30], lift[:30])
    _write_npz(tmp_path / "b.npz", bad, lift[30:])
    before = _files(tmp_path)
    argv = ["build", str(tmp_path / "a.npz"), str(tmp_path / "b.npz"), "--out", "m.npz"]
    assert main([*argv[:-1], str(tmp_path / "m.npz")]) == 2
    err = capsys.readouterr().err
    assert f"{tmp_path / 'b.npz'}: arm_4_joint = {bad[4, 3]:.6g} at sample 4 is outside" in err
    assert _files(tmp_path) == before


def test_build_reads_another_topic_and_joint_names(kin, rng, tmp_path, capsys):
    """A TIAGo++-like bag: /robot/joint_states with arm_left_N_joint names."""
    q, lift = _samples(kin, rng, 400)
    names = [LIFT_JOINT, *(f"arm_left_{i}_joint" for i in range(1, 8))]
    bag = tmp_path / "tiago++"
    ts = get_typestore(Stores.ROS2_HUMBLE)
    with Ros2Writer(bag, version=9) as writer:
        conn = writer.add_connection("/robot/joint_states", JS, typestore=ts)
        for k, row in enumerate(np.concatenate([lift[:, None], q], axis=1)):
            sec, nanosec = divmod(1_000_000_000 + k * 20_000_000, 1_000_000_000)
            stamp = ts.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)
            msg = ts.types[JS](
                header=ts.types["std_msgs/msg/Header"](stamp=stamp, frame_id=""),
                name=names,
                position=row,
                velocity=np.zeros(0),
                effort=np.zeros(0),
            )
            writer.write(conn, 1_000_000_000 + k * 20_000_000, ts.serialize_cdr(msg, JS))
    out = tmp_path / "m.npz"
    assert main(["build", str(bag), "--out", str(out)]) == 2
    assert "no topic '/joint_states'" in capsys.readouterr().err
    argv = ["build", str(bag), "--out", str(out), "--topic", "/robot/joint_states"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "lacks the arm joints" in err and "[robot.joints]" in err and not out.exists()
    scenario = tmp_path / "tiago++.toml"
    mapping = "\n".join(f'arm_{i}_joint = "arm_left_{i}_joint"' for i in range(1, 8))
    scenario.write_text(f"[robot.joints]\n{mapping}\n")
    assert main([*argv, "--scenario", str(scenario)]) == 0
    expected = build_map(q, lift, kin, BuildSettings())
    m = load_map(out)
    np.testing.assert_array_equal(m.cells, expected.cells)
    np.testing.assert_array_equal(m.score, expected.score)


def test_a_build_from_sqlite_bags_imports_no_plotting_scipy_or_rosbags(kin, rng, tmp_path):
    """`itcm build` without pictures, in a fresh process: matplotlib, scipy, pandas and
    rosbags (most of the start-up time before) are not imported; the map is the same."""
    q, lift = _samples(kin, rng, 200)
    bag = tmp_path / "run"
    with BagWriter(bag, [*ARM_JOINTS, LIFT_JOINT]) as writer:
        for k, row in enumerate(np.concatenate([q, lift[:, None]], axis=1)):
            writer.write_joint_state(1_000_000_000 + k * 20_000_000, row)
    out = tmp_path / "m.npz"
    script = (
        "import sys\nfrom itcm.cli import main\n"
        f"assert main(['build', {str(bag)!r}, '--out', {str(out)!r}]) == 0\n"
        "heavy = ('matplotlib', 'scipy', 'pandas', 'rosbags')\n"
        "print(sorted(m for m in heavy if m in sys.modules))\n"
    )
    run = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True, cwd=ROOT
    )
    assert run.stdout.strip().splitlines()[-1] == "[]"
    np.testing.assert_array_equal(load_map(out).cells, build_map(q, lift, kin).cells)
