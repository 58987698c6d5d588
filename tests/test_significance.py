"""The benchmark's statistics (feaso_jax.studies.significance) against scipy.stats on hand-made samples."""

import math

import numpy as np
import pytest
from scipy import special, stats

from feaso_jax.studies import significance as sig

GOALS_A = [0, 1, 0, 2, 0, 0, 1, 3, 0, 1, 0, 0, 2, 1, 0]  # goals against per match, one home team
GOALS_B = [1, 2, 0, 3, 1, 2, 1, 4, 0, 2, 1, 3, 2, 1, 2]  # the same 15 match seeds, another team
UNEQUAL = [0.1, 0.4, 0.35, 0.8, 1.9, 0.05, 0.6, 0.2]     # a sample of another size and spread


@pytest.mark.parametrize("a,b,x", [(0.5, 0.5, 0.3), (10, 0.5, 0.99), (200, 0.5, 0.999), (3.2, 7.1, 0.5), (1e-3, 2, 0.2), (60, 60, 0.51)])
def test_incomplete_beta_matches_scipy(a, b, x):
    assert sig.betainc(a, b, x) == pytest.approx(special.betainc(a, b, x), rel=1e-12, abs=1e-300)


@pytest.mark.parametrize("t,df", [(2.0, 5), (0.1, 3.3), (10.0, 100), (40.0, 500), (-2.5, 14), (1.96, 1e6), (0.0, 7)])
def test_two_sided_p_matches_scipy(t, df):
    # float64 lgamma of df/2 ~ 5e5 leaves ~1e-9 relative precision at the largest df
    assert sig.t_two_sided_p(t, df) == pytest.approx(2 * stats.t.sf(abs(t), df), rel=1e-8)


@pytest.mark.parametrize("q,df", [(0.975, 5), (0.975, 1000), (0.025, 2.5), (0.9999, 3), (0.6, 1), (0.995, 39)])
def test_t_quantile_matches_scipy(q, df):
    assert sig.t_quantile(q, df) == pytest.approx(stats.t.ppf(q, df), rel=1e-10)


@pytest.mark.parametrize("confidence", [0.9, 0.95, 0.99])
def test_mean_ci_matches_scipy(confidence):
    r = sig.mean_ci(GOALS_A, confidence)
    low, high = stats.t.interval(confidence, len(GOALS_A) - 1, loc=np.mean(GOALS_A), scale=stats.sem(GOALS_A))
    assert (r["mean"], r["sd"], r["se"]) == pytest.approx((np.mean(GOALS_A), np.std(GOALS_A, ddof=1), stats.sem(GOALS_A)))
    assert (r["low"], r["high"]) == pytest.approx((low, high), rel=1e-10)


def test_mean_ci_of_one_value_has_no_interval():
    r = sig.mean_ci([2.0])
    assert r["mean"] == 2.0 and math.isnan(r["low"]) and math.isnan(r["high"])


@pytest.mark.parametrize("a,b", [(GOALS_A, GOALS_B), (GOALS_A, UNEQUAL), (UNEQUAL, GOALS_B)])
def test_welch_matches_scipy(a, b):
    r = sig.welch_t_test(a, b)
    ref = stats.ttest_ind(a, b, equal_var=False)
    assert (r["t"], r["p"]) == pytest.approx((ref.statistic, ref.pvalue), rel=1e-10)
    assert r["df"] == pytest.approx(ref.df, rel=1e-10)


def test_paired_matches_scipy():
    r = sig.paired_t_test(GOALS_A, GOALS_B)
    ref = stats.ttest_rel(GOALS_A, GOALS_B)
    assert (r["t"], r["p"], r["df"]) == pytest.approx((ref.statistic, ref.pvalue, len(GOALS_A) - 1), rel=1e-10)


def test_effect_sizes_follow_their_definitions():
    a, b = np.array(GOALS_A, float), np.array(UNEQUAL, float)
    pooled = math.sqrt(((a.size - 1) * a.var(ddof=1) + (b.size - 1) * b.var(ddof=1)) / (a.size + b.size - 2))
    assert sig.cohens_d(a, b) == pytest.approx((a.mean() - b.mean()) / pooled)
    d = np.array(GOALS_A, float) - np.array(GOALS_B, float)
    assert sig.paired_d(GOALS_A, GOALS_B) == pytest.approx(d.mean() / d.std(ddof=1))


def test_identical_samples_are_not_different():
    """Common random numbers: a team against itself gives zero differences, p = 1."""
    c = sig.compare(GOALS_A, GOALS_A)
    assert c["mean_difference"] == 0 and c["welch"]["p"] == 1.0 and c["paired"]["p"] == 1.0
    assert math.isnan(c["paired_d"]) and c["cohens_d"] == 0


def test_a_constant_shift_is_certain():
    c = sig.compare([1.0, 2.0, 3.0], [0.0, 1.0, 2.0])
    assert c["paired"]["p"] == 0.0 and c["paired"]["t"] == math.inf and c["paired_d"] == math.inf


def test_too_small_or_mismatched_samples_are_refused():
    with pytest.raises(ValueError):
        sig.welch_t_test([1.0], [1.0, 2.0])
    with pytest.raises(ValueError):
        sig.paired_t_test([1.0, 2.0], [1.0, 2.0, 3.0])
