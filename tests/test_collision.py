"""Self-collision with Pinocchio and coal against MuJoCo's own distance on the hulls."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from itcm.collision import SelfCollision
from itcm.robot import ARM_JOINTS, LIFT_JOINT, RobotSettings, TiagoKinematics


@pytest.fixture(scope="module")
def collision() -> SelfCollision:
    return SelfCollision(TiagoKinematics())


def test_pairs_cover_the_forearm_and_gripper_against_the_body(collision):
    pairs = {frozenset(p) for p in collision.pairs}
    assert frozenset(("gripper_palm", "torso_fixed_link_0")) in pairs
    assert frozenset(("arm_4_link_0", "head_1_link_0")) in pairs
    assert not any("arm_3_link_0" in p and "arm_4_link_0" in p for p in pairs)  # neighbours


def test_agrees_with_mujoco_on_random_configurations(collision):
    """The same URDF compiled by MuJoCo, its forearm/gripper hulls against the body's,
    signed distance from `mj_geomDistance` (an independent geometry and library)."""
    from sim.controller import BODY_GEOMS, FOREARM_GEOMS, ik_model

    kin = collision.kinematics
    m = ik_model(RobotSettings())
    d = mujoco.MjData(m)
    adr = [m.joint(n).qposadr[0] for n in ARM_JOINTS]
    pairs = [(m.geom(a).id, m.geom(b).id) for a in FOREARM_GEOMS for b in BODY_GEOMS]
    q = np.random.default_rng(0).uniform(kin.arm_lower, kin.arm_upper, (300, 7))
    ours = collision.collides(q, 0.03)
    theirs = np.zeros(len(q), bool)
    fromto = np.zeros(6)
    for i, qi in enumerate(q):
        d.qpos[:] = 0.0
        d.qpos[adr] = qi
        d.qpos[m.joint(LIFT_JOINT).qposadr[0]] = 0.03
        mujoco.mj_forward(m, d)
        theirs[i] = min(mujoco.mj_geomDistance(m, d, a, b, 0.1, fromto) for a, b in pairs) < 0
    assert 0.05 < ours.mean() < 0.3 and 0.05 < theirs.mean() < 0.3
    assert (ours == theirs).mean() >= 0.97


def test_rest_posture_is_free_and_batch_matches_single(collision):
    q = np.array([[1.2, -0.6, -1.6, 1.5, -1.2, 0.8, 0.0], [0.0] * 7])
    assert not collision.collides(q, 0.03).any()
    qs = np.random.default_rng(1).uniform(
        collision.kinematics.arm_lower, collision.kinematics.arm_upper, (20, 7)
    )
    batch = collision.collides(qs, 0.1)
    single = [bool(collision.collides(qi[None], 0.1)[0]) for qi in qs]
    assert batch.tolist() == single
