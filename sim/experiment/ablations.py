"""Ablations: the same experiment with one part of the operator model switched off,
to see which mechanism drives each difference between the conditions.

- "frames": no frame mismatch (`FrameSettings.enabled` off: image directions map
  onto the pen perfectly, no mental-rotation time).
- "perception": no perception error (`PerceptionSettings.across_sd` and `along_sd`
  0: what is seen is seen where it is; what is hidden stays hidden).
- "workspace": no pen-workspace edge, the limit that clutching would lift. By
  default our master maps the pen absolutely and the operator does not clutch (it
  re-indexes only with `[master] indexing`, `sim.operator.workspace`), so "clutching
  off" has nothing to switch off; the workspace made `WORKSPACE_FACTOR` times larger
  is what perfect clutching would give (a target beyond the edge becomes reachable).

DIR/ablations.md: per variant (the full model first) and metric the mean of the
participant means per condition, the ANOVA's p and H1's p. DIR holds only the
variants' experiment folders and that table (`ABLATIONS_FOLDER`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path

from itcm import outputs
from itcm.atomic import atomic_path
from itcm.errors import InvalidSetting, ItcmError
from itcm.report import REPORT_METRICS, read_trials
from itcm.stats import CONDITIONS, analyse
from sim.operator.trial import TrialScenario

ABLATIONS: tuple[str, ...] = ("frames", "perception", "workspace")
FULL = "full"
WORKSPACE_FACTOR = 10.0
"""The pen's workspace is this many times larger in the "workspace" ablation (ours:
big enough that no target of the task lies beyond it)."""
TABLE_METRICS = ("tct", "csa", "cst", "sal")
TABLE_FILE = "ablations.md"


def _ablations_folder(path: Path) -> str | None:
    """None if `path` is a folder of an earlier (or interrupted) `--ablations` run:
    nothing in it but the variants' folders and the table."""
    if not path.is_dir():
        return "it is a file"
    known = {FULL, *ABLATIONS, TABLE_FILE}
    other = sorted(p.name for p in path.iterdir() if p.name not in known)
    if other:
        return f"it holds {other[:3]}, not only the variants' folders and {TABLE_FILE}"
    return None


ABLATIONS_FOLDER = outputs.OutputKind("ablations folder", (), _ablations_folder)
"""`--ablations`' DIR; a rerun into it resumes each variant (`sim.experiment.runner`)."""
_TITLE = "# Ablations: one operator model part off at a time"


def ablate(scenario: TrialScenario, name: str) -> TrialScenario:
    """`scenario` with the part `name` of the operator model off (`FULL`: as it is)."""
    op = scenario.operator
    if name == FULL:
        return scenario
    if name == "frames":
        op = dataclasses.replace(op, frames=dataclasses.replace(op.frames, enabled=False))
        return dataclasses.replace(scenario, operator=op)
    if name == "perception":
        seen = dataclasses.replace(op.perception, across_sd=0.0, along_sd=0.0)
        return dataclasses.replace(scenario, operator=dataclasses.replace(op, perception=seen))
    if name == "workspace":
        big = tuple(WORKSPACE_FACTOR * w for w in scenario.master.workspace)
        return dataclasses.replace(
            scenario, master=dataclasses.replace(scenario.master, workspace=big)
        )
    raise InvalidSetting(f"unknown ablation {name!r}; one of {', '.join(ABLATIONS)}")


def ablation_table(variants: Sequence[tuple[str, Path]]) -> str:
    """ablations.md from (variant, its trials.csv) pairs."""
    head = ["variant", "metric", *CONDITIONS, "ANOVA p", "H1 p", "H2 p"]
    lines = [
        _TITLE,
        "",
        "Mean of the participant means per condition; p of the repeated-measures ANOVA and "
        "of the one-tailed paired t-tests (Bonferroni), as `table.md`. "
        "frames: no frame mismatch; perception: no perception error; workspace: no pen "
        "workspace edge (what clutching would lift).",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for name, csv_path in variants:
        trials = read_trials(csv_path)
        for metric in TABLE_METRICS:
            label, unit = REPORT_METRICS[metric]
            try:
                a = analyse(trials, metric)
            except InvalidSetting as err:
                lines.append(f"| {name} | {label} [{unit}] | {err} |" + " |" * (len(head) - 3))
                continue
            cells = [f"{a.means[c].mean():.3g}" for c in CONDITIONS]
            ps = [a.anova.p, a.h1.p_bonferroni, a.h2.p_bonferroni]
            lines.append(
                f"| {name} | {label} [{unit}] | "
                + " | ".join(cells + [f"{v:.3f}" for v in ps])
                + " |"
            )
    return "\n".join(lines) + "\n"


def write_ablation_table(variants: Sequence[tuple[str, Path]], path: Path) -> None:
    """Write `ablation_table` to `path` atomically; an existing file is replaced only if
    it is an earlier ablation table."""
    if path.exists():
        with path.open() as f:
            if f.readline().rstrip("\n") != _TITLE:
                raise ItcmError(f"{path} exists and is not an ablation table: not replaced")
    with atomic_path(path, ".md") as tmp:
        tmp.write_text(ablation_table(variants))
