"""Ablations: which part each switches off, their table, and `--ablations` end to end."""

from __future__ import annotations

import json

import numpy as np
import pytest

from itcm.cli import main
from itcm.errors import InvalidSetting
from itcm.report import TrialRow, read_trials, write_trials
from itcm.stats import CONDITIONS, analyse
from sim.experiment.ablations import ABLATIONS, FULL, TABLE_METRICS, ablate, ablation_table
from sim.operator.trial import TrialScenario
from tests.experiment_setup import ring_map_file, tiny_scenario


def test_each_ablation_switches_off_its_part_only():
    s = TrialScenario()
    assert ablate(s, FULL) == s
    frames = ablate(s, "frames")
    assert (
        not frames.operator.frames.enabled and frames.operator.perception == s.operator.perception
    )
    seen = ablate(s, "perception").operator.perception
    assert (
        seen.across_sd == seen.along_sd == 0
        and seen.shadow_gain == s.operator.perception.shadow_gain
    )
    wide = ablate(s, "workspace")
    assert wide.master.workspace == pytest.approx(tuple(10 * w for w in s.master.workspace))
    assert wide.operator == s.operator
    with pytest.raises(InvalidSetting, match="clutch"):
        ablate(s, "clutch")


def _rows(shift: float) -> list[TrialRow]:
    rng = np.random.default_rng(7)
    rows = []
    for k in range(5):
        for o, c in enumerate(CONDITIONS):
            for j in range(2):
                tct = 20 + 5 * o * shift + rng.normal()
                rows.append(
                    TrialRow(
                        k,
                        c,
                        o + 1,
                        j,
                        False,
                        True,
                        "",
                        tct,
                        1.0 + o + rng.random(),
                        2.0 + rng.random(),
                        -2.0 - rng.random(),
                        -6.0,
                        5.0,
                        5.0,
                        5.0,
                        2,
                        0.01,
                        0.0,
                    )
                )
    return rows


def test_the_ablation_table_holds_each_variants_analysis(tmp_path):
    paths = []
    for name, shift in ((FULL, 1.0), ("frames", 0.0)):
        write_trials(_rows(shift), tmp_path / f"{name}.csv")
        paths.append((name, tmp_path / f"{name}.csv"))
    text = ablation_table(paths)
    for name, path in paths:
        a = analyse(read_trials(path), "tct")
        line = next(x for x in text.splitlines() if x.startswith(f"| {name} | task completion"))
        assert f"{a.means['ITCM-low'].mean():.3g}" in line and f"{a.anova.p:.3f}" in line
    assert text.count("| full |") == text.count("| frames |") == 4


def test_the_command_runs_every_variant_and_writes_their_table(tmp_path, capsys):
    scenario = tiny_scenario(tmp_path)
    args = ["experiment", str(scenario), "--map", str(ring_map_file(tmp_path))]
    out = tmp_path / "abl"
    flags = ["--participants", "1", "--workers", "1", "--quiet", "--seed", "3"]
    assert main([*args, "--out", str(out), "--ablations", *flags]) == 0
    printed = capsys.readouterr().out
    variants = [FULL, *ABLATIONS]
    for v in variants:
        assert f"{out / v}: 3 trials" in printed
        assert len(read_trials(out / v / "trials.csv")) == 3
        settings = json.loads((out / v / "experiment.json").read_text())
        assert settings["ablation"] == v
        trial = json.loads(next((out / v / "trials").glob("*/trial.json")).read_text())
        ran = trial["replay"]["scenario"]
        assert ran["operator"]["frames"]["enabled"] == (v != "frames")
        assert (ran["operator"]["perception"]["across_sd"] == 0) == (v == "perception")
    table = (out / "ablations.md").read_text().splitlines()
    assert [line.split(" | ")[0] for line in table if line.startswith("| ") and " [" in line] == [
        f"| {v}" for v in variants for _ in TABLE_METRICS
    ]


def test_ablations_into_a_folder_of_other_files_are_refused_and_keep_them(tmp_path, capsys):
    out = tmp_path / "abl"
    out.mkdir()
    (out / "notes.txt").write_text("mine\n")
    scenario = tiny_scenario(tmp_path)
    args = ["experiment", str(scenario), "--map", str(ring_map_file(tmp_path))]
    assert main([*args, "--out", str(out), "--ablations", "--participants", "1", "--quiet"]) == 2
    assert "not an earlier ablations folder" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]
    assert (out / "notes.txt").read_text() == "mine\n"
