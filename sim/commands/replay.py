"""`itcm replay DIR/trials/ID`: re-run a logged trial from its seed and settings.

The trial runs again from its trial.json (scenario as run, reached pose,
participant, repetition, seed) into a temporary bag; its metrics are printed as
strict JSON (null for a missing number) beside the logged ones, with whether they
are identical. Nothing in the trial's folder is changed.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import tempfile
from pathlib import Path

from itcm.errors import InvalidRecording
from sim.experiment.records import to_json, trial_row
from sim.experiment.trials import replay_inputs, score_trial
from sim.operator.trial import run_trial

COMPARED = ("success", "tct", "csa", "cst", "sal", "ldlj", "gripper_actions")


def replay(folder: Path) -> tuple[dict, dict]:
    """(logged row, replayed metrics) of the trial in `folder`."""
    path = folder / "trial.json"
    try:
        record = json.loads(path.read_text())
        logged = dataclasses.asdict(trial_row(record))
        scenario, pose, participant, n, seed = replay_inputs(record)
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise InvalidRecording(f"{path}: not an experiment trial ({err})") from err
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / "bag"
        rerun = run_trial(scenario, pose, participant, n, seed, bag)
        again = score_trial(rerun, bag, scenario.scene, pose)
    return logged, again


def _replay(args: argparse.Namespace) -> int:
    logged, again = replay(Path(args.trial))
    same = all(
        logged[k] == again[k] or (logged[k] != logged[k] and again[k] != again[k]) for k in COMPARED
    )
    print(
        to_json(
            {
                "replayed": again,
                "logged": {k: logged[k] for k in again if k in logged},
                "identical": same,
            }
        ),
        end="",
    )
    return 0 if same else 1


def add_replay_command(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "replay",
        help="re-run a trial of `itcm experiment` and print its metrics",
        description="Re-runs the trial in DIR/trials/ID from its logged seed and settings "
        "and prints its metrics beside the logged ones (exit 1 if they differ).",
    )
    p.add_argument("trial", help="a trial folder DIR/trials/ID of `itcm experiment`")
    p.set_defaults(func=_replay)
