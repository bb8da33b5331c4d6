"""Ground-truth queries: drawn where the maps live, decided by IK, counted right."""

from __future__ import annotations

import numpy as np
import pytest

from itcm.groundtruth import Confusion, decide, draw_poses, map_says
from itcm.ik import IkSettings
from itcm.robot import TCP_FRAME, TiagoKinematics
from itcm.transforms import rigid_inverse
from tests.maps import GRID, level_map


@pytest.fixture(scope="module")
def kin() -> TiagoKinematics:
    return TiagoKinematics()


def test_draws_lie_in_the_band_and_reach(kin):
    for orientation in ("level", "any"):
        T = draw_poses(kin, 500, 1, 0.03, 0.41, 0.05, 0.9, orientation)
        assert np.all(np.abs(T[:, 2, 3] - 0.41) <= 0.025)
        assert np.linalg.norm(T[:, :3, 3] - kin.shoulder_position(0.03), axis=1).max() <= 0.9
        R = T[:, :3, :3]
        np.testing.assert_allclose(
            R @ np.swapaxes(R, 1, 2), np.tile(np.eye(3), (500, 1, 1)), atol=1e-9
        )
    level = draw_poses(kin, 100, 2, 0.03, 0.41, 0.05)
    np.testing.assert_allclose(level[:, 2, 2], 1.0)


def test_map_lookup_and_confusion(kin):
    cells = np.array([[-12, 0, 0, 0, 0, 0], [-12, 2, 0, 0, 0, 0]])
    m = level_map(cells, [0.5, 0.7])
    T_in = rigid_inverse(GRID.centres(cells))
    T_out = T_in.copy()
    T_out[:, 0, 3] += 0.3
    says = map_says(m, np.concatenate([T_in, T_out]))
    assert says.tolist() == [True, True, False, False]
    c = Confusion.of(says, np.array([True, False, True, False]))
    assert (c.true_positive, c.false_positive, c.false_negative, c.true_negative) == (1, 1, 1, 1)
    assert c.accuracy == 0.5 and c.precision == 0.5 and c.recall == 0.5


def test_decide_confirms_poses_of_configurations(kin):
    q = np.random.default_rng(0).uniform(kin.arm_lower, kin.arm_upper, (60, 7))
    T = kin.fk(TCP_FRAME, q, 0.03)
    far = T.copy()
    far[:, 0, 3] += 3.0
    r = decide(kin, np.concatenate([T, far]), 0.03, IkSettings(seed=2))
    assert r.reachable[:60].mean() >= 0.95 and not r.reachable[60:].any()
