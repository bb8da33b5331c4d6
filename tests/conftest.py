"""Shared fixtures: the kinematics and the scene are built once per session."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture(scope="session")
def kin():
    from itcm.robot import TiagoKinematics

    return TiagoKinematics()


@pytest.fixture
def rng():
    import numpy as np

    return np.random.default_rng(20181213)
