"""The testbed's MJCF (gripper, table, cup, room), installed as the package `sim.assets`."""
