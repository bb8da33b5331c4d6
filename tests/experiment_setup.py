"""A tiny experiment for the tests: the ring map, one-second trials, a small camera."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from itcm.mapfile import save_map
from itcm.robot import TiagoKinematics
from tests.maps import level_map, ring_cells
from tests.paths import SCENARIOS


def ring_map_file(folder: Path) -> Path:
    """The ring map (base poses 0.45–0.70 m from the TCP, best nearest) saved in `folder`."""
    cells, r, off = ring_cells()
    itcm = level_map(
        cells, 1.0 - (r - 0.45) * 2 - 0.1 * np.abs(off), 0.03, TiagoKinematics().model_hash
    )
    path = folder / "ring.itcm.npz"
    save_map(itcm, path)
    return path


def tiny_scenario(folder: Path, seconds: float = 1.0) -> Path:
    """scenarios/experiment.toml with `seconds`-long trials, an 40 × 30 px camera and
    2 participants, no practice, 1 repetition, no retried failure."""
    text = (SCENARIOS / "experiment.toml").read_text()
    for old, new in (
        ("max_seconds = 150.0", f"max_seconds = {seconds}"),
        ("camera = [240, 180]", "camera = [40, 30]"),
        ("participants = 6", "participants = 2"),
        ("practice = 7", "practice = 0"),
        ("repetitions = 7", "repetitions = 1"),
        ("max_failures = 7", "max_failures = 0"),
    ):
        assert old in text, old
        text = text.replace(old, new, 1)
    path = folder / "tiny.toml"
    path.write_text(text)
    return path
