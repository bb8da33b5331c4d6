"""`itcm demo` (what `make demo` runs): every file of the README's table, videos that
decode, and numbers in `demo.json` that agree with the plan."""

from __future__ import annotations

import argparse
import functools
import json

import imageio.v3 as iio
import pytest

import sim.commands.demo
from itcm.mapfile import load_map
from itcm.merge import plan
from itcm.scenario import load_task_settings
from sim.commands.demo import add_demo_command
from sim.film import film_pick_place
from tests.paths import SCENARIOS

pytestmark = pytest.mark.slow  # about 40 s of CPU: a sweep, a build, a plan, two films

SCENARIO = SCENARIOS / "pick_and_place.toml"
MINUTES = 1.5  # the shortest sweep whose map holds a base for the paper's task (0.5 min: none)


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """The demo on a 1.5-min sweep in 2 shards, filmed at 3 frames/s (default 15) for speed."""
    out = tmp_path_factory.mktemp("demo") / "out"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(sim.commands.demo, "film_pick_place", functools.partial(film_pick_place, fps=3))
        summary = sim.commands.demo.run_demo(out, MINUTES, SCENARIO, shards=2)
    return out, summary


def test_demo_writes_every_file_of_the_readme(demo):
    out, summary = demo
    files = [
        "scene/head_camera.png",
        "scene/overview.png",
        "scene/scene.xml",
        "map.itcm.npz",
        "map.png",
        "map.txt",
        "plan.png",
        "plan.json",
        "best_head_camera.mp4",
        "worst_head_camera.mp4",
        "best_overview.png",
        "worst_overview.png",
        "demo.json",
    ]
    for name in files:
        assert (out / name).is_file(), name
    shards = sorted(p.parent.name for p in out.glob("sweep/shard_*/metadata.yaml"))
    assert shards == ["shard_000", "shard_001"]
    assert json.loads((out / "demo.json").read_text()) == summary
    for name in ("scene/head_camera.png", "map.png", "plan.png", "best_overview.png"):
        assert iio.imread(out / name).std() > 5, name  # a picture, not a blank


def test_demo_videos_decode(demo):
    out, summary = demo
    for name in ("best", "worst"):
        video = summary["replay"][name]["video"]
        assert video == str(out / f"{name}_head_camera.mp4")
        frames = iio.imread(video, index=None)
        assert frames.shape[1:] == (480, 640, 3) and frames.shape[0] >= 20, frames.shape


def test_demo_numbers_agree_with_the_plan(demo):
    out, summary = demo
    planned = json.loads((out / "plan.json").read_text())["ts_itcm"]
    _, task_map = plan(load_map(out / "map.itcm.npz"), load_task_settings(SCENARIO))
    for name, base in (("best", task_map.best), ("worst", task_map.worst)):
        replay = summary["replay"][name]
        assert replay["base_pose_task"] == pytest.approx(planned[name]["task"])
        assert replay["base_pose_task"] == pytest.approx(base.as_dict())
        filmed = replay["reach_per_grasp_yaw_deg"][f"{replay['filmed_grasp_yaw_deg']:+.0f}"]
        # The film and the reach drive the same seeded scene: the same cup rise.
        assert replay["cup_rise_m"] == pytest.approx(filmed["cup_rise_m"], abs=2e-3)
    assert planned["best"]["task"]["score"] >= planned["worst"]["task"]["score"]


def test_default_scenario_is_the_repositorys_pick_and_place():
    parser = argparse.ArgumentParser()
    add_demo_command(parser.add_subparsers())
    args = parser.parse_args(["demo"])
    assert args.scenario == str(SCENARIOS / "pick_and_place.toml")
    assert (SCENARIOS / "pick_and_place.toml").is_file()
