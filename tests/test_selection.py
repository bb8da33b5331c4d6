"""Which sample a cell keeps: both rules against plain loops."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from itcm.grid import Grid
from itcm.selection import cell_closeness, cell_offsets, nearness, select_nearest

HEIGHT = 0.41


def random_poses(rng, n, scale=0.3):
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, :3] = Rotation.random(n, random_state=rng.integers(1 << 31)).as_matrix()
    T[:, :3, 3] = rng.uniform(-scale, scale, (n, 3))
    return T


def test_closeness_is_the_product_of_normalised_closenesses(rng):
    grid = Grid(z_origin=-HEIGHT)
    T = random_poses(rng, 200)
    cells = grid.cells(T)
    closeness = cell_closeness(grid, cells, T)
    centres = grid.centres(cells)
    for i in range(len(T)):
        d_t = np.linalg.norm(T[i, :3, 3] - centres[i, :3, 3]) / (math.sqrt(3) * grid.step / 2)
        angle = (
            Rotation.from_matrix(centres[i, :3, :3]).inv() * Rotation.from_matrix(T[i, :3, :3])
        ).magnitude()
        d_r = min(angle / (math.sqrt(3) * grid.rot_step / 2), 1.0)
        assert d_t <= 1.0
        assert closeness[i] == pytest.approx((1 - d_t) * (1 - d_r), abs=1e-9)
    # A sample at the centre's rotation but at a cell corner loses to one near the centre.
    corner, near = np.tile(centres[0], (2, 1, 1))
    corner[:3, 3] += 0.499 * grid.step
    near[:3, 3] += 0.1 * grid.step
    near[:3, :3] = near[:3, :3] @ Rotation.from_rotvec([0.0, 0.0, 0.05]).as_matrix()
    two = np.stack([corner, near])
    c = cell_closeness(grid, grid.cells(two), two)
    assert c[1] > c[0]


def test_select_nearest_equals_a_plain_loop(rng):
    keys = rng.integers(0, 12, 300)
    closeness = rng.integers(0, 6, 300) / 5.0  # many ties: the earliest must win
    kept = select_nearest(keys, closeness)
    best: dict[int, int] = {}
    for i, (k, c) in enumerate(zip(keys, closeness, strict=True)):
        if k not in best or c > closeness[best[k]]:
            best[int(k)] = i
    assert kept.tolist() == [best[k] for k in sorted(best)]


def test_the_literal_rule_prefers_an_exact_orientation_anywhere_in_the_cell():
    grid = Grid()
    near = np.eye(4)
    near[:3, :3] = Rotation.from_euler("z", 0.05).as_matrix()
    near[:3, 3] = 0.002  # 3.5 mm from the centre, 0.05 rad turned
    far = np.eye(4)
    far[:3, 3] = 0.02  # 35 mm from the centre, the centre's orientation
    T = np.stack([near, far])
    cells = grid.cells(T)
    assert (cells[0] == cells[1]).all()
    dp, angle = cell_offsets(grid, cells, T)
    ours, literal = nearness(grid, dp, angle), nearness(grid, dp, angle, "distance_product")
    assert ours[0] > ours[1]  # ours keeps the sample near in both
    assert literal[1] == 0.0 and literal[0] < 0.0  # the literal rule keeps the far one
    d_t = np.linalg.norm(dp, axis=1) / (math.sqrt(3) * grid.step / 2)
    d_r = angle / (math.sqrt(3) * grid.rot_step / 2)
    np.testing.assert_allclose(literal, -d_t * d_r, atol=1e-15)
