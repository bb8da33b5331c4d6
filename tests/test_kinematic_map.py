"""ICM / IHCM without a recording: batch merging, scores and the IK cells, against loops."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from itcm.grid import Grid
from itcm.ik import IkSettings
from itcm.kinematic_map import (
    KinematicMapSettings,
    KinematicSampler,
    build_kinematic_map,
    merge_batches,
    sample_cells,
    score_kinematic,
)
from itcm.robot import RobotSettings, TiagoKinematics
from itcm.scores import joint_limit_penalty

SMALL = KinematicMapSettings(method="samples", samples=24_000, batch=6_000, seed=4)


@pytest.fixture(scope="module")
def kept():
    return sample_cells(SMALL)


def test_batches_merge_to_the_nearest_sample_per_cell(kept):
    """Plain loop over all batches' survivors: per key the highest closeness wins,
    ties to the lowest global index; merging batch by batch gives the same."""
    sampler = KinematicSampler(SMALL, RobotSettings())
    parts = [sampler.batch(i) for i in range(SMALL.n_batches)]
    best: dict[int, tuple[float, int]] = {}
    for p in parts:
        for k, c, o in zip(p.keys.tolist(), p.closeness.tolist(), p.order.tolist(), strict=True):
            if k not in best or (c, -o) > (best[k][0], -best[k][1]):
                best[k] = (c, o)
    assert sorted(best) == kept.keys.tolist()
    assert [best[k][1] for k in kept.keys.tolist()] == kept.order.tolist()
    reversed_merge = parts[-1]
    for p in parts[-2::-1]:
        reversed_merge = merge_batches(reversed_merge, p)
    np.testing.assert_array_equal(reversed_merge.order, kept.order)
    assert kept.drawn == SMALL.samples and kept.free <= kept.in_band <= kept.drawn


def test_workers_do_not_change_the_map(kept):
    two = sample_cells(SMALL, workers=2)
    np.testing.assert_array_equal(two.order, kept.order)
    np.testing.assert_array_equal(two.q, kept.q)


def test_scores_follow_the_formulas(kept):
    kin = TiagoKinematics()
    icm = score_kinematic("icm", kept, kin, SMALL)
    ihcm = score_kinematic("ihcm", kept, kin, SMALL)
    J = kin.arm_jacobian(kept.q, lift=SMALL.lift)
    w = []
    for j, q in zip(J, kept.q, strict=True):
        s = np.linalg.svd(j, compute_uv=False)
        w.append(s[-1] / s[0] * joint_limit_penalty(q[None], kin.arm_lower, kin.arm_upper)[0])
    w = np.array(w)
    manip = (w - w.min()) / (w.max() - w.min())
    order = np.argsort(kept.keys)
    np.testing.assert_allclose(icm.score, manip[order], atol=1e-12)
    np.testing.assert_allclose(ihcm.score, 0.5 * (ihcm.manip + ihcm.visib), atol=1e-12)
    assert icm.meta.kind == "icm" and ihcm.meta.kind == "ihcm"
    assert np.all(icm.visib == 0) and ihcm.visib.max() == pytest.approx(1.0)
    # every kept TCP lies in the height band and within reach of the shoulder
    z = kept.T_base_tcp[:, 2, 3]
    assert np.all(np.abs(z - 0.41) <= 0.025 + 1e-12)
    reach = np.linalg.norm(kept.T_base_tcp[:, :3, 3] - kin.shoulder_position(0.03), axis=1)
    assert reach.max() <= 0.9


def test_ik_method_fills_level_cells_near_their_centres():
    settings = KinematicMapSettings(
        method="ik", batch=4_000, ik=IkSettings(iterations=60, restarts=2), reach=0.9
    )
    sampler = KinematicSampler(settings, RobotSettings())
    targets = sampler.level_targets()
    assert np.all(targets[:, 2:5] == 0)
    # a small slice of the targets, in front of the robot
    pick = targets[(targets[:, 0] == -12) & (np.abs(targets[:, 1]) <= 4)]
    result = sampler.ik_batch(pick, 0)
    m = score_kinematic("ihcm", result, sampler.kinematics, settings)
    assert 0 < len(m) <= len(pick)
    centres = m.centres()
    dp = np.linalg.norm(m.T_tcp_base[:, :3, 3] - centres[:, :3, 3], axis=1)
    assert dp.max() <= 0.025
    assert np.all(np.isin(Grid.keys(m.cells), Grid.keys(pick)))
    # every kept pose lies in its own cell (what a map file is checked for)
    np.testing.assert_array_equal(Grid.keys(m.grid.cells(m.T_tcp_base)), Grid.keys(m.cells))


def test_build_kinematic_map_end_to_end():
    settings = dataclasses.replace(SMALL, samples=6_000, batch=3_000)
    m = build_kinematic_map("ihcm", settings)
    assert m.meta.n_samples == 6_000 and len(m) > 0
    assert m.meta.lift == pytest.approx(0.03)
    assert math.isclose(m.grid.z_origin, -0.41)
