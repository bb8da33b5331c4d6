"""Inverse kinematics of the TIAGo's arm for many TCP poses at once (lift held).

Damped least squares on the 6×7 arm Jacobian of `itcm.robot`, vectorised over N
targets: every iteration is one batched FK and Jacobian and one batched 6×6 solve,

    e = [p* − p ; log(R* Rᵀ)],   Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e,   q ← clip(q + Δq),

with the step clipped to `max_step` and q to the joint limits. Targets that have
not converged after `iterations` restart from a new random configuration, up to
`restarts` times. A solution counts when it is within the tolerances (RM4D's
25 mm and 2.5°) and, if a `SelfCollision` is given, free of self-collision; a
colliding solution restarts too.

Targets whose wrist centre (the origin of `arm_6_link`, where the last three axes
meet, fixed in the TCP frame) lies farther from the shoulder than the arm can
stretch, or nearer than it can fold, are unreachable whatever the orientation:
`WristReach` finds those bounds once from random configurations (with a margin)
and such targets are answered without iterating.

Hand-written rather than calling Pinocchio's IK examples or mink per target: mink
solves one configuration per QP and Pinocchio ships no batched IK; here 10⁵
targets iterate together in numpy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from itcm.collision import SelfCollision
from itcm.errors import InvalidSetting
from itcm.robot import TCP_FRAME, TiagoKinematics

_CHECK_EVERY = 10  # iterations between convergence checks (solved targets stop early)
_CONVERGED = 0.04  # share of the tolerances at which a target counts as converged


@dataclass(frozen=True)
class IkSettings:
    """Settings of the batched IK.

    Attributes:
        iterations: DLS iterations per attempt.
        restarts: further attempts from random configurations. With 100 and 8,
            99.5 % of 2,000 poses reached by random in-limit configurations are
            solved (60 and 4: 96 %; tests/test_ik.py checks ≥ 98 % on its own draw).
        damping: λ of the damped least squares [m or rad].
        max_step: largest joint change per iteration [rad].
        position_tolerance: success radius [m] (RM4D: 25 mm).
        angle_tolerance_deg: success angle [deg] (RM4D: 2.5°).
        seed: seed of the random start configurations.
    """

    iterations: int = 100
    restarts: int = 8
    damping: float = 0.05
    max_step: float = 0.3
    position_tolerance: float = 0.025
    angle_tolerance_deg: float = 2.5
    seed: int = 0

    def __post_init__(self) -> None:
        if self.iterations < 1 or self.restarts < 0 or self.seed < 0:
            raise InvalidSetting(f"ik iterations ≥ 1, restarts ≥ 0, seed ≥ 0: {self}")
        for name in ("damping", "max_step", "position_tolerance", "angle_tolerance_deg"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise InvalidSetting(f"ik {name} must be finite and > 0, got {value}")


WRIST_FRAME_CENTRE = "arm_6_link"
_REACH_SAMPLES = 50_000
_REACH_MARGIN = 0.02  # m added to the sampled reach bounds


@dataclass(frozen=True)
class WristReach:
    """Where the wrist centre can be: a shell about the shoulder.

    Attributes:
        offset_tcp: (3,) wrist centre in the TCP frame [m] (constant).
        r_min, r_max: bounds [m] of its distance from the shoulder, from
            `_REACH_SAMPLES` random configurations widened by `_REACH_MARGIN`.
    """

    offset_tcp: np.ndarray
    r_min: float
    r_max: float

    @classmethod
    def of(cls, kinematics: TiagoKinematics) -> WristReach:
        q = np.random.default_rng(0).uniform(
            kinematics.arm_lower, kinematics.arm_upper, (_REACH_SAMPLES, 7)
        )
        T_tcp = kinematics.fk(TCP_FRAME, q)
        p_wrist = kinematics.fk(WRIST_FRAME_CENTRE, q)[:, :3, 3]
        d = np.linalg.norm(p_wrist - kinematics.shoulder_position(0.0), axis=1)
        offset = np.einsum("ji,j->i", T_tcp[0, :3, :3], p_wrist[0] - T_tcp[0, :3, 3])
        return cls(offset, float(d.min()) - _REACH_MARGIN, float(d.max()) + _REACH_MARGIN)

    def possible(
        self, kinematics: TiagoKinematics, T_base_tcp: np.ndarray, lift: float
    ) -> np.ndarray:
        """(N,) False where the pose's wrist centre lies outside the shell."""
        w = T_base_tcp[:, :3, 3] + T_base_tcp[:, :3, :3] @ self.offset_tcp
        d = np.linalg.norm(w - kinematics.shoulder_position(lift), axis=1)
        return (d >= self.r_min) & (d <= self.r_max)


@dataclass(frozen=True)
class IkResult:
    """Per target: solved, the solution and its residual.

    Attributes:
        success: (N,) bool.
        q: (N, 7) arm joints [rad] (the last attempt where not solved).
        position_error: (N,) [m]; angle_error: (N,) [rad].
    """

    success: np.ndarray
    q: np.ndarray
    position_error: np.ndarray
    angle_error: np.ndarray


def pose_error(T: np.ndarray, T_goal: np.ndarray) -> np.ndarray:
    """Errors (N, 6) [m, rad] from poses T to goals (N, 4, 4): position, rotation vector.

    The rotation part is log(R_goal Rᵀ) in base axes, the angular velocity that
    turns R onto R_goal in unit time.
    """
    e = np.empty((T.shape[0], 6))
    e[:, :3] = T_goal[:, :3, 3] - T[:, :3, 3]
    R = np.einsum("nij,nkj->nik", T_goal[:, :3, :3], T[:, :3, :3])
    e[:, 3:] = Rotation.from_matrix(R).as_rotvec()
    return e


def solve_ik(
    kinematics: TiagoKinematics,
    T_base_goal: np.ndarray,
    lift: float,
    settings: IkSettings | None = None,
    collision: SelfCollision | None = None,
    q_start: np.ndarray | None = None,
    reach: WristReach | None = None,
) -> IkResult:
    """Arm configurations that put the TCP at `T_base_goal` (N, 4, 4), lift fixed [m].

    Args:
        q_start: (N, 7) first start configurations; random inside the limits if None.
        reach: the wrist's shell (`WristReach.of(kinematics)` if None).
    """
    s = settings or IkSettings()
    T_goal = np.asarray(T_base_goal, float).reshape(-1, 4, 4)
    n = T_goal.shape[0]
    rng = np.random.default_rng(s.seed)
    lo, hi = kinematics.arm_lower, kinematics.arm_upper
    q = rng.uniform(lo, hi, (n, 7)) if q_start is None else np.array(q_start, float)
    success = np.zeros(n, bool)
    pos_err = np.full(n, np.inf)
    ang_err = np.full(n, np.inf)
    tol_ang = math.radians(s.angle_tolerance_deg)
    reach = reach or WristReach.of(kinematics)
    active = np.flatnonzero(reach.possible(kinematics, T_goal, lift))
    eye = np.eye(6) * s.damping**2
    for attempt in range(s.restarts + 1):
        if attempt:
            q[active] = rng.uniform(lo, hi, (active.size, 7))
        todo = active
        for it in range(s.iterations + 1):
            T, J = kinematics.pose_and_jacobian(q[todo], TCP_FRAME, lift)
            e = pose_error(T, T_goal[todo])
            if it % _CHECK_EVERY == 0 or it == s.iterations:
                pe = np.linalg.norm(e[:, :3], axis=1)
                ae = np.linalg.norm(e[:, 3:], axis=1)
                pos_err[todo], ang_err[todo] = pe, ae
                # converged (a 25th of the tolerances) stops early; the tolerances
                # themselves decide at the last iteration
                shrink = 1.0 if it == s.iterations else _CONVERGED
                near = (pe <= shrink * s.position_tolerance) & (ae <= shrink * tol_ang)
                if collision is not None and near.any():
                    hit = np.flatnonzero(near)
                    near[hit[collision.collides(q[todo[hit]], lift)]] = False
                success[todo[near]] = True
                keep = ~near
                todo, T, J, e = todo[keep], T[keep], J[keep], e[keep]
                if it == s.iterations or todo.size == 0:
                    break
            A = J @ np.swapaxes(J, 1, 2) + eye
            dq = np.einsum("nji,nj->ni", J, np.linalg.solve(A, e[:, :, None])[:, :, 0])
            big = np.abs(dq).max(axis=1, keepdims=True)
            dq *= np.minimum(1.0, s.max_step / np.maximum(big, 1e-12))
            q[todo] = np.clip(q[todo] + dq, lo, hi)
        active = active[~success[active]]
        if active.size == 0:
            break
    return IkResult(success, q, pos_err, ang_err)
