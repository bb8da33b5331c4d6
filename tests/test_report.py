"""trials.csv schema round trip, Table 2 and the per-participant figures."""

from __future__ import annotations

import csv
import dataclasses
import math

import numpy as np
import pytest
from scipy import stats

from itcm.errors import InvalidRecording, ItcmError
from itcm.metrics import TrialMetrics
from itcm.report import (
    TRIAL_COLUMNS,
    TrialRow,
    mean_ci95,
    read_trials,
    write_report,
    write_trials,
)
from itcm.stats import CONDITIONS, analyse


def _rows(seed: int = 0, participants: int = 6, reps: int = 3) -> list[TrialRow]:
    rng = np.random.default_rng(seed)
    slow = {"Expert": 20.0, "ITCM-high": 19.0, "ITCM-low": 27.0}
    rows = []
    for p in range(participants):
        for order, c in enumerate(CONDITIONS, start=1):
            for k in range(reps + 1):
                practice = k == 0
                tct = slow[c] + rng.normal(0, 2)
                m = TrialMetrics(
                    tct=tct,
                    csa=0.1 * tct + rng.normal(0, 0.2),
                    cst=0.02 * tct,
                    sal=-1.4 - tct / 30,
                    ldlj=-6 - tct / 10,
                    approach_s=tct / 3,
                    transfer_s=tct / 3,
                    retreat_s=tct / 3,
                    gripper_actions=2,
                    failure="",
                )
                rows.append(
                    TrialRow.from_metrics(
                        participant=p,
                        condition=c,
                        order=order,
                        repetition=k,
                        practice=practice,
                        success=True,
                        failure="",
                        metrics=m,
                        pose_error_m=0.01,
                        pose_error_rad=0.002,
                    )
                )
        failed = TrialMetrics(None, 1.0, 0.5, -3.0, -9.0, 4.0, None, None, 1, "never opened")
        rows.append(
            TrialRow.from_metrics(
                participant=p,
                condition="ITCM-low",
                order=3,
                repetition=reps + 1,
                practice=False,
                success=False,
                failure="never opened",
                metrics=failed,
                pose_error_m=0.02,
                pose_error_rad=0.0,
            )
        )
    return rows


def test_trials_round_trip_with_the_same_bytes(tmp_path):
    rows = _rows()
    write_trials(rows, tmp_path / "a.csv")
    write_trials(rows, tmp_path / "b.csv")
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    table = read_trials(tmp_path / "a.csv")
    assert tuple(table.columns) == TRIAL_COLUMNS
    assert len(table) == len(rows)
    assert table["practice"].dtype == bool and table["success"].sum() == len(rows) - 6
    assert table["tct"].iloc[5] == rows[5].tct  # repr: exact round trip
    assert math.isnan(table["tct"].iloc[-1]) and table["failure"].iloc[-1] == "never opened"
    assert table["failure"].iloc[0] == ""
    as_numpy = [
        dataclasses.replace(
            r,
            tct=None if r.tct is None else np.float64(r.tct),
            success=np.bool_(r.success),
            repetition=np.int64(r.repetition),
        )
        for r in rows
    ]
    write_trials(as_numpy, tmp_path / "c.csv")
    assert (tmp_path / "c.csv").read_bytes() == (tmp_path / "a.csv").read_bytes()


def test_a_table_of_other_columns_is_refused(tmp_path):
    (tmp_path / "x.csv").write_text("a,b\n1,2\n")
    with pytest.raises(InvalidRecording, match="columns"):
        read_trials(tmp_path / "x.csv")


def test_mean_ci95_is_students_interval():
    x = np.array([1.0, 2.0, 4.0, 3.5])
    m, lo, hi = mean_ci95(x)
    half = stats.t.ppf(0.975, 3) * x.std(ddof=1) / math.sqrt(4)
    assert (m, lo, hi) == pytest.approx((2.625, 2.625 - half, 2.625 + half), rel=1e-12)
    assert mean_ci95([5.0]) == (5.0, 5.0, 5.0)


def test_write_report_writes_table_2_and_the_figures(tmp_path):
    write_trials(_rows(1), tmp_path / "trials.csv")
    trials = read_trials(tmp_path / "trials.csv")
    paths = write_report(trials, tmp_path / "out", metrics=("tct", "sal", "gripper_actions"))
    assert {p.name for p in paths} == {
        "table.md",
        "table.csv",
        "fig_tct.png",
        "fig_sal.png",
        "fig_gripper_actions.png",
    }
    assert all(p.stat().st_size > 0 for p in paths)
    with (tmp_path / "out" / "table.csv").open() as f:
        rows = {r["metric"]: r for r in csv.DictReader(f)}
    ok = trials[~trials.practice & trials.success]
    means = ok.groupby(["participant", "condition"]).tct.mean().unstack()
    assert float(rows["tct"]["ITCM-low mean"]) == pytest.approx(means["ITCM-low"].mean())
    assert float(rows["tct"]["ITCM-low sd"]) == pytest.approx(means["ITCM-low"].std(ddof=1))
    a = analyse(trials, "tct")
    assert float(rows["tct"]["F"]) == pytest.approx(a.anova.f)
    assert float(rows["tct"]["H1 p"]) == pytest.approx(a.h1.p_bonferroni)
    assert float(rows["sal"]["H1 r"]) == pytest.approx(analyse(trials, "sal").h1.r)
    assert rows["gripper_actions"]["F"] == "nan"  # 2 everywhere: nothing to test
    md = (tmp_path / "out" / "table.md").read_text()
    assert "| task completion time [s] |" in md and "F(2, 10)" in md
    assert (tmp_path / "out" / "fig_tct.png").read_bytes()[:4] == b"\x89PNG"


def test_outputs_are_replaced_only_with_overwrite_and_only_if_ours(tmp_path):
    trials = read_trials_of(tmp_path)
    write_report(trials, tmp_path / "out", metrics=("tct",))
    with pytest.raises(ItcmError, match="--overwrite"):
        write_report(trials, tmp_path / "out", metrics=("tct",))
    write_report(trials, tmp_path / "out", metrics=("tct",), overwrite=True)
    (tmp_path / "out" / "table.md").write_text("my notes\n")
    with pytest.raises(ItcmError, match="not an earlier report output"):
        write_report(trials, tmp_path / "out", metrics=("tct",), overwrite=True)
    assert (tmp_path / "out" / "table.md").read_text() == "my notes\n"


def read_trials_of(tmp_path):
    write_trials(_rows(2), tmp_path / "trials.csv")
    return read_trials(tmp_path / "trials.csv")
