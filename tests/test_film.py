"""Filming a pick: the MP4 decodes, plays in real time, and shows the cup lifted."""

from __future__ import annotations

import imageio.v3 as iio
import numpy as np
import pytest

from itcm.scenario import load_task_settings
from itcm.task import make_task
from itcm.taskmap import BasePose
from sim.film import film_pick
from sim.scene import CameraSettings, SceneSettings
from tests.maps import GRID
from tests.paths import SCENARIOS

PICK_SECONDS = 3 * 2.0 + 1.0 + 2.0  # above, pre-grasp, grasp (2 s each), close, lift
CUP_RED = np.array([0.85, 0.12, 0.1]) * 255  # assets/cup.xml


def _red(frame: np.ndarray) -> np.ndarray:
    """Mask (H, W) of cup-coloured pixels."""
    r, g, b = (frame[..., i].astype(int) for i in range(3))
    return (r > 100) & (r > 2 * g) & (r > 2 * b)


@pytest.fixture(scope="module")
def film(tmp_path_factory):
    out = tmp_path_factory.mktemp("film")
    task = make_task(load_task_settings(SCENARIOS / "pick_and_place.toml"), GRID)
    base = BasePose(x=-0.45, y=0.35, yaw=0.0, lift=0.03, score=0.0)  # a base the demo planned
    scene = SceneSettings(camera=CameraSettings(width=160, height=120))
    result = film_pick(base, task, 0, out / "pick.mp4", out / "overview.png", scene, fps=5)
    return out, result


def test_film_writes_a_video_that_decodes_and_plays_in_real_time(film):
    out, result = film
    assert sorted(p.name for p in out.iterdir()) == ["overview.png", "pick.mp4"]
    assert result.video == str(out / "pick.mp4")
    frames = iio.imread(out / "pick.mp4", index=None)
    meta = iio.immeta(out / "pick.mp4")
    assert frames.shape[1:] == (120, 160, 3)
    assert frames.shape[0] / meta["fps"] == pytest.approx(PICK_SECONDS, abs=1 / meta["fps"])
    assert meta["fps"] == pytest.approx(5.0, rel=0.1)
    assert iio.imread(out / "overview.png").shape == (720, 960, 3)


def test_film_shows_the_cup_picked_and_lifted(film):
    out, result = film
    frames = iio.imread(out / "pick.mp4", index=None)
    first, last = _red(frames[0]), _red(frames[-1])
    assert first.sum() > 20  # the head camera looks at the cup on its marker
    # The cup rises in the picture: its red pixels move up (smaller row index).
    rows = np.arange(frames.shape[1])[:, None]
    assert (rows * last).sum() / last.sum() < (rows * first).sum() / first.sum() - 3
    assert result.cup_rise == pytest.approx(0.10, abs=0.01)  # the lift phase: 0.10 m
    assert result.grasp_error[0] < 0.01 and result.grasp_error[1] < np.radians(3)
