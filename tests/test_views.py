"""Pictures: atomic PNG output, and an overview camera that sees the robot and the cup."""

from __future__ import annotations

import math

import imageio.v3 as iio
import numpy as np
import pytest

from sim.physics import Physics
from sim.views import overview_camera, write_png


def test_write_png_round_trips_and_leaves_no_temporary(tmp_path, rng):
    image = rng.integers(0, 256, (48, 64, 3), dtype=np.uint8)
    write_png(tmp_path / "a.png", image)
    np.testing.assert_array_equal(iio.imread(tmp_path / "a.png"), image)
    assert [p.name for p in tmp_path.iterdir()] == ["a.png"]


def _project(cam, point: np.ndarray, width: int, height: int, fovy_deg: float):
    """Pixel (u, v) of a world point seen by MuJoCo's free camera `cam` (MuJoCo's
    convention: forward from azimuth and elevation [deg], the eye `distance` behind
    `lookat`)."""
    az, el = math.radians(cam.azimuth), math.radians(cam.elevation)
    forward = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    up = np.array([-math.sin(el) * math.cos(az), -math.sin(el) * math.sin(az), math.cos(el)])
    right = np.cross(forward, up)
    d = point - (np.asarray(cam.lookat) - cam.distance * forward)
    f = (height / 2) / math.tan(math.radians(fovy_deg) / 2)
    depth = d @ forward
    return width / 2 + f * (d @ right) / depth, height / 2 - f * (d @ up) / depth


@pytest.fixture(scope="module")
def physics():
    p = Physics()
    yield p
    p.close()


def test_overview_camera_sees_the_robot_and_the_cup(physics):
    cam = overview_camera(physics)
    base = physics.base_pose()[:3, 3]
    cup = physics.cup_pose()[:3, 3]
    cup_middle = cup + np.array([0.0, 0.0, 0.05])  # the cup is 0.09 m high
    np.testing.assert_allclose(cam.lookat, (base + cup) / 2 + [0, 0, 0.5], atol=1e-12)
    width, height = 960, 720
    image = physics.render(cam, width, height)
    fovy = physics.model.vis.global_.fovy
    for name, point in (("base", base), ("cup", cup_middle)):
        u, v = _project(cam, point, width, height, fovy)
        assert 0 <= u < width and 0 <= v < height, (name, u, v)
    u, v = (round(c) for c in _project(cam, cup_middle, width, height, fovy))
    r, g, b = image[v - 2 : v + 3, u - 2 : u + 3].reshape(-1, 3).mean(axis=0)
    assert r > 100 and r > 2 * g and r > 2 * b, (u, v, r, g, b)  # the red cup
