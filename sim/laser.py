"""A simulated 2-D base laser that finds the table, as the thesis positioned the robot.

The scanner sits in the base at `LaserSettings.position` (in `base_footprint`) and
scans a horizontal fan with MuJoCo ray casts (`mujoco.mj_multiRay`, collision geoms
only; a ray that hits the robot's own body returns nothing, as the body blocks it).
Each scan (10 Hz) is cut into blobs where neighbouring points jump apart; the two
nearest blobs as far apart as the table's front legs are those legs, the wider of
them the widened left leg (SPEC.md §1). A leg's centre is found from its front
face, the one the scanner sees (`_leg_centre`). The centres of the last 10 scans are
averaged, and the fixed table geometry (`sim.scene.TableSettings`) turns the two
front legs into the task frame: the pose of the pick position (x, y, yaw) in
`base_footprint` (SPEC.md §5).

`placement_error` says where a robot that drives to a condition's base pose by
this estimate really ends up, and how far from that pose.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import mujoco
import numpy as np

from itcm.errors import InvalidSetting, ItcmError
from sim.physics import Physics
from sim.robot_spec import COLLISION_GROUP
from sim.scene import TableSettings

_LEG_INSET = 0.02  # legs stand this far inside the table top's edges (sim/scene.py)


class TableNotFound(ItcmError):
    """The scan does not show two front legs of the table."""


@dataclass(frozen=True)
class LaserSettings:
    """The base laser and the leg finder.

    Attributes:
        position: scanner origin (x, y, z) in `base_footprint` [m]; TIAGo's
            `base_laser_link` sits 0.202 m ahead of the base centre, 0.0945 m above
            the floor (PAL's tiago_description, our reading).
        half_angle_deg: the fan covers ±this about the base's x axis [deg] (our
            choice: the front of a round base; the body blocks the rear).
        resolution_deg: angle between rays [deg] (SICK TiM561, TIAGo's laser: 0.33°).
        max_range: rays beyond this see nothing [m] (TiM561: 10 m).
        range_noise: standard deviation of the Gaussian range noise [m] (our guess,
            a setting to vary).
        rate_hz: scans per second (SPEC.md §5).
        window: scans in the moving average of the leg centres (SPEC.md §5).
        blob_gap: neighbouring points farther apart than this start a new blob [m]
            (at least 5·√2 range_noise).
        min_points: blobs with fewer points are noise.
        spacing_tolerance: the two front legs' blobs stand as far apart as the table
            says, to within this [m] (our choice: a tenth of a metre).
    """

    position: tuple[float, float, float] = (0.202, 0.0, 0.0945)
    half_angle_deg: float = 110.0
    resolution_deg: float = 0.33
    max_range: float = 10.0
    range_noise: float = 0.01
    rate_hz: float = 10.0
    window: int = 10
    blob_gap: float = 0.05
    min_points: int = 3
    spacing_tolerance: float = 0.1

    def __post_init__(self) -> None:
        if not 0 < self.half_angle_deg <= 180 or not 0 < self.resolution_deg < 10:
            raise InvalidSetting(
                f"laser half_angle_deg must lie in (0, 180] and resolution_deg in (0, 10), "
                f"got {self.half_angle_deg} and {self.resolution_deg}"
            )
        if self.range_noise < 0 or self.max_range <= 0 or self.rate_hz <= 0:
            raise InvalidSetting(
                f"laser range_noise must be ≥ 0, max_range and rate_hz > 0, got "
                f"{self.range_noise}, {self.max_range}, {self.rate_hz}"
            )
        if self.window < 1 or self.min_points < 1 or self.blob_gap <= 0:
            raise InvalidSetting(
                f"laser window and min_points must be ≥ 1 and blob_gap > 0, got "
                f"{self.window}, {self.min_points}, {self.blob_gap}"
            )

    @property
    def angles(self) -> np.ndarray:
        """(R,) ray angles about the base's z axis [rad], right to left."""
        n = math.floor(2 * self.half_angle_deg / self.resolution_deg + 1e-9) + 1
        return np.radians(-self.half_angle_deg + self.resolution_deg * np.arange(n))


def front_legs_in_task(table: TableSettings) -> tuple[np.ndarray, np.ndarray]:
    """Centres (x, y) [m] of the front-left (wide) and front-right legs in the task frame.

    The same geometry `sim.scene` builds the table from.
    """
    x = table.front_edge_x + _LEG_INSET + table.leg_size / 2
    left = table.center_y + table.width / 2 - _LEG_INSET - table.wide_leg_width / 2
    right = table.center_y - table.width / 2 + _LEG_INSET + table.leg_size / 2
    return np.array([x, left]), np.array([x, right])


def _planar(x: float, y: float, yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, x], [s, c, y], [0.0, 0.0, 1.0]])


def _xyyaw(T: np.ndarray) -> tuple[float, float, float]:
    return float(T[0, 2]), float(T[1, 2]), math.atan2(T[1, 0], T[0, 0])


class Laser:
    """The base laser of a `Physics` scene.

    Args:
        physics: the scene (its kinematics as of the last step or forward).
        settings: scanner and leg finder.
    """

    def __init__(self, physics: Physics, settings: LaserSettings | None = None) -> None:
        self.physics = physics
        self.settings = settings or LaserSettings()
        m = physics.model
        self._angles = self.settings.angles
        self._dirs = np.column_stack(
            [np.cos(self._angles), np.sin(self._angles), np.zeros_like(self._angles)]
        )
        robot_root = m.body_rootid[physics.body_id("base_footprint")]
        self._robot_geom = m.body_rootid[m.geom_bodyid] == robot_root
        self._groups = np.zeros(mujoco.mjNGROUP, np.uint8)
        self._groups[COLLISION_GROUP] = 1

    def scan(self, rng: np.random.Generator) -> np.ndarray:
        """(R,) ranges [m] along `settings.angles`, with noise; NaN where nothing is seen."""
        s = self.settings
        m, d = self.physics.model, self.physics.data
        T = self.physics.base_pose()
        origin = T[:3, :3] @ np.array(s.position) + T[:3, 3]
        dirs = self._dirs @ T[:3, :3].T
        n = dirs.shape[0]
        geom = np.full(n, -1, np.int32)
        dist = np.full(n, -1.0)
        mujoco.mj_multiRay(
            m, d, origin, dirs.ravel(), self._groups, True, -1, geom, dist, None, n, s.max_range
        )
        # The robot's own body blocks a ray that hits it: the scanner sees nothing there.
        seen = (geom >= 0) & ~self._robot_geom[np.clip(geom, 0, None)]
        ranges = np.where(seen, dist, np.nan)
        ranges[ranges > s.max_range] = np.nan
        return ranges + rng.normal(0.0, s.range_noise, n) if s.range_noise else ranges

    def points(self, ranges: np.ndarray) -> np.ndarray:
        """(K, 2) hit points (x, y) in `base_footprint` [m] of the rays that saw something."""
        ok = np.isfinite(ranges)
        p = np.column_stack([np.cos(self._angles[ok]), np.sin(self._angles[ok])]) * ranges[ok, None]
        return p + np.array(self.settings.position[:2])


def blobs(points: np.ndarray, gap: float, min_points: int) -> list[np.ndarray]:
    """Runs of consecutive scan points whose neighbours are closer than `gap` [m].

    Args:
        points: (K, 2) points in scan order.

    Returns:
        The runs of at least `min_points` points, each (k, 2).
    """
    if points.shape[0] == 0:
        return []
    jumps = np.flatnonzero(np.linalg.norm(np.diff(points, axis=0), axis=1) > gap) + 1
    return [b for b in np.split(points, jumps) if b.shape[0] >= min_points]


def _leg_centre(blob: np.ndarray, along: np.ndarray, depth: float) -> np.ndarray:
    """Centre (x, y) of a box leg from its scan points, given the table's direction.

    Along the table edge the blob spans exactly the front face (a side face seen
    obliquely lies at one end of that span), so the face's middle is the middle of
    the span; across it the front face is the median depth of the points in the
    middle half of the span (away from a side face), and the centre half a leg
    behind it.
    """
    back = np.array([along[1], -along[0]])  # the table's x: away from the robot
    a, b = blob @ along, blob @ back
    lo, hi = a.min(), a.max()
    mid = (lo + hi) / 2
    inner = np.abs(a - mid) <= (hi - lo) / 4
    face = float(np.median(b[inner] if inner.any() else b))
    return mid * along + (face + depth / 2) * back


def find_front_legs(
    points: np.ndarray, settings: LaserSettings, table: TableSettings
) -> tuple[np.ndarray, np.ndarray]:
    """Centres (x, y) [m] of the front-left and front-right legs in `base_footprint`.

    The two nearest blobs as far apart as the front legs (within
    `spacing_tolerance`) are the front legs; the wider (first to last point) is the
    widened left leg. The table edge's direction comes from the
    centroids, then from the centres `_leg_centre` finds along it (twice).

    Raises:
        TableNotFound: fewer than two blobs, or none the legs' distance apart.
    """
    # neighbours on one face differ by √2·σ of noise: a gap of 5 of those splits a
    # leg in fewer than one scan in a million
    gap = max(settings.blob_gap, 5 * math.sqrt(2) * settings.range_noise)
    found = blobs(points, gap, settings.min_points)
    if len(found) < 2:
        raise TableNotFound(f"the laser sees {len(found)} blob(s), not the table's two front legs")
    origin = np.array(settings.position[:2])
    centroids = np.array([b.mean(axis=0) for b in found])
    order = np.argsort(np.linalg.norm(centroids - origin, axis=1))
    spacing = float(np.linalg.norm(np.subtract(*front_legs_in_task(table))))
    pairs = [
        (i, j)
        for n, i in enumerate(order)
        for j in order[n + 1 :]
        if abs(np.linalg.norm(centroids[i] - centroids[j]) - spacing) < settings.spacing_tolerance
    ]
    if not pairs:
        raise TableNotFound(
            f"no two of the {len(found)} blobs the laser sees stand {spacing:.3f} m apart "
            "like the table's front legs"
        )
    near = pairs[0]
    widths = [np.linalg.norm(found[i][-1] - found[i][0]) for i in near]
    left_i, right_i = (near[0], near[1]) if widths[0] > widths[1] else (near[1], near[0])
    left, right = centroids[left_i], centroids[right_i]
    for _ in range(2):
        along = (left - right) / np.linalg.norm(left - right)
        left = _leg_centre(found[left_i], along, table.leg_size)
        right = _leg_centre(found[right_i], along, table.leg_size)
    return left, right


def task_from_legs(
    left: np.ndarray, right: np.ndarray, table: TableSettings
) -> tuple[float, float, float]:
    """Task frame (x [m], y [m], yaw [rad]) in `base_footprint` from the two front legs.

    The legs' frame (origin midway, y from right to left leg) is matched to where
    the same legs stand in the task frame (`front_legs_in_task`).
    """
    left_t, right_t = front_legs_in_task(table)

    def frame(lft: np.ndarray, rgt: np.ndarray) -> np.ndarray:
        y = lft - rgt
        mid = (lft + rgt) / 2
        return _planar(mid[0], mid[1], math.atan2(y[1], y[0]) - math.pi / 2)

    T_base_legs = frame(np.asarray(left), np.asarray(right))
    T_task_legs = frame(left_t, right_t)
    return _xyyaw(T_base_legs @ np.linalg.inv(T_task_legs))


class TableTracker:
    """Moving average of the front legs' centres over the last `window` scans."""

    def __init__(self, settings: LaserSettings, table: TableSettings) -> None:
        self.settings = settings
        self.table = table
        self._legs: deque[np.ndarray] = deque(maxlen=settings.window)

    def update(self, points: np.ndarray) -> None:
        """Add one scan's points (K, 2) in `base_footprint` [m]."""
        self._legs.append(np.stack(find_front_legs(points, self.settings, self.table)))

    def __len__(self) -> int:
        return len(self._legs)

    def estimate(self) -> tuple[float, float, float]:
        """Task frame (x [m], y [m], yaw [rad]) in `base_footprint` from the averaged legs."""
        if not self._legs:
            raise TableNotFound("no scan yet")
        left, right = np.mean(np.stack(self._legs), axis=0)
        return task_from_legs(left, right, self.table)


def locate_table(
    physics: Physics, rng: np.random.Generator, settings: LaserSettings | None = None
) -> tuple[float, float, float]:
    """Scan `window` times at `rate_hz` (stepping the simulation between scans) and
    return the estimated task frame (x [m], y [m], yaw [rad]) in `base_footprint`."""
    s = settings or LaserSettings()
    laser = Laser(physics, s)
    tracker = TableTracker(s, physics.settings.table)
    steps = max(1, round(1.0 / (s.rate_hz * physics.model.opt.timestep)))
    for k in range(s.window):
        if k:
            physics.step(steps)
        tracker.update(laser.points(laser.scan(rng)))
    return tracker.estimate()


def placement_error(
    task_estimate: tuple[float, float, float],
    task_true: tuple[float, float, float],
    target_base_in_task: tuple[float, float, float],
) -> tuple[tuple[float, float, float], float, float]:
    """Where a robot that trusts `task_estimate` ends up when it drives to a base pose.

    The robot moves from its base B to where it believes `target_base_in_task` is:
    T_B_goal = T_B_task,est · T_task_target. In truth the task is at `task_true` in B,
    so it stands at T_task_goal = T_B_task,true⁻¹ · T_B_goal.

    Args:
        task_estimate, task_true: (x [m], y [m], yaw [rad]) of the task frame in the
            base, as estimated and as it is.
        target_base_in_task: the condition's base pose (x, y, yaw) in the task frame.

    Returns:
        (the pose reached (x, y, yaw) in the task frame, its distance from the target
        [m], its yaw error [rad] in (-π, π]).
    """
    T_goal = _planar(*task_estimate) @ _planar(*target_base_in_task)
    reached = np.linalg.inv(_planar(*task_true)) @ T_goal
    x, y, yaw = _xyyaw(reached)
    tx, ty, tyaw = target_base_in_task
    dyaw = math.remainder(yaw - tyaw, 2 * math.pi)
    return (x, y, yaw), math.hypot(x - tx, y - ty), dyaw
