"""`itcm kinematic-map` and `itcm compare` from the command line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from itcm.cli import main
from itcm.mapfile import load_map, save_map
from itcm.robot import TiagoKinematics
from tests.maps import level_map, ring_cells
from tests.paths import SCENARIOS


def test_kinematic_map_command_writes_a_map_plan_reads(tmp_path, capsys):
    out = tmp_path / "icm.npz"
    args = ["kinematic-map", "--kind", "icm", "--method", "samples", "--samples", "4000"]
    assert main([*args, "--out", str(out), "--workers", "1"]) == 0
    m = load_map(out)
    assert m.meta.kind == "icm" and m.meta.n_samples > 0
    before = out.read_bytes()
    assert main([*args, "--out", str(out)]) == 2
    assert "exists" in capsys.readouterr().err and out.read_bytes() == before
    bad = tmp_path / "x.npz"
    with pytest.raises(SystemExit) as exit_status:
        main(["kinematic-map", "--kind", "icm", "--seed", "-3", "--out", str(bad)])
    assert exit_status.value.code == 2
    assert main(["kinematic-map", "--kind", "icm", "--samples", "9", "--out", str(bad)]) == 2
    assert not bad.exists()


def test_compare_writes_panels_and_counts(tmp_path, capsys):
    cells, r, _ = ring_cells()
    robot = TiagoKinematics().model_hash
    a = level_map(cells, 1.0 - r, robot_hash=robot)
    b = level_map(cells[::2], np.linspace(0.2, 0.9, len(cells[::2])), robot_hash=robot)
    save_map(a, tmp_path / "a.npz")
    save_map(b, tmp_path / "b.npz")
    scenario = tmp_path / "s.toml"
    scenario.write_text('[task]\nkind = "pick_and_place"\n')
    out = tmp_path / "cmp"
    maps = [str(tmp_path / "a.npz"), str(tmp_path / "b.npz")]
    assert main(["compare", str(scenario), "--maps", *maps, "--out", str(out)]) == 0
    data = json.loads((out / "compare.json").read_text())
    assert [m["name"] for m in data["maps"]] == ["a.npz", "b.npz"]
    assert data["maps"][0]["cells"] >= data["maps"][1]["cells"] > 0
    assert (out / "compare.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["compare", str(scenario), "--maps", *maps, "--out", str(out)]) == 2
    assert (
        main(
            [
                "compare",
                str(SCENARIOS / "pick_and_place.toml"),
                "--maps",
                maps[0],
                maps[0],
                "--out",
                str(tmp_path / "d"),
            ]
        )
        == 2
    )
