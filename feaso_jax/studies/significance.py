"""Confidence intervals, t-tests, effect sizes, multiple-test correction and sample sizes for the
benchmark tables (paper Table 11), on ``scipy.stats``.

The samples are per-match measures of two home teams (goals against, fitness, ...). In the
benchmark the two teams play the same match seeds, so match i of one team and match i of the
other form a pair: the paired t-test on the per-match differences is the test that uses this;
Welch's two-sample test ignores it.

Conventions: p-values are two-sided; a standard deviation is the sample one (ddof = 1);
undefined quantities (an effect size of zero variance, a sample size for a zero difference) are
``inf`` or ``nan`` here and ``None`` in JSON.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats


def mean_ci(x, confidence: float = 0.95) -> dict:
    """Mean, sample sd, standard error and the t confidence interval of the mean of ``x`` (say,
    the goals against per match of one home team).

    ``low``/``high`` are ``nan`` with fewer than two values (no spread to estimate)."""
    x = np.asarray(x, np.float64)
    n = x.size
    mean = float(x.mean()) if n else math.nan
    if n < 2:
        return {
            "n": n,
            "mean": mean,
            "sd": math.nan,
            "se": math.nan,
            "low": math.nan,
            "high": math.nan,
        }
    sd = float(x.std(ddof=1))
    se = sd / math.sqrt(n)
    half = float(stats.t.ppf(0.5 + confidence / 2.0, n - 1)) * se
    return {"n": n, "mean": mean, "sd": sd, "se": se, "low": mean - half, "high": mean + half}


def _no_spread(diff: float, df: float) -> dict:
    """The t-test of samples without any spread, which common random numbers produce (a team
    against itself plays the same matches): no difference is p = 1, any difference is certain."""
    if diff == 0:
        return {"t": 0.0, "df": df, "p": 1.0}
    return {"t": math.copysign(math.inf, diff), "df": df, "p": 0.0}


def welch_t_test(a, b) -> dict:
    """Welch's unequal-variance t-test of mean(a) = mean(b), the matches taken as two independent
    samples (``scipy.stats.ttest_ind(equal_var=False)``): t, Welch-Satterthwaite df, p."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    if a.size < 2 or b.size < 2:
        raise ValueError("Welch's t-test needs at least two values per sample")
    if np.ptp(a) == 0 and np.ptp(b) == 0:
        return _no_spread(float(a.mean() - b.mean()), float(a.size + b.size - 2))
    r = stats.ttest_ind(a, b, equal_var=False)
    return {"t": float(r.statistic), "df": float(r.df), "p": float(r.pvalue)}


def welch_difference(a, b, confidence: float = 0.95) -> dict:
    """mean(a) - mean(b) of two independent samples (matches against different opponents) with
    Welch's confidence interval and p (``scipy.stats.ttest_ind(equal_var=False)``)."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    diff = float(a.mean() - b.mean())
    if np.ptp(a) == 0 and np.ptp(b) == 0:
        return {"mean": diff, "low": diff, "high": diff, "welch_p": welch_t_test(a, b)["p"]}
    r = stats.ttest_ind(a, b, equal_var=False)
    ci = r.confidence_interval(confidence)
    return {"mean": diff, "low": float(ci.low), "high": float(ci.high), "welch_p": float(r.pvalue)}


def paired_t_test(a, b) -> dict:
    """Paired t-test of mean(a - b) = 0 over matches played with the same seeds
    (``scipy.stats.ttest_rel``): t, df = matches - 1, p."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    if a.shape != b.shape or a.size < 2:
        raise ValueError("a paired t-test needs two samples of the same length >= 2")
    d = a - b
    if np.ptp(d) == 0:
        return _no_spread(float(d.mean()), float(d.size - 1))
    r = stats.ttest_rel(a, b)
    return {"t": float(r.statistic), "df": float(r.df), "p": float(r.pvalue)}


def cohens_d(a, b) -> float:
    """Cohen's d: (mean(a) - mean(b)) / pooled sample sd (``nan`` when both are constant and
    equal)."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    pooled = math.sqrt(
        ((a.size - 1) * a.var(ddof=1) + (b.size - 1) * b.var(ddof=1)) / (a.size + b.size - 2)
    )
    return _ratio(float(a.mean() - b.mean()), pooled)


def paired_d(a, b) -> float:
    """The paired effect size d_z: mean(a - b) / sd(a - b), the per-match difference in units of
    its own match-to-match spread."""
    d = np.asarray(a, np.float64) - np.asarray(b, np.float64)
    return _ratio(float(d.mean()), float(d.std(ddof=1)))


def _ratio(num: float, den: float) -> float:
    if den > 0:
        return num / den
    return math.nan if num == 0 else math.copysign(math.inf, num)


def holm(pvalues) -> np.ndarray:
    """Holm-Bonferroni step-down adjusted p-values, in the order given.

    With the m p-values sorted, p_(0) <= ... <= p_(m-1), the i-th (from 0) is adjusted to
    max over j <= i of min(1, (m - j) p_(j)). Rejecting every hypothesis whose adjusted p is
    < alpha keeps the chance of any false "significant" among all m comparisons of a benchmark
    run (every opponent, team pair and measure) at most alpha."""
    p = np.asarray(pvalues, np.float64)
    order = np.argsort(p)
    stepped = np.minimum(1.0, (p.size - np.arange(p.size)) * p[order])
    adjusted = np.empty_like(p)
    adjusted[order] = np.maximum.accumulate(stepped)
    return adjusted


def paired_power(n: int, effect: float, alpha: float = 0.05, two_sided: bool = True) -> float:
    """The chance that a paired t-test at ``alpha`` over ``n`` matches rejects "no difference"
    when the true mean per-match difference is ``effect`` standard deviations of the per-match
    differences (d_z): the noncentral t with n - 1 df and noncentrality effect * sqrt(n) beyond
    the critical t (for one side, the side of ``effect``)."""
    df, nc = n - 1, abs(effect) * math.sqrt(n)
    if not two_sided:
        return float(stats.nct.sf(stats.t.ppf(1.0 - alpha, df), df, nc))
    crit = stats.t.ppf(1.0 - alpha / 2.0, df)
    return float(stats.nct.sf(crit, df, nc) + stats.nct.cdf(-crit, df, nc))


def matches_needed(
    sd_diff: float, diff: float, alpha: float = 0.05, power: float = 0.8, two_sided: bool = True
) -> float:
    """How many paired matches (the same seeds for both home teams) a paired t-test at ``alpha``
    needs to detect a true mean per-match difference ``diff`` with probability ``power``, when
    the per-match differences have standard deviation ``sd_diff``.

    Start from the normal approximation n = ((z_{1-alpha/2} + z_power) sd_diff / diff)^2
    (z_{1-alpha} one-sided), rounded up, and step up to the smallest n whose ``paired_power``
    (noncentral t) reaches ``power``: the t-test's unknown variance costs a match or two more.
    Returns an int, ``inf`` for diff == 0 (no number of matches shows a difference that is not
    there), 2 (the fewest a t-test takes) when the differences have no spread, ``nan`` for a ``nan``
    input."""
    if math.isnan(sd_diff) or math.isnan(diff):
        return math.nan
    if diff == 0:
        return math.inf
    if sd_diff == 0:
        return 2
    z = stats.norm.ppf(1.0 - (alpha / 2.0 if two_sided else alpha)) + stats.norm.ppf(power)
    n = max(2, math.ceil((z * sd_diff / diff) ** 2))
    while paired_power(n, diff / sd_diff, alpha, two_sided) < power:
        n += 1
    return n


def format_p(p, missing: str = "–") -> str:
    """A p-value for a table: two significant digits, an exponent below 1e-4, ``missing`` when
    there is none (``None`` or not finite)."""
    if p is None or not math.isfinite(p):
        return missing
    return f"{p:.2g}" if p >= 1e-4 else f"{p:.1e}"


def compare(a, b, confidence: float = 0.95) -> dict:
    """Everything Table 11 needs about sample ``a`` against ``b`` (matched by seed):
    the mean difference with its paired confidence interval, Welch's and the paired t-test,
    Cohen's d and d_z."""
    diff = mean_ci(np.asarray(a, np.float64) - np.asarray(b, np.float64), confidence)
    return {
        "mean_difference": diff["mean"],
        "difference_low": diff["low"],
        "difference_high": diff["high"],
        "welch": welch_t_test(a, b),
        "paired": paired_t_test(a, b),
        "cohens_d": cohens_d(a, b),
        "paired_d": paired_d(a, b),
    }
