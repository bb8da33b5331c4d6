"""The kinematically reachable level region at the task height, by IK on a grid.

For each grasp yaw (multiples of the map's π/8 inside the master's yaw range) the
level TCP poses at `height` on a 2.5 cm grid in `base_footprint` that the chain's
own controller reaches: the mink QP of `sim/controller.py` (joint limits with its
margin, self-collision between forearm/gripper and body, the head at 0/0) run to
convergence at a coarse rate. The grid is flood-filled: a point is tried
warm-started from a reached neighbour (the IK then follows one branch, as an
operator's arm does). Points are reached when the error falls below
`tolerance`; a try stops when the error stops falling. Seeds every 20 cm are
tried from the posture and the given start configurations, and each reached seed
floods its neighbourhood; a point no seed's flood connects to is not found, so the
figure is a lower bound of the reachable set.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from itcm.grid import matrix_from_rpy
from itcm.robot import TiagoKinematics
from sim.controller import ControllerSettings, WholeBodyController
from sim.scene import SceneSettings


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


def reachable_region(
    lift: float,
    yaws: np.ndarray,
    settings: ReachSettings | None = None,
    starts: tuple[tuple[float, ...], ...] = (),
) -> dict[float, np.ndarray]:
    """Reached grid points per yaw: {yaw [rad]: (M, 2) x, y [m] in `base_footprint`}.

    `starts`: arm configurations (7,) [rad] tried, besides the controller's posture,
    at the seeds (every eighth grid point, 20 cm apart) from which the flood fills.
    """
    s = settings or ReachSettings()
    kin = TiagoKinematics()
    shoulder = kin.shoulder_position(lift)
    c = WholeBodyController(ControllerSettings(rate_hz=s.rate_hz))
    firsts = [np.array(c.settings.posture), *(np.array(q) for q in starts)]
    n = math.ceil(s.radius / s.step)
    ij0 = (round(shoulder[0] / s.step), round(shoulder[1] / s.step))

    def within(ij: tuple[int, int]) -> bool:
        x, y = ij[0] * s.step, ij[1] * s.step
        return math.hypot(x - shoulder[0], y - shoulder[1]) <= s.radius

    seeds = [
        (ij0[0] + i, ij0[1] + j)
        for i in range(-n, n + 1, 8)
        for j in range(-n, n + 1, 8)
        if within((ij0[0] + i, ij0[1] + j))
    ]
    out = {}
    for yaw in yaws:
        solved: dict[tuple[int, int], np.ndarray] = {}
        for seed in seeds:
            if seed in solved:
                continue
            T = _goal(seed[0] * s.step, seed[1] * s.step, s.height, float(yaw))
            q = next((q for q0 in firsts if (q := _solve(c, T, lift, q0, s)) is not None), None)
            if q is None:
                continue
            solved[seed] = q
            tried = {seed}  # per flood: a point one branch missed, another may reach
            queue = deque((nb, q) for nb in _neighbours(seed))
            while queue:
                ij, q0 = queue.popleft()
                if ij in tried or ij in solved or not within(ij):
                    continue
                tried.add(ij)
                T = _goal(ij[0] * s.step, ij[1] * s.step, s.height, float(yaw))
                q = _solve(c, T, lift, q0, s)
                if q is None:
                    continue
                solved[ij] = q
                queue.extend(
                    (nb, q) for nb in _neighbours(ij) if nb not in tried and nb not in solved
                )
        out[float(yaw)] = np.array(sorted(solved), float).reshape(-1, 2) * s.step
    return out


def save_region(path: str, lift: float, region: dict[float, np.ndarray]) -> None:
    """Write a region and its lift [m] to an .npz (keys: yaws, lift, points_<i>)."""
    yaws = np.array(list(region))
    points = {f"points_{i}": p for i, p in enumerate(region.values())}
    np.savez(path, yaws=yaws, lift=lift, **points)


def load_region(path: str) -> tuple[float, dict[float, np.ndarray]]:
    """The lift [m] and region of `save_region`."""
    with np.load(path) as f:
        return float(f["lift"]), {float(y): f[f"points_{i}"] for i, y in enumerate(f["yaws"])}


def _neighbours(ij: tuple[int, int]) -> list[tuple[int, int]]:
    return [(ij[0] + 1, ij[1]), (ij[0] - 1, ij[1]), (ij[0], ij[1] + 1), (ij[0], ij[1] - 1)]


def main() -> None:
    import argparse
    import time

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lift", type=float, default=0.03, help="torso lift [m]")
    parser.add_argument("--yaw-limit", type=float, default=2.2, help="master yaw range ± [rad]")
    parser.add_argument("--save", help="also write the region to this .npz (for bench_fidelity)")
    args = parser.parse_args()
    start = time.perf_counter()
    region = reachable_region(
        args.lift, grasp_yaws((-args.yaw_limit, args.yaw_limit)), starts=(SceneSettings().arm_home,)
    )
    if args.save:
        save_region(args.save, args.lift, region)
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
