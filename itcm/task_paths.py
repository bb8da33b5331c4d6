"""The geometry that leaves grasps out of a task or spaces its positions: a linear
path's spacing, a door leaf in the gripper's way, a wrist over a table.

Frames: the task frame (`itcm.task`); lengths [m], angles [rad].
"""

from __future__ import annotations

import math

import numpy as np

from itcm.errors import InvalidSetting
from itcm.task_settings import CurvedSettings, TaskSettings

_TOL = 1e-9


def linear_offsets(distance: float, samples: int, step: float) -> np.ndarray:
    """Distances [m] (P,) of a linear path's positions from its start (see `LinearSettings`)."""
    if not (math.isfinite(distance) and distance >= 0):
        raise InvalidSetting(f"task.linear.distance must be ≥ 0 m, got {distance}")
    if samples < 1:
        raise InvalidSetting(f"task.linear.samples must be ≥ 1, got {samples}")
    if distance == 0:
        return np.zeros(1)
    spacing = step * math.ceil(distance / (samples * step) - _TOL)
    n = math.floor(distance / spacing + _TOL) + 1
    return np.arange(n) * spacing


def approach_hits_door(
    handle_xy: np.ndarray, yaws: np.ndarray, angle: float, door: CurvedSettings
) -> np.ndarray:
    """(K,) True where approaching the handle at yaw [rad] would pass through the leaf.

    With u the unit vector from the hinge to the handle at leaf angle `angle` [rad] and
    n = side·Rz(π/2)·u the normal towards the robot, the handle lies at n-coordinate 0
    and the leaf at n-coordinate -handle_offset, along-coordinate s ∈ [0, door_width]
    (s of the handle = radius). The gripper occupies handle - t·a for t ∈ [0,
    gripper_length], a = (cos yaw, sin yaw): it reaches the leaf's plane at
    t = handle_offset / (a·n) when a·n > 0 (the gripper comes from behind the leaf) and
    hits the leaf if that t is within its length and s = radius - t·(a·u) within the leaf.
    """
    u = np.array([math.cos(angle), math.sin(angle)])
    n = door.side * np.array([-u[1], u[0]])
    a = np.stack([np.cos(yaws), np.sin(yaws)], axis=-1)
    an, au = a @ n, a @ u
    behind = an > _TOL
    t = np.where(behind, door.handle_offset / np.where(behind, an, 1.0), np.inf)
    s = float(np.dot(np.asarray(handle_xy, float) - door.hinge_xy, u)) - t * au
    return behind & (t <= door.gripper_length) & (s >= 0) & (s <= door.door_width)


def check_door(door: CurvedSettings) -> None:
    """Raise `InvalidSetting` unless the door's settings describe a door."""
    if door.side not in (-1, 1):
        raise InvalidSetting(f"task.curved.side must be +1 or -1, got {door.side}")
    if door.samples < 1:
        raise InvalidSetting(f"task.curved.samples must be ≥ 1, got {door.samples}")
    if not (door.radius > 0 and door.handle_offset > 0 and door.gripper_length > 0):
        raise InvalidSetting(
            "task.curved radius, handle_offset and gripper_length must be > 0 m, got "
            f"{door.radius}, {door.handle_offset}, {door.gripper_length}"
        )
    if door.door_width < door.radius:
        raise InvalidSetting(
            f"task.curved.door_width {door.door_width} m must be ≥ radius {door.radius} m"
        )


def wrist_hits_table(
    target: np.ndarray, yaws: np.ndarray, settings: TaskSettings, samples: int = 16
) -> np.ndarray:
    """(K,) whether a level grasp at `target` (3,) [m] with approach yaws (K,) [rad]
    would put the wrist on a table of `settings.keep_out` (one with a `top`)."""
    hit = np.zeros(yaws.shape, bool)
    back = settings.wrist_offset + np.linspace(0.0, settings.wrist_length, samples)
    x = target[0] - np.cos(yaws)[:, None] * back
    y = target[1] - np.sin(yaws)[:, None] * back
    for table in settings.keep_out:
        if table.top is not None and target[2] - table.top < settings.wrist_radius:
            hit |= table.covers(x, y).any(axis=1)
    return hit
