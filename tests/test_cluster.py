"""The same work on a local Ray instance (2 CPUs) as on local processes: same bytes.

Skipped, with the reason, when Ray (the `[cluster]` extra) is not installed; CI
installs it (`make install`), so `make test` runs these.
"""

from __future__ import annotations

import os
import signal
import sqlite3
import time
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag2 import Reader

from itcm.cli import main
from itcm.errors import ItcmError
from itcm.executor import map_tasks
from itcm.kinematic_map import KinematicMapSettings, build_kinematic_map
from itcm.mapfile import load_map
from sim.recorder import RecordSettings, record, retried_shard, shard_paths
from sim.scene import SceneSettings

ROOT = Path(__file__).resolve().parents[1]
SCENE = SceneSettings()
SHORT = RecordSettings(minutes=0.2, shards=2, workers=2)
SMALL = KinematicMapSettings(method="samples", samples=12_000, batch=4_000, seed=3)

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def ray():
    """One local Ray instance of 2 CPUs for the module; its workers import this tree."""
    ray = pytest.importorskip("ray", reason="Ray is not installed (pip install '.[cluster]')")
    with pytest.MonkeyPatch.context() as mp:
        path = os.environ.get("PYTHONPATH")
        mp.setenv("PYTHONPATH", str(ROOT) if not path else f"{ROOT}{os.pathsep}{path}")
        ray.init(num_cpus=2, log_to_driver=False, include_dashboard=False)
    yield ray
    ray.shutdown()


def bag_contents(bag: Path) -> tuple[list[tuple], list[tuple]]:
    """(topic, timestamp, serialised bytes) of every message of the bag's database in
    write order, and (topic, type, count) of its metadata."""
    (db,) = bag.glob("*.db3")
    con = sqlite3.connect(db)
    try:
        rows = con.execute(
            "SELECT t.name, m.timestamp, m.data FROM messages m "
            "JOIN topics t ON t.id = m.topic_id ORDER BY m.id"
        ).fetchall()
    finally:
        con.close()
    with Reader(bag) as reader:
        meta = sorted((c.topic, c.msgtype, c.msgcount) for c in reader.connections)
    return rows, meta


def test_sharded_recording_on_ray_equals_the_local_one(ray, tmp_path):
    local = record(SCENE, SHORT, tmp_path / "local", show_progress=False)
    remote = record(SCENE, SHORT, tmp_path / "ray", show_progress=False, cluster="ray")
    for a, b in zip(
        shard_paths(tmp_path / "local", 2), shard_paths(tmp_path / "ray", 2), strict=True
    ):
        rows_a, meta_a = bag_contents(a)
        rows_b, meta_b = bag_contents(b)
        assert len(rows_a) > 0 and rows_a == rows_b
        assert meta_a == meta_b
    assert [(r.joint_states, r.master_samples, r.sim_seconds) for r in local] == [
        (r.joint_states, r.master_samples, r.sim_seconds) for r in remote
    ]
    # 0.2 min at 50 Hz in two shards
    assert sum(r.joint_states for r in remote) == round(60 * SHORT.minutes * SHORT.joint_state_hz)
    assert not (tmp_path / "ray.partial").exists()


def test_kinematic_map_on_ray_equals_the_local_one(ray):
    local = build_kinematic_map("ihcm", SMALL, workers=1)
    remote = build_kinematic_map("ihcm", SMALL, cluster="ray")
    assert len(local.cells) > 100
    np.testing.assert_array_equal(local.cells, remote.cells)
    for name in ("score", "manip", "visib", "T_tcp_base"):
        np.testing.assert_array_equal(getattr(local, name), getattr(remote, name))
    assert local.meta == remote.meta


def test_kinematic_map_command_takes_the_cluster(ray, tmp_path, capsys):
    args = ["kinematic-map", "--kind", "icm", "--method", "samples", "--samples", "8000"]
    assert main([*args, "--workers", "1", "--out", str(tmp_path / "a.npz")]) == 0
    assert main([*args, "--cluster", "ray", "--out", str(tmp_path / "b.npz")]) == 0
    a, b = load_map(tmp_path / "a.npz"), load_map(tmp_path / "b.npz")
    np.testing.assert_array_equal(a.cells, b.cells)
    np.testing.assert_array_equal(a.score, b.score)
    with pytest.raises(SystemExit) as err:
        main([*args, "--cluster", "spark", "--out", str(tmp_path / "c.npz")])
    assert err.value.code == 2 and "'spark'" in capsys.readouterr().err


def _die_first_time(job: tuple[str, int]) -> int:
    """x², after killing its own worker process (SIGKILL) the first time it runs."""
    marker, x = Path(job[0]), job[1]
    if not marker.exists():
        marker.write_text(str(os.getpid()))
        os.kill(os.getpid(), signal.SIGKILL)
    return x * x


def test_a_killed_worker_is_retried_and_the_result_is_unchanged(ray, tmp_path):
    jobs = [(str(tmp_path / f"killed_{x}"), x) for x in (3, 4, 5)]
    assert list(map_tasks(_die_first_time, jobs, workers=2, cluster="ray")) == [9, 16, 25]
    assert all(Path(m).exists() for m, _ in jobs)  # each task did die once
    lost = [(str(tmp_path / "no_retry"), 6)]
    with pytest.raises(ItcmError, match="lost"):
        list(map_tasks(_die_first_time, lost, workers=2, cluster="ray", max_retries=0))


def test_a_retried_shard_drops_the_lost_attempt_and_keeps_a_closed_bag(tmp_path):
    """What a lost shard task leaves (`path.partial/`) does not stop its retry, which
    records the same bag; a closed bag is kept as it is and counted."""
    settings = RecordSettings(minutes=0.05, shards=2, master_log=False)
    clean = retried_shard(SCENE, settings, 1, tmp_path / "clean")
    path = tmp_path / "retried"
    (tmp_path / "retried.partial" / "retried").mkdir(parents=True)
    (tmp_path / "retried.partial" / "retried" / "retried.db3").write_bytes(b"half a bag")
    again = retried_shard(SCENE, settings, 1, path)
    assert not (tmp_path / "retried.partial").exists()
    assert bag_contents(path) == bag_contents(tmp_path / "clean")
    before = (path / "retried.db3").read_bytes()
    kept = retried_shard(SCENE, settings, 1, path)
    assert (path / "retried.db3").read_bytes() == before
    assert (kept.joint_states, kept.sim_seconds) == (clean.joint_states, clean.sim_seconds)
    assert again.joint_states == clean.joint_states > 0


def test_an_interrupted_recording_on_ray_keeps_its_closed_shards(ray, tmp_path):
    """Ctrl-C (here SIGALRM raising KeyboardInterrupt once both shards have had their
    bags open for 2 s) stops the Ray shards through the stop marker; their bags are closed and
    moved onto `out` with what they hold."""
    settings = RecordSettings(minutes=10.0, shards=2, master_log=False)
    begun = [tmp_path / "run.partial" / f"shard_00{i}.partial" for i in (0, 1)]

    seen: list[float] = []
    # One Ctrl-C: the timer keeps firing while the shards close (> 0.5 s under load),
    # and a second KeyboardInterrupt would cut the wait short ("a shard was not closed").
    raised: list[bool] = []

    def interrupt(signum, frame):
        if not raised and all(p.exists() for p in begun):
            seen.append(time.monotonic())
            if seen[-1] - seen[0] >= 2.0:  # both recording for 2 s
                raised.append(True)
                raise KeyboardInterrupt

    previous = signal.signal(signal.SIGALRM, interrupt)
    signal.setitimer(signal.ITIMER_REAL, 1.0, 0.5)
    try:
        with pytest.raises(KeyboardInterrupt):
            record(SCENE, settings, tmp_path / "run", show_progress=False, cluster="ray")
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    assert not (tmp_path / "run.partial").exists()
    assert sorted(p.name for p in (tmp_path / "run").iterdir()) == [
        "itcm-output.json",
        "shard_000",
        "shard_001",
    ]
    for bag in shard_paths(tmp_path / "run", 2):
        rows, meta = bag_contents(bag)
        # begun, and stopped long before its 300 s (15 000 joint states) were done
        assert 0 < len(rows) < 15_000 and meta == [("/joint_states", meta[0][1], len(rows))]


def test_an_experiment_on_ray_equals_the_local_trials_csv(ray, tmp_path):
    """Two participants, one recorded repetition each per condition (1-s trials): the
    blocks as Ray tasks give the bytes of the local run's trials.csv."""
    from sim.commands.trial import trial_scenario
    from sim.experiment.conditions import pipeline_conditions
    from sim.experiment.protocol import ProtocolSettings
    from sim.experiment.runner import run_experiment
    from sim.experiment.trials import Setup
    from sim.laser import LaserSettings
    from tests.experiment_setup import ring_map_file, tiny_scenario

    path = tiny_scenario(tmp_path)
    scenario = trial_scenario(str(path))
    _, _, conditions = pipeline_conditions(path, scenario, load_map(ring_map_file(tmp_path)))
    protocol = ProtocolSettings(participants=2, practice=0, repetitions=1, max_failures=0, seed=5)
    runs = {}
    for where, cluster in (("local", None), ("ray", "ray")):
        out = tmp_path / where
        setup = Setup(scenario, protocol, LaserSettings(), conditions, out)
        runs[where] = run_experiment(setup, {}, workers=2, progress=False, cluster=cluster)
    assert len(runs["local"].rows) == 6
    local, remote = (tmp_path / w / "trials.csv" for w in ("local", "ray"))
    assert local.read_bytes() == remote.read_bytes()
