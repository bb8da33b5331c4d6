"""The experiment runner with the simulator: determinism, resuming, retries, replay.

The trials are one simulated second long (the operator has only just begun, so
every trial fails by the time limit): enough for the metrics of the master's
signals to differ from trial to trial and for the bytes to be compared.
"""

from __future__ import annotations

import dataclasses
import json

import pytest

from itcm.cli import main
from itcm.mapfile import load_map
from sim.commands.trial import trial_scenario
from sim.experiment.conditions import pipeline_conditions
from sim.experiment.protocol import ProtocolSettings, blocks
from sim.experiment.runner import run_experiment
from sim.experiment.trials import (
    PRACTICE,
    RECORDED,
    LoadedScene,
    Setup,
    loaded_scene,
    parts,
    run_block,
    run_one,
)
from sim.laser import LaserSettings
from tests.experiment_setup import ring_map_file, tiny_scenario
from tests.test_experiment_records import strict_loads


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tiny")
    path = tiny_scenario(folder)
    scenario = trial_scenario(str(path))
    map_path = ring_map_file(folder)
    _, _, conditions = pipeline_conditions(path, scenario, load_map(map_path))
    protocol = ProtocolSettings(participants=2, practice=0, repetitions=1, max_failures=0, seed=5)
    return path, map_path, scenario, protocol, conditions


def _setup(tiny, out, **protocol) -> Setup:
    _, _, scenario, base, conditions = tiny
    p = ProtocolSettings(**{**base.__dict__, **protocol})
    return Setup(scenario, p, LaserSettings(), conditions, out)


def test_interrupted_and_resumed_gives_the_same_trials_as_uninterrupted(tiny, tmp_path):
    whole = run_experiment(_setup(tiny, tmp_path / "a"), {}, progress=False)
    assert len(whole.rows) == 6 and {r.failure for r in whole.rows} == {"time limit 1 s"}
    moved = [r.cst for r in whole.rows if r.cst == r.cst]  # the pen moved (not NaN)
    assert len(moved) >= 2 and len(set(moved)) == len(moved)  # the trials differ
    assert all(0 < r.pose_error_m < 0.05 for r in whole.rows)
    files = [tmp_path / "a" / "experiment.json", *(tmp_path / "a").glob("trials/*/trial.json")]
    assert len(files) == 7 and all(strict_loads(f.read_text()) for f in files)
    expert = strict_loads(files[0].read_text())["conditions"][0]
    assert expert["name"] == "Expert" and expert["score"] is None  # no map score: null
    setup = _setup(tiny, tmp_path / "b")
    first = run_experiment(setup, {}, progress=False, only=blocks(setup.protocol)[:2])
    assert len(first.rows) == 2 and first.table_error
    # a trial cut off mid-way leaves a folder without trial.json: it is run again
    (tmp_path / "b" / "trials" / "p01-expert-00" / "bag").mkdir(parents=True)
    resumed = run_experiment(setup, {}, workers=2, progress=False)
    a, b = (tmp_path / x / "trials.csv" for x in "ab")
    assert a.read_bytes() == b.read_bytes()
    assert (tmp_path / "b" / "trials" / "p01-expert-00" / "trial.json").is_file()
    assert repr(resumed.rows) == repr(whole.rows)  # NaN-aware: NaN != NaN
    # a rerun of a finished experiment runs nothing and writes the same table
    stamp = {p: p.stat().st_mtime_ns for p in (tmp_path / "b" / "trials").glob("*/trial.json")}
    again = run_experiment(setup, {}, progress=False)
    assert repr(again.rows) == repr(resumed.rows)
    assert stamp == {p: p.stat().st_mtime_ns for p in stamp}
    assert a.read_bytes() == b.read_bytes()


def test_other_settings_in_the_same_folder_are_refused(tiny, tmp_path):
    run_experiment(_setup(tiny, tmp_path, participants=1), {}, progress=False, only=[])
    with pytest.raises(Exception, match="other settings"):
        run_experiment(_setup(tiny, tmp_path, seed=6), {}, progress=False, only=[])
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("x")
    with pytest.raises(Exception, match="holds no experiment"):
        run_experiment(_setup(tiny, tmp_path / "mine"), {}, progress=False, only=[])


def test_failed_recorded_trials_are_retried_and_counted(tiny, tmp_path):
    setup = _setup(tiny, tmp_path, practice=1, max_failures=1)
    block = blocks(setup.protocol)[0]
    records = run_block(setup, block)
    # one practice trial, then a failed recorded one retried once: 3 trials
    assert [(r["row"]["practice"], r["row"]["repetition"]) for r in records] == [
        (True, 0),
        (False, 0),
        (False, 1),
    ]
    assert [r["experiment"]["repetition"] for r in records] == [4, 5, 6]  # 3 familiarisation


def test_replay_reproduces_a_logged_trial(tiny, tmp_path, capsys):
    setup = _setup(tiny, tmp_path)
    record = run_block(setup, blocks(setup.protocol)[1])[0]
    folder = tmp_path / "trials" / blocks(setup.protocol)[1].trial_id(0)
    assert main(["replay", str(folder)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["identical"]
    assert (
        out["replayed"]["cst"] == record["row"]["cst"]
        and out["replayed"]["tct"] == record["row"]["tct"]
    )


def test_the_command_writes_the_trials_and_the_poses(tiny, tmp_path, capsys):
    path, map_path, *_ = tiny
    args = [
        "experiment",
        str(path),
        "--map",
        str(map_path),
        "--out",
        str(tmp_path / "e"),
        "--participants",
        "2",
        "--reps",
        "1",
        "--practice",
        "0",
        "--workers",
        "1",
        "--no-films",
        "--quiet",
        "--seed",
        "5",
    ]
    assert main(args) == 0
    assert "6 trials" in capsys.readouterr().out
    assert (tmp_path / "e" / "poses.png").read_bytes()[:4] == b"\x89PNG"
    assert main([*args[:-2], "--seed", "6"]) == 2  # other settings, no --overwrite


def _files(folder):
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_a_trial_in_a_used_scene_gives_the_bytes_of_one_in_a_fresh_scene(tiny, tmp_path):
    first, second = blocks(_setup(tiny, tmp_path).protocol)[:2]  # Expert, then ITCM-high
    alone = _setup(tiny, tmp_path / "alone")
    run_one(alone, second, 0)  # a scene of its own
    used = _setup(tiny, tmp_path / "used")
    scene = LoadedScene(used.scenario)
    try:
        run_one(used, first, 0, scene)  # from the other condition's pose, moved the arm
        run_one(used, second, 0, scene)
    finally:
        scene.close()
    trial = second.trial_id(0)
    a, b = (tmp_path / x / "trials" / trial for x in ("alone", "used"))
    assert (a / "trial.json").is_file() and (a / "bag").is_dir()
    assert _files(a) == _files(b)
    assert _files(a) != _files(tmp_path / "used" / "trials" / first.trial_id(0))


def test_the_recorded_parts_are_queued_before_the_practice_trials_one_by_one():
    todo = blocks(ProtocolSettings(participants=2))
    jobs = parts(todo, practice=3)
    assert [j.kind for j in jobs] == [RECORDED] * 6 + [PRACTICE] * 18
    assert [j.block for j in jobs] == todo + [b for b in todo for _ in range(3)]
    assert [j.trial for j in jobs[6:]] == [0, 1, 2] * 6
    assert parts(todo, practice=0) == jobs[:6]


def test_a_process_keeps_one_loaded_scene_per_scenario(tiny, tmp_path):
    setup = _setup(tiny, tmp_path)
    first = loaded_scene(setup.scenario)
    assert loaded_scene(dataclasses.replace(setup.scenario)) is first  # equal settings
    other = dataclasses.replace(
        setup.scenario, trial=dataclasses.replace(setup.scenario.trial, max_seconds=9.0)
    )
    assert first.at(setup.conditions[0].pose) is first.physics is not None
    second = loaded_scene(other)
    assert second is not first and first.physics is None  # the other one closed
    assert loaded_scene(other) is second
