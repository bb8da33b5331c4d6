"""Task geometry: a door leaf in the gripper's way, a wrist over a table."""

from __future__ import annotations

import math

import numpy as np

from itcm.task_paths import approach_hits_door
from itcm.task_settings import CurvedSettings


def test_door_approaches_through_the_leaf_are_hits():
    door = CurvedSettings()
    yaws = np.radians([0.0, 90.0, 180.0, -90.0])
    closed = np.radians(90.0)  # leaf along +y, hinge at (0, -0.40), robot on the -x side
    np.testing.assert_array_equal(
        approach_hits_door(np.zeros(2), yaws, closed, door), [False, False, True, False]
    )
    open_ = np.radians(150.0)
    handle = np.asarray(door.hinge_xy) + door.radius * np.array([math.cos(open_), math.sin(open_)])
    np.testing.assert_array_equal(
        approach_hits_door(handle, yaws, open_, door), [False, False, True, True]
    )
    # from behind but past the free edge of a leaf that ends at the handle: no hit
    edge = CurvedSettings(door_width=door.radius)
    assert not approach_hits_door(np.zeros(2), np.radians([-135.0]), closed, edge)[0]
    # a gripper shorter than the handle's offset does not reach the leaf
    short = CurvedSettings(gripper_length=0.05)
    assert not approach_hits_door(np.zeros(2), np.radians([180.0]), closed, short)[0]
    flipped = CurvedSettings(side=-1)
    np.testing.assert_array_equal(
        approach_hits_door(np.zeros(2), yaws, closed, flipped), [True, False, False, False]
    )
