"""Run the experiment into a folder, resumably, and write what is written from it.

DIR/experiment.json (strict JSON: null for a missing number, `records`): the
settings (scenario as run, protocol, laser, conditions, ablation); a rerun into
DIR with the same settings resumes (finished trials are loaded, not run again),
other settings are refused unless `overwrite` (which removes the earlier
trials). DIR/trials/ID/: one folder per trial (`trials`).
DIR/trials.csv (`itcm.report.write_trials`), DIR/table.md, table.csv and the
figures (`itcm.report.write_report`), DIR/poses.png and DIR/films/ (`films`).

A block's (a participant's trials of one condition) recorded trials and each of its
practice trials are the units of work (`trials.parts`: the recorded parts first),
through `itcm.executor.execute` (local processes or Ray tasks); the recorded trials
of a block run in order, since whether a further recorded repetition is needed
depends on the outcome of the last. Each process keeps its loaded scene from part to
part (`trials.loaded_scene`).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import shutil
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from itcm import outputs
from itcm.atomic import atomic_path
from itcm.errors import InvalidSetting, ItcmError
from itcm.executor import execute
from itcm.report import TrialRow, read_trials, write_report, write_trials
from sim.experiment.protocol import Block, blocks
from sim.experiment.records import strict, to_json, trial_row
from sim.experiment.trials import Setup, parts, run_part

SETTINGS_FILE = "experiment.json"


@dataclass(frozen=True)
class Outcome:
    """What an experiment run gives back.

    Attributes:
        records: every trial's record, sorted by participant, order and index.
        rows: their `TrialRow`s in the same order.
        table_error: why no table was written ("" if it was).
        sim_seconds: simulated time of all trials [s].
    """

    records: list[dict[str, Any]]
    rows: list[TrialRow]
    table_error: str
    sim_seconds: float


def settings_record(setup: Setup, extra: dict[str, Any]) -> dict[str, Any]:
    """experiment.json's content: the setup's settings as plain JSON values."""
    data = {
        "scenario": dataclasses.asdict(setup.scenario),
        "protocol": dataclasses.asdict(setup.protocol),
        "laser": dataclasses.asdict(setup.laser),
        "conditions": [dataclasses.asdict(c) for c in setup.conditions],
        **extra,
    }
    return json.loads(json.dumps(strict(data)))


def _canonical(value: Any) -> str:
    """JSON text of `value` with sorted keys, NaN as null (an experiment.json written
    before null replaced NaN compares equal)."""
    return json.dumps(strict(value), sort_keys=True)


def _experiment_folder(path: Path) -> str | None:
    if path.is_dir() and ((path / SETTINGS_FILE).is_file() or not any(path.iterdir())):
        return None
    return f"it holds no {SETTINGS_FILE}"


EXPERIMENT = outputs.OutputKind("experiment folder", (), _experiment_folder)


def prepare(out: Path, settings: dict[str, Any], overwrite: bool) -> None:
    """Make `out` ready: new, or an earlier run of the same settings (resume), or with
    `overwrite` an earlier experiment of other settings (its trials removed).

    Raises:
        ItcmError: `out` holds something else, or other settings without `overwrite`.
    """
    marker = out / SETTINGS_FILE
    if out.exists() and not marker.is_file():
        if any(out.iterdir()):
            raise ItcmError(f"{out} exists and holds no experiment ({SETTINGS_FILE}): not used")
    elif marker.is_file():
        try:
            earlier = json.loads(marker.read_text())
        except (OSError, ValueError) as err:
            raise ItcmError(f"{marker}: unreadable ({err}); not resuming") from err
        if _canonical(earlier) != _canonical(settings):
            if not overwrite:
                changed = sorted(
                    k
                    for k in settings.keys() | earlier.keys()
                    if _canonical(settings.get(k)) != _canonical(earlier.get(k))
                )
                raise ItcmError(
                    f"{out} holds an experiment with other settings ({', '.join(changed)}); "
                    "pass --overwrite to replace it"
                )
            for earlier_output in ("trials", "films"):
                shutil.rmtree(out / earlier_output, ignore_errors=True)
    out.mkdir(parents=True, exist_ok=True)
    with atomic_path(marker, ".json") as tmp:
        tmp.write_text(to_json(settings))


def run_experiment(
    setup: Setup,
    extra: dict[str, Any],
    workers: int = 1,
    overwrite: bool = False,
    progress: bool = True,
    only: Sequence[Block] | None = None,
    cluster: str | None = None,
) -> Outcome:
    """Run (or resume) the experiment of `setup` into `setup.out`; write trials.csv and
    Table 2 with its figures.

    Args:
        extra: further identity for experiment.json (the map's digest, the ablation).
        workers: local processes (1: this one).
        cluster: run the blocks as Ray tasks there (`itcm.executor`); None: local.
        only: run just these blocks (an interrupted run, for tests); default all.
    """
    out = setup.out
    # the folder may be an earlier experiment's (a resume); prepare refuses other
    # settings without --overwrite: what follows resumes or replaces inside it
    with outputs.claimed([(out, EXPERIMENT)], overwrite=True):
        prepare(out, settings_record(setup, extra), overwrite)
        return _run(setup, out, workers, progress, only, cluster)


def _run(
    setup: Setup,
    out: Path,
    workers: int,
    progress: bool,
    only: Sequence[Block] | None,
    cluster: str | None,
) -> Outcome:
    todo = list(only) if only is not None else blocks(setup.protocol)
    p = setup.protocol
    bar = tqdm(
        total=len(todo) * (p.practice + p.repetitions),
        unit="trial",
        disable=not progress,
        desc="experiment",
    )
    records: list[dict[str, Any]] = []
    with bar:
        parts_done = execute(
            functools.partial(run_part, setup), parts(todo, p.practice), workers, cluster=cluster
        )
        for _, done in parts_done:
            records.extend(done)
            bar.update(len(done))
    records.sort(
        key=lambda r: (r["row"]["participant"], r["row"]["order"], r["experiment"]["index"])
    )
    rows = [trial_row(r) for r in records]
    csv_path = out / "trials.csv"
    if csv_path.exists():
        read_trials(csv_path)  # refuses to replace what is not a trials table
    write_trials(rows, csv_path)
    table_error = ""
    try:
        write_report(read_trials(csv_path), out, overwrite=True)
    except InvalidSetting as err:
        table_error = str(err)
    return Outcome(records, rows, table_error, sum(float(r["sim_seconds"]) for r in records))
