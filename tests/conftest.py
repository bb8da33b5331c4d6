"""Shared fixtures: the kinematics and the scene are built once per session."""

from __future__ import annotations

import pytest

import sim.gl  # noqa: F401  (picks MUJOCO_GL, EGL then OSMesa, before a test imports mujoco)


@pytest.fixture(scope="session")
def kin():
    from itcm.robot import TiagoKinematics

    return TiagoKinematics()


@pytest.fixture
def rng():
    import numpy as np

    return np.random.default_rng(20181213)


@pytest.fixture(scope="session")
def sweep_bags(tmp_path_factory):
    """A 4-minute raster sweep through the chain, two shards (a folder of ROS 2 bags)."""
    from sim.recorder import RecordSettings, record
    from sim.scene import SceneSettings

    out = tmp_path_factory.mktemp("sweep") / "bags"
    settings = RecordSettings(minutes=4.0, shards=2, master_log=False)
    record(SceneSettings(), settings, out, show_progress=False)
    return out
