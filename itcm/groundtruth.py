"""Ground truth for capability maps: random base/TCP pose pairs decided by IK.

The protocol of RM4D (Rudorfer et al.): draw TCP poses relative to the base,
decide each by inverse kinematics with restarts (25 mm / 2.5°, joint limits,
self-collision: `itcm.ik`), and look each up in a map: the map says "reachable"
when the cell of the base pose seen from the TCP, `T_tcp_base = T_base_tcp⁻¹`,
is one of its cells. The confusion matrix counts the four outcomes.

Queries lie in the maps' height band (the TCP within ± step/2 of the reference
height) and within `reach` of the shoulder; their orientation is either level
with a uniform yaw (what the tasks of SPEC §5 ask: `orientation = "level"`) or
uniform over SO(3) (`"any"`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.spatial.transform import Rotation

from itcm.collision import SelfCollision
from itcm.grid import Grid
from itcm.ik import IkSettings, solve_ik
from itcm.map import ItcmMap
from itcm.robot import TiagoKinematics
from itcm.transforms import rigid_inverse


@dataclass(frozen=True)
class Queries:
    """Random TCP poses in `base_footprint` and whether IK reaches them.

    Attributes:
        T_base_tcp: (N, 4, 4) TCP poses [m].
        reachable: (N,) bool, decided by IK with restarts and self-collision.
    """

    T_base_tcp: np.ndarray
    reachable: np.ndarray


def draw_poses(
    kinematics: TiagoKinematics,
    n: int,
    seed: int,
    lift: float,
    reference_height: float,
    step: float,
    reach: float = 0.9,
    orientation: Literal["level", "any"] = "level",
) -> np.ndarray:
    """`n` TCP poses (n, 4, 4) in the height band and within `reach` [m] of the shoulder.

    Positions are uniform in the band's slab of the ball (rejection sampling);
    orientations level with uniform yaw, or uniform over SO(3).
    """
    rng = np.random.default_rng(seed)
    shoulder = kinematics.shoulder_position(lift)
    points = np.empty((0, 3))
    while len(points) < n:
        p = rng.uniform(-reach, reach, (2 * n, 3))
        p[:, 2] = rng.uniform(-step / 2, step / 2, 2 * n) + reference_height - shoulder[2]
        points = np.concatenate([points, p[np.linalg.norm(p, axis=1) <= reach]])
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, 3] = points[:n] + shoulder
    if orientation == "level":
        T[:, :3, :3] = Rotation.from_euler("z", rng.uniform(-np.pi, np.pi, (n, 1))).as_matrix()
    else:
        T[:, :3, :3] = Rotation.random(n, rng).as_matrix()
    return T


def decide(
    kinematics: TiagoKinematics,
    T_base_tcp: np.ndarray,
    lift: float,
    ik: IkSettings | None = None,
    collision: SelfCollision | None = None,
) -> Queries:
    """The IK's verdict on each pose (N, 4, 4)."""
    result = solve_ik(kinematics, T_base_tcp, lift, ik, collision)
    return Queries(np.asarray(T_base_tcp), result.success)


def map_says(itcm_map: ItcmMap, T_base_tcp: np.ndarray) -> np.ndarray:
    """(N,) bool: the base pose seen from each TCP pose (N, 4, 4) lies in a map cell."""
    keys = Grid.keys(itcm_map.grid.cells(rigid_inverse(np.asarray(T_base_tcp))))
    return np.isin(keys, itcm_map.keys)


@dataclass(frozen=True)
class Confusion:
    """A map against the ground truth: counts of the four outcomes."""

    true_positive: int
    false_positive: int
    false_negative: int
    true_negative: int

    @classmethod
    def of(cls, says: np.ndarray, truth: np.ndarray) -> Confusion:
        says, truth = np.asarray(says, bool), np.asarray(truth, bool)
        return cls(
            int((says & truth).sum()),
            int((says & ~truth).sum()),
            int((~says & truth).sum()),
            int((~says & ~truth).sum()),
        )

    @property
    def total(self) -> int:
        return self.true_positive + self.false_positive + self.false_negative + self.true_negative

    @property
    def accuracy(self) -> float:
        """Share of queries where the map agrees with the IK."""
        return (self.true_positive + self.true_negative) / max(self.total, 1)

    @property
    def precision(self) -> float:
        """Share of the map's "reachable" that the IK confirms."""
        return self.true_positive / max(self.true_positive + self.false_positive, 1)

    @property
    def recall(self) -> float:
        """Share of the IK-reachable poses that the map contains."""
        return self.true_positive / max(self.true_positive + self.false_negative, 1)

    def as_dict(self) -> dict[str, float]:
        return {
            "true_positive": self.true_positive,
            "false_positive": self.false_positive,
            "false_negative": self.false_negative,
            "true_negative": self.true_negative,
            "accuracy": self.accuracy,
            "precision": self.precision,
            "recall": self.recall,
        }
