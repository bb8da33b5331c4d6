"""The thesis' analysis of one metric over the three conditions (SPEC.md §6).

Per participant the mean of its recorded repetitions (practice and failed trials
left out); normality of those means per condition by Kolmogorov–Smirnov against a
normal of the sample's own mean and SD (what the thesis did, `scipy.stats.kstest`)
and by Lilliefors' correction of it for estimated parameters (`statsmodels`); a
one-way repeated-measures ANOVA (`pingouin.rm_anova`); post-hoc one-tailed paired
t-tests (`scipy.stats.ttest_rel`) with Bonferroni's correction for the two
hypotheses:

- H1: ITCM-high is better than ITCM-low (alternative: high better than low);
- H2: ITCM-high is equal to or better than Expert (tested against its negation,
  alternative: high worse than Expert; H2 stands unless that test is significant);

and the effect size r = t / √(t² + df) (signed like t).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Literal

import numpy as np
import pandas as pd
import pingouin
from scipy import stats
from statsmodels.stats.diagnostic import lilliefors

from itcm.errors import InvalidSetting

EXPERT, ITCM_HIGH, ITCM_LOW = "Expert", "ITCM-high", "ITCM-low"
CONDITIONS: tuple[str, ...] = (EXPERT, ITCM_HIGH, ITCM_LOW)
# Lower is better for times, path lengths and counts; SPARC and LDLJ are ≤ 0 and
# higher (closer to 0) is smoother.
HIGHER_IS_BETTER: frozenset[str] = frozenset({"sal", "ldlj"})
N_COMPARISONS = 2  # H1 and H2: the Bonferroni factor


@dataclass(frozen=True)
class Normality:
    """Normality of one condition's participant means.

    Attributes:
        ks_statistic, ks_p: Kolmogorov–Smirnov against N(mean, sd) of the sample.
        lilliefors_statistic, lilliefors_p: the same statistic, p from Lilliefors'
            table (honest when mean and sd come from the sample, as here).
    """

    ks_statistic: float
    ks_p: float
    lilliefors_statistic: float
    lilliefors_p: float


@dataclass(frozen=True)
class Anova:
    """One-way repeated-measures ANOVA: f = F(df1, df2) and its p (no sphericity correction)."""

    f: float
    df1: int
    df2: int
    p: float


@dataclass(frozen=True)
class PairedTest:
    """One-tailed paired t-test of `a` against `b`.

    Attributes:
        a, b: the conditions compared (t is of a − b).
        alternative: "less" (a < b) or "greater" (a > b), the tested alternative.
        t, df: the t statistic and its degrees of freedom (participants − 1).
        p: one-tailed p, uncorrected.
        p_bonferroni: p times the number of comparisons, at most 1.
        r: effect size t / √(t² + df).
    """

    a: str
    b: str
    alternative: Literal["less", "greater"]
    t: float
    df: int
    p: float
    p_bonferroni: float
    r: float


@dataclass(frozen=True)
class MetricAnalysis:
    """Everything the thesis' Table 2 shows for one metric.

    Attributes:
        metric: the trials-table column.
        means: participant means, index participant, columns `CONDITIONS`.
        normality: per condition.
        anova: the repeated-measures ANOVA over the conditions.
        h1: ITCM-high better than ITCM-low.
        h2: ITCM-high worse than Expert (the negation of H2).
    """

    metric: str
    means: pd.DataFrame
    normality: dict[str, Normality]
    anova: Anova
    h1: PairedTest
    h2: PairedTest


def participant_means(
    trials: pd.DataFrame, metric: str, conditions: tuple[str, ...] = CONDITIONS
) -> pd.DataFrame:
    """Mean of `metric` over each participant's recorded, successful repetitions.

    Args:
        trials: the trials table (`itcm.report.TRIAL_COLUMNS`).
        metric: a numeric column.
        conditions: the columns of the result, in order.

    Returns:
        (P, C) table, index participant (sorted), columns `conditions`.

    Raises:
        InvalidSetting: an unknown column, or a participant without a recorded
            success in some condition (a repeated-measures design needs every cell).
    """
    if metric not in trials.columns:
        raise InvalidSetting(f"no metric {metric!r} in the trials; columns: {list(trials.columns)}")
    recorded = trials[~trials["practice"].astype(bool) & trials["success"].astype(bool)]
    table = recorded.pivot_table(
        index="participant", columns="condition", values=metric, aggfunc="mean"
    )
    missing = [c for c in conditions if c not in table.columns]
    if missing:
        raise InvalidSetting(f"{metric}: no recorded successful trials of {missing}")
    table = table[list(conditions)].sort_index()
    holes = table.isna().stack()
    if holes.any():
        participant, condition = holes[holes].index[0]
        raise InvalidSetting(
            f"{metric}: participant {participant} has no recorded successful trial "
            f"with a value in {condition}"
        )
    table.columns.name = None
    return table


def normality(x: np.ndarray) -> Normality:
    """K-S and Lilliefors normality tests of a sample (N ≥ 4) of participant means.

    All NaN when the values are all equal (no spread to test; a count such as the
    gripper actions may be).
    """
    x = np.asarray(x, float)
    if x.size < 4 or not np.isfinite(x).all():
        raise InvalidSetting(f"normality needs ≥ 4 finite values, got {x}")
    if np.ptp(x) == 0:
        return Normality(math.nan, math.nan, math.nan, math.nan)
    ks = stats.kstest(x, "norm", args=(x.mean(), x.std(ddof=1)))
    lf_stat, lf_p = lilliefors(x, dist="norm", pvalmethod="table")
    return Normality(float(ks.statistic), float(ks.pvalue), float(lf_stat), float(lf_p))


def rm_anova(means: pd.DataFrame) -> Anova:
    """One-way repeated-measures ANOVA of a (P, C) table of participant means."""
    long = (
        means.rename_axis("participant")
        .reset_index()
        .melt(id_vars="participant", var_name="condition", value_name="value")
    )
    with warnings.catch_warnings():  # pingouin 0.7 uses a pandas keyword pandas 3.1 deprecates
        warnings.simplefilter("ignore", DeprecationWarning)
        row = pingouin.rm_anova(
            data=long, dv="value", within="condition", subject="participant", detailed=False
        ).iloc[0]
    return Anova(float(row["F"]), int(row["ddof1"]), int(row["ddof2"]), float(row["p_unc"]))


def paired_one_tailed(
    means: pd.DataFrame,
    a: str,
    b: str,
    alternative: Literal["less", "greater"],
    n_comparisons: int = N_COMPARISONS,
) -> PairedTest:
    """One-tailed paired t-test of conditions `a` vs `b` over participants, Bonferroni-corrected."""
    res = stats.ttest_rel(means[a], means[b], alternative=alternative)
    t, df = float(res.statistic), int(res.df)
    p = float(res.pvalue)
    return PairedTest(
        a=a,
        b=b,
        alternative=alternative,
        t=t,
        df=df,
        p=p,
        p_bonferroni=min(1.0, p * n_comparisons),
        r=t / math.sqrt(t * t + df),
    )


def analyse(trials: pd.DataFrame, metric: str) -> MetricAnalysis:
    """The thesis' analysis of `metric` (see the module docstring)."""
    means = participant_means(trials, metric)
    if np.ptp(means.to_numpy()) == 0:  # e.g. 2 gripper actions everywhere: nothing to test
        nan = math.nan
        flat = {c: Normality(nan, nan, nan, nan) for c in CONDITIONS}
        untested = [
            PairedTest(ITCM_HIGH, b, "less", nan, len(means) - 1, nan, nan, nan)
            for b in (ITCM_LOW, EXPERT)
        ]
        df1 = len(CONDITIONS) - 1
        anova = Anova(nan, df1, df1 * (len(means) - 1), nan)
        return MetricAnalysis(metric, means, flat, anova, *untested)
    better: Literal["less", "greater"] = "greater" if metric in HIGHER_IS_BETTER else "less"
    worse: Literal["less", "greater"] = "less" if better == "greater" else "greater"
    return MetricAnalysis(
        metric=metric,
        means=means,
        normality={c: normality(means[c].to_numpy()) for c in CONDITIONS},
        anova=rm_anova(means),
        h1=paired_one_tailed(means, ITCM_HIGH, ITCM_LOW, better),
        h2=paired_one_tailed(means, ITCM_HIGH, EXPERT, worse),
    )
