"""`itcm plan` on a map file written by `itcm.mapfile.save_map`."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from itcm.cli import main
from itcm.grid import Grid
from itcm.map import ItcmMap
from itcm.mapfile import save_map
from itcm.merge import merge_task, plan
from itcm.robot import TiagoKinematics
from itcm.task import load_task_settings
from itcm.transforms import pose_xy_yaw
from tests.maps import level_map, ring_cells
from tests.paths import SCENARIOS

ROBOT_HASH = TiagoKinematics().model_hash

GRID = Grid(step=0.05, rot_step=math.pi / 8, z_origin=-0.41)


def _ring_map(robot_hash: str = ROBOT_HASH) -> ItcmMap:
    """Base poses 0.45–0.70 m from the TCP, facing it within ±45°, best nearest."""
    cells, r, off = ring_cells()
    return level_map(cells, 1.0 - (r - 0.45) * 2 - 0.1 * np.abs(off), 0.2, robot_hash)


def test_plan_prints_and_writes_the_result(tmp_path, capsys):
    itcm = _ring_map()
    save_map(itcm, tmp_path / "ring.npz")
    scenario = tmp_path / "pp.toml"
    scenario.write_text(
        (SCENARIOS / "pick_and_place.toml").read_text().replace("x = 0.0", "x = 1.5", 1)
        + "\n[build]\nanything = 1\n"
    )
    assert main(["plan", str(scenario), "--map", str(tmp_path / "ring.npz")]) == 0
    out = capsys.readouterr().out
    assert "best (world)" in out and "TS-ITCM:" in out and f"map: {len(itcm)} cells" in out
    data = json.loads((tmp_path / "ring.pp.plan.json").read_text())
    assert (tmp_path / "ring.pp.plan.png").stat().st_size > 10_000
    settings = load_task_settings(scenario)
    task, tm = plan(itcm, settings)
    assert data["ts_itcm"]["cells"] == len(tm)
    assert len(tm) < len(merge_task(itcm, task, settings.world.matrix()))  # the table
    assert data["ts_itcm"]["best"]["task"] == pytest.approx(tm.best.as_dict())
    world = data["ts_itcm"]["best"]["world"]
    assert world["x"] == pytest.approx(tm.best.x + 1.5) and world["y"] == pytest.approx(tm.best.y)
    assert data["task"]["n_poses"] == 12 and data["map"]["cells"] == len(itcm)
    # Table 1: the task frame seen from the best base, and the Expert's offset.
    row = data["ts_itcm"]["best"]["table1"]
    T = pose_xy_yaw(tm.best.x, tm.best.y, tm.best.yaw) @ pose_xy_yaw(
        row["x"], row["y"], math.radians(row["theta_deg"])
    )
    np.testing.assert_allclose(T, np.eye(4), atol=1e-9)
    e = math.radians(2.9)  # the Expert: task frame at (0.88, 0.20, 2.9°) from its base
    ex, ey = -(math.cos(e) * 0.88 + math.sin(e) * 0.20), math.sin(e) * 0.88 - math.cos(e) * 0.20
    assert row["from_expert_m"] == pytest.approx(math.hypot(tm.best.x - ex, tm.best.y - ey))
    turn = math.degrees(math.remainder(tm.best.yaw + e, 2 * math.pi))
    assert row["from_expert_deg"] == pytest.approx(turn)
    assert "task frame from the base" in out and "from Expert" in out


def test_plan_without_a_common_base_is_a_clear_error(tmp_path, capsys):
    save_map(_ring_map(), tmp_path / "ring.npz")
    scenario = tmp_path / "far.toml"
    scenario.write_text("[task]\n[task.pick_and_place]\nplace_xy = [0.0, -3.0]\n")
    argv = ["plan", str(scenario), "--map", str(tmp_path / "ring.npz"), "--json", "x.json"]
    assert main(argv) == 2
    assert "position 1 at (0.000, -3.000, 0.410)" in capsys.readouterr().err
    assert not Path("x.json").exists()


def test_plan_refuses_a_map_of_another_robot(tmp_path, capsys):
    save_map(_ring_map(robot_hash="0" * 64), tmp_path / "other.npz")
    args = ["plan", str(SCENARIOS / "pick_and_place.toml"), "--map", str(tmp_path / "other.npz")]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "other.npz" in err and "robot" in err and "0" * 64 in err
