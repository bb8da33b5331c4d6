"""The grid: cells of poses, centres, keys, and the gimbal-lock canonical form."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from itcm.errors import GridMismatch, InvalidSetting
from itcm.grid import Grid, matrix_from_rpy, rpy_from_matrix


def test_rpy_round_trip_and_convention(rng):
    rpy = np.c_[rng.uniform(-3, 3, 500), rng.uniform(-1.5, 1.5, 500), rng.uniform(-3, 3, 500)]
    R = matrix_from_rpy(rpy)
    np.testing.assert_allclose(rpy_from_matrix(R), rpy, atol=1e-12)
    r, p, y = rpy[0]
    Rz = Rotation.from_euler("z", y).as_matrix()
    Ry = Rotation.from_euler("y", p).as_matrix()
    Rx = Rotation.from_euler("x", r).as_matrix()
    np.testing.assert_allclose(R[0], Rz @ Ry @ Rx, atol=1e-14)


def test_every_cell_centre_falls_in_its_own_canonical_cell():
    g = Grid()
    b = np.arange(g.rot_bins)
    roll, pitch, yaw = np.meshgrid(b, np.arange(-4, 5), b, indexing="ij")
    cells = np.c_[np.zeros((roll.size, 3), np.int64), roll.ravel(), pitch.ravel(), yaw.ravel()]
    canonical = g.canonical(cells)
    np.testing.assert_array_equal(g.cells(g.centres(cells)), canonical)
    # Canonical cells are distinct rotations, and equal rotations share a canonical cell.
    R = g.centres(canonical)[:, :3, :3].reshape(len(cells), 9).round(9)
    assert len(np.unique(Grid.keys(canonical))) == len(np.unique(R, axis=0)) == 16 * 16 * 7 + 2 * 16


def test_cells_round_to_the_nearest_centre(rng):
    g = Grid(step=0.05, z_origin=-0.41)
    T = np.tile(np.eye(4), (300, 1, 1))
    T[:, :3, 3] = rng.uniform(-1, 1, (300, 3))
    T[:, :3, :3] = Rotation.random(300, random_state=1).as_matrix()
    centres = g.centres(g.cells(T))
    assert np.abs(centres[:, :3, 3] - T[:, :3, 3]).max() <= 0.025 + 1e-12
    np.testing.assert_allclose(
        (centres[:, 2, 3] + 0.41) / 0.05, np.rint((T[:, 2, 3] + 0.41) / 0.05)
    )


def test_keys_round_trip_and_order(rng):
    cells = rng.integers(-500, 500, (1000, 6))
    np.testing.assert_array_equal(Grid.unkeys(Grid.keys(cells)), cells)
    with pytest.raises(InvalidSetting, match="too many cells"):
        Grid.keys(np.array([[600, 0, 0, 0, 0, 0]]))


def test_grid_settings_checked():
    with pytest.raises(InvalidSetting):
        Grid(step=0.0)
    with pytest.raises(InvalidSetting):
        Grid(rot_step=1.0)
    assert Grid(rot_step=math.pi / 4).rot_bins == 8
    with pytest.raises(GridMismatch):
        Grid().check_same(Grid(step=0.1))


@pytest.mark.parametrize("rot_step", [math.pi / 2, math.pi / 4, math.pi / 8, math.pi / 12])
def test_gimbal_fold_keeps_the_rotation_on_every_accepted_grid(rot_step):
    g = Grid(rot_step=rot_step)
    q = g.rot_bins // 4
    b = np.arange(g.rot_bins)
    roll, pitch, yaw = np.meshgrid(b, np.arange(-q, q + 1), b, indexing="ij")
    cells = np.c_[np.zeros((roll.size, 3), np.int64), roll.ravel(), pitch.ravel(), yaw.ravel()]
    canonical = g.canonical(cells)
    np.testing.assert_allclose(g.centres(canonical), g.centres(cells), atol=1e-12)
    np.testing.assert_array_equal(g.cells(g.centres(cells)), canonical)


@pytest.mark.parametrize("rot_step", [math.pi / 3, math.pi, 2 * math.pi / 5, 2 * math.pi])
def test_grids_whose_fold_would_be_wrong_are_refused(rot_step):
    # π/3: the old fold took pitch 60° for gimbal lock, turning (60°, 60°, 120°) into
    # another rotation; π: every roll was zeroed.
    with pytest.raises(InvalidSetting, match="divide π/2"):
        Grid(rot_step=rot_step)


def test_a_pose_tilted_beyond_the_level_bin_never_gets_a_level_cell(rng):
    g = Grid()
    half = g.rot_step / 2
    # Roll and pitch each just under half a bin: tilted by about √2·half.
    n = 400
    rp = rng.uniform(0.6, 0.999, (n, 2)) * half * rng.choice([-1, 1], (n, 2))
    rpy = np.c_[rp, rng.uniform(-math.pi, math.pi, n)]
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, :3] = matrix_from_rpy(rpy)
    tilt = np.degrees(np.arccos(np.clip(T[:, 2, 2], -1, 1)))
    cells = g.cells(T)
    level = (cells[:, 3] == 0) & (cells[:, 4] == 0)
    beyond = tilt > math.degrees(half)
    assert beyond.sum() > 100 and (~beyond).sum() > 10
    assert not level[beyond].any()
    assert level[~beyond].all()
    # A tilted pose goes to the roll or pitch neighbour on the side of its larger part.
    big_roll = beyond & (np.abs(rp[:, 0]) >= np.abs(rp[:, 1]))
    np.testing.assert_array_equal(cells[big_roll, 3] % g.rot_bins, np.sign(rp[big_roll, 0]) % 16)
    np.testing.assert_array_equal(cells[big_roll, 4], 0)
