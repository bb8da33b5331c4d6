"""Pictures of the experiment: a condition's film and snapshots, the poses on the TS-ITCM."""

from __future__ import annotations

import imageio.v2 as imageio

from itcm.mapfile import load_map
from sim.commands.trial import trial_scenario
from sim.experiment.conditions import pipeline_conditions
from sim.experiment.films import film_condition, film_record, plot_poses
from sim.experiment.protocol import ProtocolSettings, blocks
from sim.experiment.trials import Setup, run_block
from sim.laser import LaserSettings
from tests.experiment_setup import ring_map_file, tiny_scenario


def test_a_film_re_runs_the_logged_trial_and_the_poses_are_drawn(tmp_path):
    path = tiny_scenario(tmp_path, seconds=1.0)
    scenario = trial_scenario(str(path))
    _, task_map, conditions = pipeline_conditions(path, scenario, load_map(ring_map_file(tmp_path)))
    protocol = ProtocolSettings(participants=1, practice=0, repetitions=1, max_failures=0)
    setup = Setup(scenario, protocol, LaserSettings(), conditions, tmp_path / "e")
    records = run_block(setup, blocks(protocol)[0])
    record = film_record(records, "Expert")
    assert record is records[0]
    written = film_condition(record, tmp_path / "films", "expert")
    # one frame per 1/15 s of the trial; no pick or place in one second
    assert [p.name for p in written] == ["expert.mp4", "expert_start.png"]
    reader = imageio.get_reader(written[0], format="FFMPEG")
    frames = reader.count_frames()
    first = reader.get_data(0)
    reader.close()
    assert abs(frames - 15 * record["sim_seconds"]) <= 2 and first.shape[1] == 40
    assert imageio.imread(written[1]).shape == first.shape
    plot_poses(task_map, conditions, {"pick": (0, 0), "place": (0, -0.15)}, tmp_path / "p.png")
    assert (tmp_path / "p.png").read_bytes()[:4] == b"\x89PNG"
