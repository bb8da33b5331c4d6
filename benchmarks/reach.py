"""The kinematically reachable level region at the task height, by IK on a grid.

For each grasp yaw (multiples of the map's π/8 inside the master's yaw range) the
level TCP poses at `height` on a 2.5 cm grid in `base_footprint` that the chain's
own controller reaches: the mink QP of `sim/controller.py` (joint limits with its
margin, self-collision between forearm/gripper and body, the head at 0/0) run to
convergence at a coarse rate. The grid is flood-filled from a seed point in front
of the shoulder: a point is tried warm-started from a reached neighbour (the IK
then follows one branch, as an operator's arm does), and if that fails once more
from the controller's posture. Points are reached when the error falls below
`tolerance`; a try stops when the error stops falling. A region the flood cannot
connect to the seed is not found: the figure is a lower bound of the reachable set.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from itcm.grid import matrix_from_rpy
from itcm.robot import TiagoKinematics
from sim.controller import ControllerSettings, WholeBodyController


@dataclass(frozen=True)
class ReachSettings:
    """Grid and IK tolerances of the reachable region.

    Attributes:
        step: grid step [m] (the issue's 2.5 cm).
        height: TCP height [m] in `base_footprint` (the recording filter's).
        radius: horizontal distance [m] from the shoulder beyond which no point is tried
            (the arm's length with the gripper is ≈ 0.9 m).
        tolerance: reached when position error ≤ this [m] ...
        angle_tolerance: ... and orientation error ≤ this [rad].
        rate_hz: the IK's control rate [Hz]: coarse steps, the URDF's speed limits.
        max_steps: QP steps per try.
    """

    step: float = 0.025
    height: float = 0.41
    radius: float = 1.0
    tolerance: float = 0.005
    angle_tolerance: float = math.radians(1.0)
    rate_hz: float = 10.0
    max_steps: int = 60


def grasp_yaws(yaw_limits: tuple[float, float], rot_step: float = math.pi / 8) -> np.ndarray:
    """Multiples of `rot_step` inside `yaw_limits` [rad]."""
    k = np.arange(math.ceil(yaw_limits[0] / rot_step), math.floor(yaw_limits[1] / rot_step) + 1)
    return k * rot_step


def _goal(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = matrix_from_rpy(np.array([[0.0, 0.0, yaw]]))[0]
    T[:3, 3] = [x, y, z]
    return T


def _solve(
    c: WholeBodyController, T: np.ndarray, lift: float, q0: np.ndarray, s: ReachSettings
) -> np.ndarray | None:
    c.reset(lift, q0)
    best = np.inf
    for k in range(s.max_steps):
        c.step(T)
        e = c.error(T)
        if e.position <= s.tolerance and e.orientation <= s.angle_tolerance:
            return c.q_arm
        if k % 5 == 4:
            if e.position > 0.95 * best:
                return None
            best = e.position
    return None


def _seed(
    c: WholeBodyController,
    lift: float,
    shoulder: np.ndarray,
    yaw: float,
    posture: np.ndarray,
    s: ReachSettings,
) -> tuple[int, int]:
    """The first grid point the posture reaches, tried along the yaw's direction from
    the shoulder (0.4–0.8 m) and 0.2 m to either side of it."""
    ahead = np.array([math.cos(yaw), math.sin(yaw)])
    side = np.array([-ahead[1], ahead[0]])
    for d in (0.6, 0.5, 0.7, 0.4, 0.8):
        for off in (0.0, -0.2, 0.2):
            x, y = shoulder[:2] + d * ahead + off * side
            ij = (round(x / s.step), round(y / s.step))
            T = _goal(ij[0] * s.step, ij[1] * s.step, s.height, yaw)
            if _solve(c, T, lift, posture, s) is not None:
                return ij
    return (round(shoulder[0] / s.step), round(shoulder[1] / s.step))


def reachable_region(
    lift: float, yaws: np.ndarray, settings: ReachSettings | None = None
) -> dict[float, np.ndarray]:
    """Reached grid points per yaw: {yaw [rad]: (M, 2) x, y [m] in `base_footprint`}."""
    s = settings or ReachSettings()
    kin = TiagoKinematics()
    shoulder = kin.shoulder_position(lift)
    c = WholeBodyController(ControllerSettings(rate_hz=s.rate_hz))
    posture = np.array(c.settings.posture)
    n = math.ceil(s.radius / s.step)
    ij0 = (round(shoulder[0] / s.step), round(shoulder[1] / s.step))
    out = {}
    for yaw in yaws:
        solved: dict[tuple[int, int], np.ndarray] = {}
        tried: set[tuple[int, int]] = set()
        queue = deque([(_seed(c, lift, shoulder, float(yaw), posture, s), posture)])
        while queue:
            ij, q0 = queue.popleft()
            if ij in tried:
                continue
            tried.add(ij)
            x, y = ij[0] * s.step, ij[1] * s.step
            if math.hypot(x - shoulder[0], y - shoulder[1]) > s.radius:
                continue
            T = _goal(x, y, s.height, float(yaw))
            q = _solve(c, T, lift, q0, s)
            if q is None and q0 is not posture:
                q = _solve(c, T, lift, posture, s)
            if q is None:
                continue
            solved[ij] = q
            for d in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                nb = (ij[0] + d[0], ij[1] + d[1])
                if nb not in tried and abs(nb[0] - ij0[0]) <= n and abs(nb[1] - ij0[1]) <= n:
                    queue.append((nb, q))
        out[float(yaw)] = np.array(sorted(solved), float).reshape(-1, 2) * s.step
    return out


def main() -> None:
    import argparse
    import time

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lift", type=float, default=0.03, help="torso lift [m]")
    parser.add_argument("--yaw-limit", type=float, default=2.2, help="master yaw range ± [rad]")
    args = parser.parse_args()
    start = time.perf_counter()
    region = reachable_region(args.lift, grasp_yaws((-args.yaw_limit, args.yaw_limit)))
    print(f"reachable level region at lift {args.lift} m ({time.perf_counter() - start:.0f} s):")
    print("  yaw [deg]  points  area [m²]  x [m]          y [m]")
    for yaw, p in region.items():
        if len(p) == 0:
            print(f"  {math.degrees(yaw):9.1f}  {0:6d}")
            continue
        area = len(p) * ReachSettings().step ** 2
        print(
            f"  {math.degrees(yaw):9.1f}  {len(p):6d}  {area:9.3f}  "
            f"{p[:, 0].min():+.3f}…{p[:, 0].max():+.3f}  {p[:, 1].min():+.3f}…{p[:, 1].max():+.3f}"
        )


if __name__ == "__main__":
    main()
