"""Confidence intervals, t-tests and effect sizes for the benchmark tables (paper Table 11).

Plain float64 NumPy and the standard library: Student's t distribution through the regularized
incomplete beta function (a Lentz continued fraction), so the package needs no SciPy; the tests
check every number against ``scipy.stats``.

Conventions: p-values are two-sided; a standard deviation is the sample one (ddof = 1);
undefined quantities (a t statistic with zero spread, an effect size of zero variance) are
``inf`` or ``nan`` here and ``None`` in JSON.
"""

from __future__ import annotations

import math

import numpy as np


def _betacf(a: float, b: float, x: float) -> float:
    """The continued fraction of I_x(a, b) (modified Lentz; converges for x < (a+1)/(a+b+2))."""
    tiny, eps = 1e-300, 1e-15
    qab, qap, qam = a + b, a + 1.0, a - 1.0
    c, d = 1.0, 1.0 - qab * x / qap
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 10_000):
        m2 = 2 * m
        for num in (m * (b - m) * x / ((qam + m2) * (a + m2)), -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))):
            d = 1.0 + num * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + num / c
            c = c if abs(c) > tiny else tiny
            h *= d * c
        if abs(d * c - 1.0) < eps:
            return h
    raise ArithmeticError(f"incomplete beta did not converge (a={a}, b={b}, x={x})")


def betainc(a: float, b: float, x: float) -> float:
    """The regularized incomplete beta function I_x(a, b) for a, b > 0 and 0 <= x <= 1."""
    if not (a > 0 and b > 0 and 0.0 <= x <= 1.0):
        raise ValueError(f"betainc needs a, b > 0 and x in [0, 1], got a={a}, b={b}, x={x}")
    if x in (0.0, 1.0):
        return x
    log_front = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    if x < (a + 1.0) / (a + b + 2.0):
        return math.exp(log_front) * _betacf(a, b, x) / a
    return 1.0 - math.exp(log_front) * _betacf(b, a, 1.0 - x) / b


def t_two_sided_p(t: float, df: float) -> float:
    """P(|T| >= |t|) for Student's t with ``df`` (possibly fractional) degrees of freedom."""
    if math.isnan(t) or not df > 0:
        return math.nan
    if math.isinf(t):
        return 0.0
    return betainc(df / 2.0, 0.5, df / (df + t * t))


def t_quantile(q: float, df: float) -> float:
    """The ``q`` quantile of Student's t (bisection on the CDF to float64 precision)."""
    if not 0.0 < q < 1.0:
        raise ValueError(f"quantile must be in (0, 1), got {q}")
    if q == 0.5:
        return 0.0
    upper = 1.0 - q if q > 0.5 else q  # P(T > t) for the t >= 0 we look for
    lo, hi = 0.0, 1.0
    while t_two_sided_p(hi, df) / 2.0 > upper:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if t_two_sided_p(mid, df) / 2.0 > upper:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-14 * max(1.0, hi):
            break
    t = 0.5 * (lo + hi)
    return t if q > 0.5 else -t


def mean_ci(x, confidence: float = 0.95) -> dict:
    """Mean, sample sd, standard error and the t confidence interval of the mean.

    ``low``/``high`` are ``nan`` with fewer than two values (no spread to estimate)."""
    x = np.asarray(x, np.float64)
    n = x.size
    mean = float(x.mean()) if n else math.nan
    if n < 2:
        return {"n": n, "mean": mean, "sd": math.nan, "se": math.nan, "low": math.nan, "high": math.nan}
    sd = float(x.std(ddof=1))
    se = sd / math.sqrt(n)
    half = t_quantile(0.5 + confidence / 2.0, n - 1) * se
    return {"n": n, "mean": mean, "sd": sd, "se": se, "low": mean - half, "high": mean + half}


def _t_result(diff: float, se: float, df: float) -> dict:
    if se > 0:
        t = diff / se
    else:  # no spread: identical samples give t = 0, any difference is certain
        t = 0.0 if diff == 0 else math.copysign(math.inf, diff)
    return {"t": t, "df": df, "p": t_two_sided_p(t, df)}


def welch_t_test(a, b) -> dict:
    """Welch's unequal-variance t-test of mean(a) = mean(b): t, Welch-Satterthwaite df, p."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    if a.size < 2 or b.size < 2:
        raise ValueError("Welch's t-test needs at least two values per sample")
    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
    se = math.sqrt(va + vb)
    df = float((va + vb) ** 2 / (va**2 / (a.size - 1) + vb**2 / (b.size - 1))) if se > 0 else float(a.size + b.size - 2)
    return _t_result(float(a.mean() - b.mean()), se, df)


def paired_t_test(a, b) -> dict:
    """Paired t-test of mean(a - b) = 0 over matches played with the same seeds."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    if a.shape != b.shape or a.size < 2:
        raise ValueError("a paired t-test needs two samples of the same length >= 2")
    d = a - b
    return _t_result(float(d.mean()), float(d.std(ddof=1)) / math.sqrt(d.size), float(d.size - 1))


def cohens_d(a, b) -> float:
    """Cohen's d: (mean(a) - mean(b)) / pooled sample sd (``nan`` when both are constant and equal)."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    pooled = math.sqrt(((a.size - 1) * a.var(ddof=1) + (b.size - 1) * b.var(ddof=1)) / (a.size + b.size - 2))
    return _ratio(float(a.mean() - b.mean()), pooled)


def paired_d(a, b) -> float:
    """The paired effect size d_z: mean(a - b) / sd(a - b)."""
    d = np.asarray(a, np.float64) - np.asarray(b, np.float64)
    return _ratio(float(d.mean()), float(d.std(ddof=1)))


def _ratio(num: float, den: float) -> float:
    if den > 0:
        return num / den
    return math.nan if num == 0 else math.copysign(math.inf, num)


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
