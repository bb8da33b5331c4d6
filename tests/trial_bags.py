"""A hand-made trial bag with known metrics, shared by the metrics tests."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from itcm.bags import BagWriter
from itcm.robot import ARM_JOINTS, LIFT_JOINT, TCP_FRAME, TiagoKinematics

MASTER_RATE_HZ = 1000.0
T0_NS = 1_700_000_000_000_000_000


def trial_bag(path: Path, kin: TiagoKinematics, seconds: float = 8.0) -> np.ndarray:
    """A trial: coupled from 0.5 s, gripper held 1.5–3.0 s, the pen round a circle;
    the arm still and the lift rising 0.1 m/s from 3.5 s, so the TCP is 0.30 m above
    its start (the place position returned) at 6.5 s."""
    t = np.arange(0, seconds, 1 / MASTER_RATE_HZ)
    stamps = T0_NS + np.round(t * 1e9).astype(np.int64)
    T = np.tile(np.eye(4), (t.size, 1, 1))
    phi = 2 * math.pi * t / seconds
    T[:, 0, 3], T[:, 1, 3] = 0.05 * np.cos(phi), 0.05 * np.sin(phi)
    T[:, :3, :3] = Rotation.from_euler("z", 0.3 * np.sin(phi)[:, None]).as_matrix()
    coupled, gripper = t >= 0.5, (t >= 1.5) & (t < 3.0)
    q_arm = np.array([0.2, -1.34, -0.2, 1.94, -1.57, 1.37, 0.0])
    with BagWriter(path, (LIFT_JOINT, *ARM_JOINTS)) as bag:
        bag.write_master_many(stamps, T, coupled, gripper)
        for k in range(0, t.size, 20):  # joint states at 50 Hz
            lift = min(max(0.0, 0.1 * (t[k] - 3.5)), 0.35)
            bag.write_joint_state(int(stamps[k]), np.array([lift, *q_arm]))
    return kin.fk(TCP_FRAME, q_arm, 0.0)[:3, 3]
