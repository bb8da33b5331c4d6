"""One trial of the experiment: place the robot, run `itcm trial`'s runner, score the bag.

A trial's folder is that of `itcm trial` (trial.json, bag/) with, in trial.json,
what the experiment adds: `experiment` (participant, condition, order, index,
practice, the operator's repetition number, the seed, the condition's and the
reached pose, the pose error), `row` (its `itcm.report.TrialRow`) and `replay`
(the trial scenario as run, so `itcm replay` needs nothing else). trial.json is
strict JSON (null for a missing number, `sim.experiment.records`), written last
and atomically: a folder without it is an unfinished trial.
"""

from __future__ import annotations

import dataclasses
import json
import math
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from itcm.atomic import atomic_path
from itcm.errors import ItcmError
from itcm.metrics import bag_metrics
from itcm.report import TrialRow
from itcm.settings import from_dict
from itcm.taskmap import BasePose
from sim.experiment.conditions import Condition
from sim.experiment.positioning import place_robot
from sim.experiment.protocol import Block, ProtocolSettings, laser_rng
from sim.experiment.records import nan_if_none, strict, to_json
from sim.laser import LaserSettings
from sim.operator.trial import TrialScenario, resolve_pose, run_trial
from sim.physics import Physics
from sim.scene import SceneSettings

PLACE_HEIGHT = 0.45
"""The place position lies 0.45 cup heights above the table top: the cup's grasp
height, as `sim.operator.trial.run_trial` measures tct from."""


@dataclass(frozen=True)
class Setup:
    """What every trial of one experiment shares (picklable, for the worker processes).

    Attributes:
        scenario: the trial scenario (with an ablation applied, if any).
        protocol: the protocol; laser: the base laser.
        conditions: the three conditions; out: the experiment's folder.
    """

    scenario: TrialScenario
    protocol: ProtocolSettings
    laser: LaserSettings
    conditions: tuple[Condition, ...]
    out: Path

    def condition(self, name: str) -> Condition:
        """The condition called `name`."""
        return next(c for c in self.conditions if c.name == name)


def place_in_base(scene: SceneSettings, pose: BasePose) -> np.ndarray:
    """(3,) place position in `base_footprint` [m] with the base at `pose` (world)."""
    p = np.array([*scene.place_xy, scene.table.height + scene.cup.height * PLACE_HEIGHT, 1.0])
    return np.linalg.solve(pose.matrix(), p)[:3]


def score_trial(record: dict[str, Any], bag: Path, scene: SceneSettings, pose: BasePose) -> dict:
    """The metrics of a trial's bag (`itcm.metrics.bag_metrics`) as `TrialRow` fields.

    A bag whose pen never moved has no SPARC or LDLJ: its metrics are NaN, the
    failure says why.
    """
    try:
        m = bag_metrics(bag, place_in_base(scene, pose)).as_dict()
    except ItcmError as err:
        nan = math.nan
        m = dict.fromkeys(("csa", "cst", "sal", "ldlj"), nan) | {"failure": str(err)}
        m |= dict.fromkeys(("tct", "approach_s", "transfer_s", "retreat_s"), None)
        m["gripper_actions"] = 0
    failure = record["failure"] or ""
    if failure == "" and m["failure"]:
        failure = f"bag: {m['failure']}"
    m.pop("failure")
    return {"success": failure == "", "failure": failure, **m}


class LoadedScene:
    """The scene the trials of one process run in (`loaded_scene`), loaded at the first
    trial that runs and kept with its renderers: compiling the scene costs ~0.1 s, the
    head camera's renderer (its GL context, the meshes and the shadow map uploaded)
    ~0.8 s of software GL, a sixth of the CPU time of the default experiment's average
    trial (42 s simulated at 8× real time). Each trial resets the scene to its own
    pose (`run_trial`'s `physics`), so a trial gives the same bytes whatever ran
    before it."""

    def __init__(self, scenario: TrialScenario) -> None:
        self.scenario = scenario
        self.physics: Physics | None = None

    def at(self, pose: BasePose) -> Physics:
        """The loaded scene (built for `pose` if not loaded yet)."""
        if self.physics is None:
            self.physics = Physics(resolve_pose(pose, self.scenario))
        return self.physics

    def close(self) -> None:
        if self.physics is not None:
            self.physics.close()
            self.physics = None


def run_one(setup: Setup, block: Block, j: int, scene: LoadedScene | None = None) -> dict[str, Any]:
    """Run trial j of `block` (or load it if its folder holds a finished trial).

    Args:
        scene: the block's loaded scene to run in (default: a new one for this trial).

    Returns:
        The trial's record (trial.json's content).
    """
    folder = setup.out / "trials" / block.trial_id(j)
    done = folder / "trial.json"
    if done.is_file():
        return strict(json.loads(done.read_text()))
    if folder.exists():
        shutil.rmtree(folder)  # an unfinished trial of an earlier run: its bag is partial
    folder.mkdir(parents=True)
    p = setup.protocol
    n = block.repetition(p, j)
    condition = setup.condition(block.condition)
    placed = place_robot(
        condition, setup.scenario.scene, setup.laser, laser_rng(p.seed, block.participant, n)
    )
    own = scene is None
    scene = scene or LoadedScene(setup.scenario)
    try:
        record = run_trial(
            setup.scenario,
            placed.pose,
            block.participant,
            n,
            p.seed,
            folder / "bag",
            physics=scene.at(placed.pose),
        )
    finally:
        if own:
            scene.close()
    practice = j < p.practice
    fields = score_trial(record, folder / "bag", setup.scenario.scene, placed.pose)
    row = TrialRow(
        participant=block.participant,
        condition=block.condition,
        order=block.order,
        repetition=j if practice else j - p.practice,
        practice=practice,
        pose_error_m=placed.error_m,
        pose_error_rad=placed.error_rad,
        **fields,
    )
    record["pose"] = condition.slug
    record["experiment"] = {
        "participant": block.participant,
        "condition": block.condition,
        "order": block.order,
        "index": j,
        "practice": practice,
        "repetition": n,
        "seed": p.seed,
        "condition_pose": dataclasses.asdict(condition),
        "reached_pose": dataclasses.asdict(placed.pose),
        "task_estimate": list(placed.task_estimate),
        "pose_error_m": placed.error_m,
        "pose_error_rad": placed.error_rad,
    }
    record["row"] = dataclasses.asdict(row)
    record["replay"] = {"scenario": dataclasses.asdict(setup.scenario)}
    record = strict(record)
    with atomic_path(done, ".json") as tmp:
        tmp.write_text(to_json(record))
    return record


PRACTICE = "practice"
RECORDED = "recorded"


@dataclass(frozen=True)
class Part:
    """A job: one practice trial of a block, or all its recorded ones. Apart they are
    independent (whether a recorded trial runs depends on the recorded ones before it
    only, and every trial's seeds on its index), so they run as separate jobs.

    Attributes:
        block: the block; kind: `PRACTICE` or `RECORDED`.
        trial: the practice trial's index j (a recorded part starts at `practice`).
    """

    block: Block
    kind: str
    trial: int = 0


def parts(todo: list[Block], practice: int) -> list[Part]:
    """The jobs of `todo`: every recorded part first, then each of the `practice` practice
    trials of each block on its own (the recorded parts' lengths depend on their
    failures; the practice trials, one trial each, fill the end, so no worker idles
    longer than about one trial while the other runs a last long part)."""
    recorded = [Part(b, RECORDED) for b in todo]
    return recorded + [Part(b, PRACTICE, j) for b in todo for j in range(practice)]


_kept: list[LoadedScene] = []  # this process's scene (`loaded_scene`), at most one


def loaded_scene(scenario: TrialScenario) -> LoadedScene:
    """This process's `LoadedScene` of `scenario`: loaded at its first trial and kept
    for the parts that follow in this process (any block's: each trial resets it to
    its own pose, `LoadedScene`); a scene of another scenario is closed first."""
    if _kept and _kept[0].scenario != scenario:
        _kept.pop().close()
    if not _kept:
        _kept.append(LoadedScene(scenario))
    return _kept[0]


def run_part(setup: Setup, part: Part) -> list[dict[str, Any]]:
    """The trials of one part in this process's loaded scene: its practice trial; or the
    recorded ones in order until `repetitions` succeeded or `max_failures` failed."""
    p = setup.protocol
    scene = loaded_scene(setup.scenario)
    if part.kind == PRACTICE:
        return [run_one(setup, part.block, part.trial, scene)]
    records, successes, failures = [], 0, 0
    j = p.practice
    while successes < p.repetitions and failures <= p.max_failures:
        record = run_one(setup, part.block, j, scene)
        records.append(record)
        successes += bool(record["row"]["success"])
        failures += not record["row"]["success"]
        j += 1
    return records


def run_block(setup: Setup, block: Block) -> list[dict[str, Any]]:
    """All trials of one block in order: the practice ones, then recorded ones until
    `repetitions` succeeded or `max_failures` failed (`run_part`)."""
    practice = [Part(block, PRACTICE, j) for j in range(setup.protocol.practice)]
    return [r for part in (*practice, Part(block, RECORDED)) for r in run_part(setup, part)]


def replay_inputs(record: dict[str, Any]) -> tuple[TrialScenario, BasePose, int, int, int]:
    """(scenario, reached pose, participant, repetition n, seed) of a logged trial."""
    e = record["experiment"]
    scenario = from_dict(TrialScenario, record["replay"]["scenario"], "trial.json: replay.scenario")
    pose = BasePose(**{**e["reached_pose"], "score": nan_if_none(e["reached_pose"]["score"])})
    return scenario, pose, int(e["participant"]), int(e["repetition"]), int(e["seed"])
