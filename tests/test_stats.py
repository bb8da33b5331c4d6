"""The thesis' statistics against independent computations (statsmodels, pingouin, numpy)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pingouin
import pytest
from scipy import stats
from statsmodels.stats.anova import AnovaRM

from itcm.errors import InvalidSetting
from itcm.stats import (
    CONDITIONS,
    EXPERT,
    ITCM_HIGH,
    ITCM_LOW,
    analyse,
    normality,
    paired_one_tailed,
    participant_means,
    rm_anova,
)


def _trials(seed: int, participants: int = 6, reps: int = 7) -> pd.DataFrame:
    """Trials with tct ~ 20 s (Expert), 18 s (ITCM-high), 26 s (ITCM-low) plus a
    participant offset and noise; practice rows and failures with absurd values."""
    rng = np.random.default_rng(seed)
    base = {EXPERT: 20.0, ITCM_HIGH: 18.0, ITCM_LOW: 26.0}
    rows = []
    for p in range(participants):
        offset = rng.normal(0, 3)
        for c in CONDITIONS:
            for k in range(reps):
                tct = base[c] + offset + rng.normal(0, 2)
                rows.append(
                    dict(
                        participant=p,
                        condition=c,
                        repetition=k,
                        practice=False,
                        success=True,
                        tct=tct,
                        sal=-1.5 - tct / 20,
                    )
                )
            rows.append(
                dict(
                    participant=p,
                    condition=c,
                    repetition=0,
                    practice=True,
                    success=True,
                    tct=1e3,
                    sal=-50.0,
                )
            )
            rows.append(
                dict(
                    participant=p,
                    condition=c,
                    repetition=reps,
                    practice=False,
                    success=False,
                    tct=1e3,
                    sal=-50.0,
                )
            )
    return pd.DataFrame(rows)


def test_participant_means_leave_out_practice_and_failures():
    trials = _trials(1)
    means = participant_means(trials, "tct")
    assert list(means.columns) == list(CONDITIONS)
    assert means.shape == (6, 3)
    ok = trials[~trials.practice & trials.success]
    expected = ok[(ok.participant == 2) & (ok.condition == ITCM_LOW)].tct.mean()
    assert means.loc[2, ITCM_LOW] == pytest.approx(expected)


def test_a_missing_cell_is_a_clear_error():
    trials = _trials(1)
    trials = trials[~((trials.participant == 3) & (trials.condition == EXPERT))]
    with pytest.raises(InvalidSetting, match="participant 3"):
        participant_means(trials, "tct")
    with pytest.raises(InvalidSetting, match="no metric"):
        participant_means(trials, "speed")


def test_rm_anova_equals_statsmodels_and_the_sums_of_squares():
    means = participant_means(_trials(2), "tct")
    ours = rm_anova(means)
    long = (
        means.rename_axis("participant")
        .reset_index()
        .melt(id_vars="participant", var_name="condition", value_name="tct")
    )
    ref = AnovaRM(long, "tct", "participant", within=["condition"]).fit().anova_table.iloc[0]
    assert ours.f == pytest.approx(ref["F Value"], rel=1e-10)
    assert ours.p == pytest.approx(ref["Pr > F"], rel=1e-8)
    assert (ours.df1, ours.df2) == (int(ref["Num DF"]), int(ref["Den DF"]))
    # by hand: SS_conditions / SS_error with the participants' variance removed
    y = means.to_numpy()
    n, k = y.shape
    grand = y.mean()
    ss_c = n * ((y.mean(axis=0) - grand) ** 2).sum()
    ss_s = k * ((y.mean(axis=1) - grand) ** 2).sum()
    ss_e = ((y - grand) ** 2).sum() - ss_c - ss_s
    f = (ss_c / (k - 1)) / (ss_e / ((n - 1) * (k - 1)))
    assert ours.f == pytest.approx(f, rel=1e-10)
    assert ours.p == pytest.approx(stats.f.sf(f, k - 1, (n - 1) * (k - 1)), rel=1e-8)


@pytest.mark.parametrize("alternative", ["less", "greater"])
def test_paired_one_tailed_equals_pingouin(alternative):
    means = participant_means(_trials(3), "tct")
    ours = paired_one_tailed(means, ITCM_HIGH, ITCM_LOW, alternative, n_comparisons=2)
    ref = pingouin.ttest(
        means[ITCM_HIGH].to_numpy(),
        means[ITCM_LOW].to_numpy(),
        paired=True,
        alternative=alternative,
    ).iloc[0]
    assert ours.t == pytest.approx(ref["T"], rel=1e-12)
    assert ours.df == ref["dof"] == 5
    assert ours.p == pytest.approx(ref["p_val"], rel=1e-10)
    assert ours.p_bonferroni == pytest.approx(min(1.0, 2 * ref["p_val"]))
    assert ours.r == pytest.approx(ours.t / math.sqrt(ours.t**2 + 5))


def test_normality_ks_statistic_is_the_largest_gap_to_the_fitted_normal():
    x = np.array([3.1, 2.4, 4.8, 3.9, 2.2, 3.5])
    res = normality(x)
    z = np.sort((x - x.mean()) / x.std(ddof=1))
    cdf = stats.norm.cdf(z)
    i = np.arange(1, x.size + 1)
    d = max((i / x.size - cdf).max(), (cdf - (i - 1) / x.size).max())
    assert res.ks_statistic == pytest.approx(d, rel=1e-12)
    assert res.lilliefors_statistic == pytest.approx(d, rel=1e-12)  # same D, other table
    assert res.lilliefors_p < res.ks_p  # estimated parameters: K-S's p is too kind
    assert math.isnan(normality(np.full(6, 2.0)).ks_p)
    with pytest.raises(InvalidSetting, match="4 finite"):
        normality(np.array([1.0, 2.0, math.nan, 3.0]))


def test_analyse_tests_in_each_metrics_better_direction():
    trials = _trials(4)
    tct = analyse(trials, "tct")
    sal = analyse(trials, "sal")
    assert tct.h1.alternative == "less" and sal.h1.alternative == "greater"
    assert tct.h2.alternative == "greater" and sal.h2.alternative == "less"
    # ITCM-high is 8 s faster than ITCM-low: H1 holds for tct and, mirrored, for sal
    assert tct.h1.p_bonferroni < 0.01 and sal.h1.p_bonferroni < 0.01
    assert tct.h1.p == pytest.approx(sal.h1.p, rel=1e-9)
    # and 2 s faster than Expert: no sign of it being worse
    assert tct.h2.p > 0.5
    assert tct.anova.p < 0.01
