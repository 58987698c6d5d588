"""The benchmark's statistics (feaso_jax.studies.significance) against hand computations on hand-made samples."""

import math

import numpy as np
import pytest
from scipy import stats

from feaso_jax.studies import significance as sig

GOALS_A = [0, 1, 0, 2, 0, 0, 1, 3, 0, 1, 0, 0, 2, 1, 0]  # goals against per match, one home team
GOALS_B = [1, 2, 0, 3, 1, 2, 1, 4, 0, 2, 1, 3, 2, 1, 2]  # the same 15 match seeds, another team
UNEQUAL = [0.1, 0.4, 0.35, 0.8, 1.9, 0.05, 0.6, 0.2]     # a sample of another size and spread
T_975_14 = 2.1447866879  # Student's t 0.975 quantile with 14 df (printed tables: 2.145)


def test_mean_ci_by_hand():
    """15 matches: mean +- t_{0.975, 14} sd / sqrt(15)."""
    x = np.array(GOALS_A, float)
    se = x.std(ddof=1) / math.sqrt(x.size)
    r = sig.mean_ci(GOALS_A)
    assert (r["n"], r["mean"], r["sd"], r["se"]) == pytest.approx((15, x.mean(), x.std(ddof=1), se))
    assert (r["low"], r["high"]) == pytest.approx((x.mean() - T_975_14 * se, x.mean() + T_975_14 * se), rel=1e-9)


@pytest.mark.parametrize("confidence", [0.9, 0.99])
def test_mean_ci_at_other_levels_matches_scipy_interval(confidence):
    r = sig.mean_ci(GOALS_A, confidence)
    low, high = stats.t.interval(confidence, len(GOALS_A) - 1, loc=np.mean(GOALS_A), scale=stats.sem(GOALS_A))
    assert (r["low"], r["high"]) == pytest.approx((low, high), rel=1e-10)


def test_mean_ci_of_one_value_has_no_interval():
    r = sig.mean_ci([2.0])
    assert r["mean"] == 2.0 and math.isnan(r["low"]) and math.isnan(r["high"])


@pytest.mark.parametrize("a,b", [(GOALS_A, GOALS_B), (GOALS_A, UNEQUAL), (UNEQUAL, GOALS_B)])
def test_welch_by_hand(a, b):
    """t = (mean a - mean b) / sqrt(va/na + vb/nb), Welch-Satterthwaite df."""
    a, b = np.array(a, float), np.array(b, float)
    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
    t = (a.mean() - b.mean()) / math.sqrt(va + vb)
    df = (va + vb) ** 2 / (va**2 / (a.size - 1) + vb**2 / (b.size - 1))
    r = sig.welch_t_test(a, b)
    assert (r["t"], r["df"]) == pytest.approx((t, df), rel=1e-12)
    assert r["p"] == pytest.approx(2 * stats.t.sf(abs(t), df), rel=1e-10)


def test_paired_by_hand():
    """t = mean(d) / (sd(d) / sqrt(n)) on the per-match differences, n - 1 df; here |t| is
    beyond the 5 % two-sided critical value of 14 df, so p < 0.05."""
    d = np.array(GOALS_A, float) - np.array(GOALS_B, float)
    t = d.mean() / (d.std(ddof=1) / math.sqrt(d.size))
    r = sig.paired_t_test(GOALS_A, GOALS_B)
    assert (r["t"], r["df"]) == pytest.approx((t, 14), rel=1e-12)
    assert abs(t) > T_975_14 and r["p"] < 0.05
    assert r["p"] == pytest.approx(2 * stats.t.sf(abs(t), 14), rel=1e-10)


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


def test_holm_by_hand():
    """Sorted 0.005, 0.01, 0.03, 0.04 times 4, 3, 2, 1: 0.02, 0.03, 0.06, 0.04 -> running max
    0.02, 0.03, 0.06, 0.06, given back in the original order; and capped at 1."""
    assert sig.holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert sig.holm([0.5, 0.6]) == pytest.approx([1.0, 1.0])
    assert sig.holm([0.02]) == pytest.approx([0.02])


def test_matches_needed_by_hand():
    """sd 1, difference 0.1: the normal approximation ((1.95996 + 0.84162) / 0.1)^2 = 784.9, so
    785; the t-test's unknown variance adds a couple. d_z = 0.5 needs 34 paired matches (the
    standard power tables: 33.4 rounded up; the normal approximation says 32)."""
    z = 1.959963984540054 + 0.8416212335729143
    assert math.ceil((z * 1.0 / 0.1) ** 2) == 785
    assert 785 <= sig.matches_needed(1.0, 0.1) <= 788
    assert sig.matches_needed(2.0, -1.0) == sig.matches_needed(1.0, 0.5) == 34
    assert sig.matches_needed(1.0, 0.5, two_sided=False) == 27
    assert sig.matches_needed(1.0, 0.0) == math.inf and sig.matches_needed(0.0, 0.3) == 2


def test_matches_needed_is_the_first_with_the_power():
    n = sig.matches_needed(1.0, 0.3)
    assert sig.paired_power(n, 0.3) >= 0.8 > sig.paired_power(n - 1, 0.3)
