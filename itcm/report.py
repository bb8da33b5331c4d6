"""The experiment's trials table, and what is written from it: Table 2 and Fig. 9/11.

`TrialRow` / `TRIAL_COLUMNS` are the schema of `trials.csv` (one row per trial, the
experiment runner writes it with `write_trials`); `write_report` turns such a table
into `DIR/table.md` + `DIR/table.csv` (the layout of the thesis' Table 2: per metric
the mean (sd) of the participant means per condition, the repeated-measures ANOVA's
F and p, the post-hoc p (Bonferroni) and r of H1 and H2) and one figure per metric
like the thesis' Fig. 9/11 (per participant and condition the mean of the recorded
repetitions with its 95 % confidence interval, the repetitions as dots).

An output that exists is replaced only with `overwrite=True`, and only if it holds
an earlier output of the same kind (a table of this layout, a PNG); writes are
atomic (`itcm.atomic.atomic_path`).
"""

from __future__ import annotations

import csv
import dataclasses
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from scipy import stats

from itcm.atomic import atomic_path
from itcm.errors import InvalidRecording, ItcmError
from itcm.metrics import TrialMetrics
from itcm.stats import CONDITIONS, MetricAnalysis, analyse


@dataclass(frozen=True)
class TrialRow:
    """One trial of the experiment: one row of `trials.csv`.

    Attributes:
        participant: simulated participant, 0 … N-1.
        condition: "Expert", "ITCM-high" or "ITCM-low" (`itcm.stats.CONDITIONS`).
        order: position of the condition in the participant's order, 1 … 3.
        repetition: index of the trial within (participant, condition, practice),
            failed trials included, from 0.
        practice: a practice (familiarisation) trial, left out of the analysis.
        success: the cup ended inside the place circle and the trial completed.
        failure: why not ("" on success): the bag's reason (`TrialMetrics.failure`)
            or the simulator's ("cup fell", "out of reach", ...).
        tct, csa, cst, sal, ldlj, approach_s, transfer_s, retreat_s,
            gripper_actions: the metrics (`itcm.metrics.TrialMetrics`; s, rad, m,
            dimensionless, dimensionless, s, s, s, count); empty where None.
        pose_error_m: distance of the base from the condition's pose when the
            trial started [m] (the laser's positioning error).
        pose_error_rad: its yaw error [rad].
    """

    participant: int
    condition: str
    order: int
    repetition: int
    practice: bool
    success: bool
    failure: str
    tct: float | None
    csa: float
    cst: float
    sal: float
    ldlj: float
    approach_s: float | None
    transfer_s: float | None
    retreat_s: float | None
    gripper_actions: int
    pose_error_m: float
    pose_error_rad: float

    @classmethod
    def from_metrics(
        cls,
        *,
        participant: int,
        condition: str,
        order: int,
        repetition: int,
        practice: bool,
        success: bool,
        failure: str,
        metrics: TrialMetrics,
        pose_error_m: float,
        pose_error_rad: float,
    ) -> TrialRow:
        """A row from a trial's metrics and what the runner knows of it."""
        return cls(
            participant=participant,
            condition=condition,
            order=order,
            repetition=repetition,
            practice=practice,
            success=success,
            failure=failure,
            pose_error_m=pose_error_m,
            pose_error_rad=pose_error_rad,
            **{k: v for k, v in metrics.as_dict().items() if k != "failure"},
        )


TRIAL_COLUMNS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(TrialRow))
"""The columns of `trials.csv`, in order."""

# metric → (label, unit) of the table and the figures; the rows of Table 2
REPORT_METRICS: dict[str, tuple[str, str]] = {
    "tct": ("task completion time", "s"),
    "csa": ("cumulative steering angle", "rad"),
    "cst": ("cumulative steering translation", "m"),
    "sal": ("spectral arc length (SPARC)", "-"),
    "ldlj": ("log dimensionless jerk", "-"),
    "approach_s": ("approach time", "s"),
    "transfer_s": ("transfer time", "s"),
    "retreat_s": ("retreat time", "s"),
    "gripper_actions": ("gripper actions", "count"),
}
_BOOL = {"True": True, "False": False, "true": True, "false": False, "1": True, "0": False}
_PNG = b"\x89PNG\r\n\x1a\n"
_TABLE_TITLE = "# Results per condition (participant means)"


def write_trials(rows: Iterable[TrialRow], path: str | Path) -> None:
    """Write `trials.csv` atomically: a header of `TRIAL_COLUMNS`, one row per trial.

    Floats are written with `repr` (shortest round-trip form), None as an empty
    field, so the same trials give the same bytes.
    """

    def cell(v: object) -> str:
        if v is None:
            return ""
        if isinstance(v, float | np.floating):
            return repr(float(v))  # numpy 2's repr of np.float64 names the type
        return str(bool(v)) if isinstance(v, np.bool_) else str(v)

    with atomic_path(path) as tmp, tmp.open("w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(TRIAL_COLUMNS)
        for row in rows:
            w.writerow([cell(getattr(row, c)) for c in TRIAL_COLUMNS])


def read_trials(path: str | Path) -> pd.DataFrame:
    """`trials.csv` as a table with the types of `TrialRow` (NaN where empty).

    Raises:
        InvalidRecording: the file is missing, its header is not `TRIAL_COLUMNS`,
            or a value does not parse.
    """
    path = Path(path)
    try:
        table = pd.read_csv(path, dtype={"failure": str}, keep_default_na=False, na_values=[""])
    except (OSError, ValueError, pd.errors.ParserError) as err:
        raise InvalidRecording(f"{path}: not a readable trials table: {err}") from err
    if tuple(table.columns) != TRIAL_COLUMNS:
        raise InvalidRecording(
            f"{path}: columns {list(table.columns)}; a trials table has {list(TRIAL_COLUMNS)}"
        )
    table["failure"] = table["failure"].fillna("")
    for col in ("practice", "success"):
        values = table[col].astype(str)
        bad = ~values.isin(_BOOL)
        if bad.any():
            raise InvalidRecording(
                f"{path}: {col} in row {int(np.flatnonzero(bad)[0]) + 2} is "
                f"{values[bad].iloc[0]!r}, not True/False"
            )
        table[col] = values.map(_BOOL).astype(bool)
    return table


def mean_ci95(x: Sequence[float] | np.ndarray) -> tuple[float, float, float]:
    """Mean and the two ends of its 95 % confidence interval (Student's t, n − 1 df).

    One value, or all equal values, give an interval of zero width.
    """
    x = np.asarray(x, float)
    m = float(x.mean())
    if x.size < 2 or np.ptp(x) == 0:
        return m, m, m
    lo, hi = stats.t.interval(0.95, x.size - 1, loc=m, scale=stats.sem(x))
    return m, float(lo), float(hi)


def _fmt(v: float, digits: int = 3) -> str:
    return "–" if not math.isfinite(v) else f"{v:.{digits}g}"


def _p(v: float) -> str:
    return "–" if not math.isfinite(v) else "< 0.001" if v < 0.001 else f"{v:.3f}"


def _least(values: Sequence[float]) -> float:
    """The smallest finite value (NaN if none is)."""
    finite = [v for v in values if math.isfinite(v)]
    return min(finite) if finite else math.nan


def table_rows(analyses: Sequence[MetricAnalysis]) -> list[dict[str, object]]:
    """One dict per metric: the columns of `table.csv`."""
    rows = []
    for a in analyses:
        row: dict[str, object] = {"metric": a.metric, "unit": REPORT_METRICS[a.metric][1]}
        for c in CONDITIONS:
            row[f"{c} mean"] = float(a.means[c].mean())
            row[f"{c} sd"] = float(a.means[c].std(ddof=1))
        row.update(
            {
                "F": a.anova.f,
                "df1": a.anova.df1,
                "df2": a.anova.df2,
                "p": a.anova.p,
                "H1 t": a.h1.t,
                "H1 p": a.h1.p_bonferroni,
                "H1 r": a.h1.r,
                "H2 t": a.h2.t,
                "H2 p": a.h2.p_bonferroni,
                "H2 r": a.h2.r,
            }
        )
        for c in CONDITIONS:
            row[f"{c} K-S p"] = a.normality[c].ks_p
            row[f"{c} Lilliefors p"] = a.normality[c].lilliefors_p
        rows.append(row)
    return rows


def table_markdown(analyses: Sequence[MetricAnalysis]) -> str:
    """Table 2 of the thesis as Markdown: mean (sd) per condition, ANOVA, H1, H2."""
    n = len(analyses[0].means) if analyses else 0
    head = [
        "metric",
        *CONDITIONS,
        f"F({analyses[0].anova.df1}, {analyses[0].anova.df2})" if analyses else "F",
        "p",
        "H1 p",
        "H1 r",
        "H2 p",
        "H2 r",
        "normality p (K-S / Lilliefors)",
    ]
    lines = [
        _TABLE_TITLE,
        "",
        f"{n} participants; mean (sd) of the participant means. H1: ITCM-high better than "
        "ITCM-low; H2 tested against its negation, ITCM-high worse than Expert (H2 stands "
        "unless that p is small). One-tailed paired t-tests, p Bonferroni-corrected (×2); "
        "r = t / √(t² + df). Normality: the smallest p over the conditions.",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for a in analyses:
        label, unit = REPORT_METRICS[a.metric]
        cells = [f"{label} [{unit}]"]
        for c in CONDITIONS:
            cells.append(f"{_fmt(a.means[c].mean())} ({_fmt(a.means[c].std(ddof=1), 2)})")
        cells += [
            _fmt(a.anova.f),
            _p(a.anova.p),
            _p(a.h1.p_bonferroni),
            _fmt(a.h1.r, 2),
            _p(a.h2.p_bonferroni),
            _fmt(a.h2.r, 2),
            f"{_p(_least([n.ks_p for n in a.normality.values()]))} / "
            f"{_p(_least([n.lilliefors_p for n in a.normality.values()]))}",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _writable(path: Path, overwrite: bool, same_kind: bool) -> None:
    if not path.exists():
        return
    if not overwrite:
        raise ItcmError(f"{path} exists; pass --overwrite to replace it")
    if not same_kind:
        raise ItcmError(f"{path} exists and is not an earlier report output; not replacing it")


def _is_table_csv(path: Path) -> bool:
    try:
        with path.open(newline="") as f:
            return next(csv.reader(f), [])[:2] == ["metric", "unit"]
    except (OSError, UnicodeDecodeError):
        return False


def _is_table_md(path: Path) -> bool:
    try:
        with path.open() as f:
            return f.readline().rstrip("\n") == _TABLE_TITLE
    except (OSError, UnicodeDecodeError):
        return False


def _is_png(path: Path) -> bool:
    try:
        return path.is_file() and path.read_bytes()[:8] == _PNG
    except OSError:
        return False


def plot_participants(trials: pd.DataFrame, metric: str, path: str | Path) -> None:
    """Fig. 9/11 of the thesis for one metric, as a PNG (atomically).

    x: participants, the three conditions side by side; a marker and bar per
    participant and condition: the mean of its recorded successful repetitions and
    its 95 % confidence interval (`mean_ci95`); the repetitions as dots just left of it.
    """
    label, unit = REPORT_METRICS[metric]
    recorded = trials[~trials["practice"] & trials["success"]]
    participants = sorted(recorded["participant"].unique())
    fig = Figure(figsize=(1.2 + 0.9 * len(participants), 3.6), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    colours = ("tab:gray", "tab:green", "tab:red")
    for j, (condition, colour) in enumerate(zip(CONDITIONS, colours, strict=True)):
        dx = (j - 1) * 0.25
        for i, p in enumerate(participants):
            v = recorded.loc[
                (recorded["participant"] == p) & (recorded["condition"] == condition), metric
            ].dropna()
            if v.empty:
                continue
            m, lo, hi = mean_ci95(v.to_numpy())
            ax.scatter(np.full(v.size, i + dx - 0.08), v, s=12, color=colour, alpha=0.6, lw=0)
            ax.errorbar(
                i + dx,
                m,
                yerr=[[m - lo], [hi - m]],
                fmt="o",
                ms=4,
                color=colour,
                capsize=2,
                label=condition if i == 0 else None,
            )
    ax.set_xticks(range(len(participants)), [f"P{p}" for p in participants])
    ax.set_ylabel(f"{label} [{unit}]")
    ax.legend(fontsize=7, frameon=False)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    with atomic_path(path, ".png") as tmp:
        fig.savefig(tmp, format="png", metadata={"Software": None})


def write_report(
    trials: pd.DataFrame,
    out_dir: str | Path,
    *,
    metrics: Sequence[str] = tuple(REPORT_METRICS),
    overwrite: bool = False,
) -> list[Path]:
    """`out_dir`/table.md, table.csv and fig_<metric>.png from a trials table.

    Returns:
        The paths written.

    Raises:
        ItcmError: an output exists and `overwrite` is off, or it is not an earlier
            output of this kind; `InvalidSetting` from `itcm.stats` for a table that
            lacks a participant's condition.
    """
    out = Path(out_dir)
    md, table_csv = out / "table.md", out / "table.csv"
    figures = [out / f"fig_{m}.png" for m in metrics]
    _writable(md, overwrite, _is_table_md(md))
    _writable(table_csv, overwrite, _is_table_csv(table_csv))
    for fig in figures:
        _writable(fig, overwrite, _is_png(fig))
    analyses = [analyse(trials, m) for m in metrics]
    rows = table_rows(analyses)
    with atomic_path(table_csv) as tmp, tmp.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    with atomic_path(md) as tmp:
        tmp.write_text(table_markdown(analyses))
    for m, fig in zip(metrics, figures, strict=True):
        plot_participants(trials, m, fig)
    return [md, table_csv, *figures]
