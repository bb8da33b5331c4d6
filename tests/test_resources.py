"""Data folders: a source tree reads its own, an installed package its package data."""

from __future__ import annotations

from pathlib import Path

import itcm.commands
import itcm.resources
from itcm.resources import SCENARIOS, data_folder
from sim.scene import ASSETS
from tests.paths import ROOT


def test_a_source_tree_reads_its_top_level_folders():
    assert SCENARIOS == ROOT / "scenarios"
    assert ASSETS == ROOT / "assets"
    assert {"pick_and_place.toml", "workspace_sweep.toml"} <= {p.name for p in SCENARIOS.iterdir()}
    assert {"gripper.xml", "table.xml", "cup.xml", "scene.xml"} <= {
        p.name for p in ASSETS.iterdir()
    }


def test_outside_a_source_tree_the_package_is_read(tmp_path, monkeypatch):
    """Installed (no pyproject.toml beside the packages): importlib.resources finds the
    package's folder; `itcm.commands` stands in for a data package here."""
    monkeypatch.setattr(itcm.resources, "SOURCE_TREE", tmp_path)
    (tmp_path / "commands").mkdir()  # a folder of that name alone is not a source tree
    assert data_folder("itcm.commands", "commands") == Path(itcm.commands.__file__).parent
