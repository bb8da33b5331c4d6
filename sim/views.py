"""Pictures for a person: the overview camera and atomic PNG output."""

from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
import mujoco
import numpy as np

from itcm.atomic import atomic_path
from sim.physics import Physics


def overview_camera(physics: Physics) -> mujoco.MjvCamera:
    """A free camera behind and left of the robot that sees robot, table and cup."""
    cam = mujoco.MjvCamera()
    base = physics.base_pose()[:3, 3]
    target = physics.cup_pose()[:3, 3] if physics.settings.furniture else base
    cam.lookat[:] = (base + target) / 2 + np.array([0.0, 0.0, 0.5])
    cam.distance = 1.2 * float(np.linalg.norm(target[:2] - base[:2])) + 1.6
    cam.azimuth, cam.elevation = 140.0, -25.0
    return cam


def write_png(path: Path, image: np.ndarray) -> None:
    """Write an RGB image (H, W, 3) uint8 as PNG, atomically."""
    with atomic_path(path, ".png") as tmp:
        iio.imwrite(tmp, image, extension=".png")
