"""Reachability index and ARPlace: formulas against loops, the SVM against the IK."""

from __future__ import annotations

import math

import numpy as np
import pytest

from itcm.arplace import Arplace, ArplaceSettings, contains, facing_pose, propose
from itcm.grid import Grid
from itcm.ik import IkSettings
from itcm.kinematic_map import KinematicMapSettings
from itcm.reachability import ReachabilityIndex, reachability_index, rotation_cells
from itcm.reachability import propose as propose_index
from itcm.robot import TiagoKinematics
from itcm.task import make_task
from itcm.task_settings import TaskSettings
from itcm.transforms import rigid_inverse

GRID = Grid(0.05, math.pi / 8, -0.41)


def test_rotation_cells_of_the_pi_over_8_grid():
    # 16 rolls × 7 inner pitches × 16 yaws + 2 gimbal-lock pitches × 16 yaws
    assert rotation_cells(Grid()) == 16 * 7 * 16 + 2 * 16 == 1824


def test_index_is_the_share_of_distinct_orientations_per_position():
    s = KinematicMapSettings(method="samples", samples=40_000, batch=20_000, seed=2)
    ri = reachability_index(s)
    assert ri.index.min() > 0 and ri.index.max() < 1
    # plain loop over the same draws
    from itcm.kinematic_map import KinematicSampler
    from itcm.robot import TCP_FRAME, RobotSettings

    sampler = KinematicSampler(s, RobotSettings())
    seen: dict[tuple[int, int], set[int]] = {}
    for b in range(s.n_batches):
        q = sampler.draw(b)
        T = sampler.kinematics.fk(TCP_FRAME, q, s.lift)
        for Ti in T[sampler.usable(q, T)]:
            c = ri.grid.cells(Ti[None])[0]
            seen.setdefault((int(c[0]), int(c[1])), set()).add(int(Grid.keys(c[None])[0]))
    expect = {k: len(v) / 1824 for k, v in seen.items()}
    got = dict(zip(map(tuple, ri.cells.tolist()), ri.index.tolist(), strict=True))
    assert got == pytest.approx(expect)


def test_index_proposal_scores_the_weakest_position():
    grid = Grid(0.05, math.pi / 8, 0.41)
    cells = np.array([[10, 0], [13, 0], [10, -3]])
    ri = ReachabilityIndex(grid, cells, np.array([0.5, 0.2, 0.4]), 0.03)
    settings = TaskSettings()
    task = make_task(settings, GRID)
    tm = propose_index(ri, task, settings)
    # a base 0.5 m behind the pick position facing +x sees the pick at (0.5, 0) and
    # the place, 0.15 m along −y of the task frame, at (0.5, −0.15)
    np.testing.assert_allclose(task.positions[1].target[:2], (0.0, -0.15), atol=1e-12)
    i = np.flatnonzero((tm.cells[:, 0] == -10) & (tm.cells[:, 1] == 0) & (tm.cells[:, 2] == 0))
    assert tm.score[i].tolist() == [pytest.approx(0.4)]
    assert np.all(tm.score > 0) and np.all(tm.score <= 0.5)


def test_facing_pose_puts_the_tcp_ahead_of_the_base():
    xy = np.array([[-0.6, 0.0], [0.0, 0.7], [0.3, -0.4]])
    T = facing_pose(xy, 0.41)
    d = np.hypot(xy[:, 0], xy[:, 1])
    np.testing.assert_allclose(T[:, :3, 3], np.column_stack([d, 0 * d, 0 * d + 0.41]), atol=1e-12)
    # and the base, seen from the TCP, sits at xy
    np.testing.assert_allclose(rigid_inverse(T)[:, :2, 3], xy, atol=1e-12)


def test_contains_interpolates_between_rays():
    rays = 4  # angles −π, −π/2, 0, π/2
    lm = np.array([0.2, 0.2, 0.5, 0.2, 0.6, 0.6, 0.9, 0.6])
    pts = np.array([[0.7, 0.0], [0.4, 0.0], [-0.7, 0.0], [0.0, 0.1], [0.7 / math.sqrt(2)] * 2])
    inside = contains(lm[None], pts)[0]
    # at 45°: inner (0.5+0.2)/2 = 0.35, outer (0.9+0.6)/2 = 0.75 → r 0.7 inside
    assert inside.tolist() == [True, False, False, False, True]
    assert rays == len(lm) // 2


@pytest.fixture(scope="module")
def model() -> Arplace:
    settings = ArplaceSettings(
        train_heights=(0.36, 0.46),
        samples_per_goal=800,
        rays=24,
        ik=IkSettings(iterations=60, restarts=3),
    )
    return Arplace.learn(TiagoKinematics(), settings)


def test_svm_boundary_agrees_with_the_ik_labels(model):
    for g in model.goals:
        assert g.accuracy >= 0.85
        own = contains(g.landmarks[None], g.xy)[0]
        assert (own == g.reachable).mean() >= 0.85


def test_arplace_proposes_a_base_in_front_of_the_task(model):
    settings = TaskSettings()
    task = make_task(settings, GRID)
    tm = propose(model, task, settings)
    assert 0 < tm.best.score <= 1
    d = math.hypot(tm.best.x, tm.best.y)
    assert 0.3 < d < 1.2
