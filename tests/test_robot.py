"""Kinematics: batched FK and Jacobian against Pinocchio's own and finite differences."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

from itcm.errors import UnknownName
from itcm.robot import (
    ARM_JOINTS,
    CAMERA_FRAME,
    LIFT_JOINT,
    SHOULDER_FRAME,
    TCP_FRAME,
    TOOL_FRAME,
    WRIST_FRAME,
    RobotSettings,
    TiagoKinematics,
    tiago_urdf_path,
)


def _random_q(kin, rng, n):
    return rng.uniform(kin.arm_lower, kin.arm_upper, (n, 7)), rng.uniform(0.0, 0.35, n)


@pytest.mark.parametrize("frame", [WRIST_FRAME, TCP_FRAME, CAMERA_FRAME])
def test_batched_fk_equals_pinocchio(kin, rng, frame):
    q, lift = _random_q(kin, rng, 200)
    head = rng.uniform(kin.head_lower, kin.head_upper, (200, 2))
    T = kin.fk(frame, q, lift, head)
    fid = kin.frame_id(frame)
    for i in range(len(q)):
        pin.framesForwardKinematics(kin.model, kin.data, kin.configuration(q[i], lift[i], head[i]))
        np.testing.assert_allclose(T[i], kin.data.oMf[fid].homogeneous, atol=1e-12)


def test_jacobian_equals_pinocchio(kin, rng):
    q, lift = _random_q(kin, rng, 100)
    J = kin.arm_jacobian(q, TCP_FRAME, lift)
    fid = kin.frame_id(TCP_FRAME)
    cols = [kin.model.joints[kin.model.getJointId(n)].idx_v for n in ARM_JOINTS]
    for i in range(len(q)):
        qi = kin.configuration(q[i], lift[i])
        Jp = pin.computeFrameJacobian(kin.model, kin.data, qi, fid, pin.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(J[i], Jp[:, cols], atol=1e-12)


def test_jacobian_matches_finite_differences(kin, rng):
    q, lift = _random_q(kin, rng, 20)
    J = kin.arm_jacobian(q, TCP_FRAME, lift)
    h = 1e-7
    for i in range(len(q)):
        T0 = kin.fk(TCP_FRAME, q[i], lift[i])
        for j in range(7):
            dq = np.zeros(7)
            dq[j] = h
            Tp = kin.fk(TCP_FRAME, q[i] + dq, lift[i])
            Tm = kin.fk(TCP_FRAME, q[i] - dq, lift[i])
            v = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
            w = Rotation.from_matrix(Tp[:3, :3] @ Tm[:3, :3].T).as_rotvec() / (2 * h)
            np.testing.assert_allclose(J[i, :3, j], v, atol=1e-6)
            np.testing.assert_allclose(J[i, 3:, j], w, atol=1e-6)
        assert np.isfinite(T0).all()


def test_arm_limits_are_the_urdf_limits(kin):
    root = ET.parse(tiago_urdf_path()).getroot()
    limits = {
        j.get("name"): (float(j.find("limit").get("lower")), float(j.find("limit").get("upper")))
        for j in root.iter("joint")
        if j.find("limit") is not None and j.find("limit").get("lower") is not None
    }
    np.testing.assert_array_equal(kin.arm_lower, [limits[n][0] for n in ARM_JOINTS])
    np.testing.assert_array_equal(kin.arm_upper, [limits[n][1] for n in ARM_JOINTS])
    assert kin.lift_limits == limits[LIFT_JOINT] == (0.0, 0.35)
    assert not kin.arm_lower.flags.writeable


def test_tcp_is_offset_along_tool_x(rng):
    kin = TiagoKinematics(RobotSettings(tcp_offset=0.2))
    q, lift = _random_q(kin, rng, 50)
    T_tool = kin.fk(TOOL_FRAME, q, lift)
    T_tcp = kin.fk(TCP_FRAME, q, lift)
    np.testing.assert_allclose(T_tcp[:, :3, :3], T_tool[:, :3, :3], atol=1e-15)
    np.testing.assert_allclose(T_tcp[:, :3, 3], T_tool[:, :3, 3] + 0.2 * T_tool[:, :3, 0])


def test_shoulder_frame_moves_with_lift_only(kin, rng):
    q, _ = _random_q(kin, rng, 10)
    for lift in (0.0, 0.2):
        p = kin.shoulder_position(lift)
        np.testing.assert_allclose(
            p, kin.shoulder_position(0.0) + np.array([0.0, 0.0, lift]), atol=1e-15
        )
        T_sh = kin.fk_shoulder(TCP_FRAME, q)
        T_base = kin.fk(TCP_FRAME, q, lift)
        np.testing.assert_allclose(T_base[:, :3, 3] - p, T_sh[:, :3, 3], atol=1e-12)
    assert SHOULDER_FRAME == "arm_1_link"


def test_camera_position_in_shoulder_frame(kin):
    # The chain from the URDF by hand: head_1 at torso_lift + (0.182, 0, 0), head_2 at
    # +(0.005, 0, 0.098) rotated by rpy (π/2, 0, 0); xtion at (0.0908, 0.08, 0) in head_2
    # rotated back by (-π/2, 0, 0); rgb frame (0, 0.022, 0) in xtion.
    # Shoulder: torso_lift + (0.15505, 0.014, -0.151).
    R = Rotation.from_euler("x", np.pi / 2).as_matrix()
    head_2 = np.array([0.182 + 0.005, 0.0, 0.098])
    cam = head_2 + R @ np.array([0.0908, 0.08, 0.0]) + np.array([0.0, 0.022, 0.0])
    expected = cam - np.array([0.15505, 0.014, -0.151])
    np.testing.assert_allclose(kin.camera_position_shoulder(), expected, atol=1e-9)


def test_unknown_frame_names_the_valid_ones(kin):
    with pytest.raises(UnknownName, match="arm_7_link"):
        kin.fk("no_such_link")
