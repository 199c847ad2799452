"""The report's statistics against independent references: scipy's bootstrap and
Mann-Whitney U, published worked examples, and verdicts written out by hand.

A percentile bound from B resamples has a Monte Carlo error: for a bootstrap
distribution of spread s, the 2.5% quantile's standard error is about
sqrt(0.025 * 0.975 / B) / phi(1.96) * s = 0.0189 s / sqrt(B / 20,000). Two independent
estimates (ours and scipy's, B = 20,000 each) then differ by 0.027 s in standard
deviation; the tolerance :func:`mc_tol` is four of those, about 5% of an interval's
half-width. A 93% interval in place of a 95% one moves each bound by 0.15 s: outside it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats as sps

from hcnm_lab.report import stats
from hcnm_lab.report.stats import Interval

B = 20_000


def mc_tol(boot_sd: float, n_resamples: int = B) -> float:
    """Four standard deviations of the difference of two percentile bounds."""
    per = math.sqrt(0.025 * 0.975 / n_resamples) / sps.norm.pdf(1.96)
    return 4 * math.sqrt(2) * per * boot_sd


def scipy_two(x, y, fn) -> tuple[float, float, float]:
    """scipy's percentile bootstrap of ``fn(x, y)`` resampling each group on its own
    (``paired=False``); returns (low, high, standard error)."""
    res = sps.bootstrap((x, y), lambda a, b, axis: fn(a, b, axis), paired=False,
                        vectorized=True, method="percentile", n_resamples=B,
                        random_state=np.random.default_rng(12345))
    return res.confidence_interval.low, res.confidence_interval.high, res.standard_error


@pytest.fixture(scope="module")
def groups():
    rng = np.random.default_rng(7)
    return rng.gamma(4.0, 50.0, 60), rng.gamma(3.0, 60.0, 45)  # times of two learners


def test_mean_difference_is_scipys_two_sample_bootstrap(groups):
    x, y = groups
    iv = stats.mean_difference(x, y, n_resamples=B)
    lo, hi, se = scipy_two(x, y, lambda a, b, axis: a.mean(axis) - b.mean(axis))
    assert iv.est == pytest.approx(x.mean() - y.mean(), rel=1e-12)
    tol = mc_tol(se)
    assert abs(iv.lo - lo) < tol and abs(iv.hi - hi) < tol, (iv, lo, hi, tol)
    # a 93% interval is not a 95% one: the check can tell them apart
    narrow = stats.mean_difference(x, y, n_resamples=B, level=0.93)
    assert abs(narrow.lo - lo) > tol and abs(narrow.hi - hi) > tol


def test_relative_reduction_is_scipys_two_sample_bootstrap(groups):
    x, y = groups
    iv = stats.relative_reduction(x, y, n_resamples=B)
    lo, hi, se = scipy_two(x, y, lambda a, b, axis: 1 - a.mean(axis) / b.mean(axis))
    assert iv.est == pytest.approx(1 - x.mean() / y.mean(), rel=1e-12)
    tol = mc_tol(se)
    assert abs(iv.lo - lo) < tol and abs(iv.hi - hi) < tol, (iv, lo, hi, tol)


def test_one_sample_bootstrap_is_scipys():
    x = np.random.default_rng(1).normal(10.0, 2.0, 400)
    iv = stats.bootstrap(x, "mean", n_resamples=B)
    res = sps.bootstrap((x,), np.mean, method="percentile", n_resamples=B,
                        random_state=np.random.default_rng(5))
    tol = mc_tol(res.standard_error)
    assert abs(iv.lo - res.confidence_interval.low) < tol
    assert abs(iv.hi - res.confidence_interval.high) < tol


def test_probability_of_improvement_is_mann_whitney_u_over_the_pairs(groups):
    """Its estimate is U / (n_a n_b) from scipy's Mann-Whitney U (ties half), for lower
    and for higher is better; its interval is scipy's bootstrap of that statistic."""
    x, y = groups
    x = np.round(x, -1)  # ties
    y = np.round(y, -1)
    u = sps.mannwhitneyu(x, y).statistic  # pairs with x > y, ties counting half
    n = len(x) * len(y)
    assert stats.prob_improvement(x, y, lower_is_better=False).est == pytest.approx(u / n)
    iv = stats.prob_improvement(x, y, n_resamples=B)
    assert iv.est == pytest.approx(1 - u / n)

    def a12(a, b, axis):
        aa, bb = np.moveaxis(a, axis, -1)[..., :, None], np.moveaxis(b, axis, -1)[..., None, :]
        return ((aa < bb) + 0.5 * (aa == bb)).mean(axis=(-2, -1))

    lo, hi, se = scipy_two(x, y, a12)
    tol = mc_tol(se)
    assert abs(iv.lo - lo) < tol and abs(iv.hi - hi) < tol, (iv, lo, hi, tol)


def test_probability_of_improvement_with_never_converged_runs():
    """+inf (never converged) loses to every finite time and ties with itself; by hand:
    a = [10, inf], b = [20, inf]: pairs (10<20) 1, (10<inf) 1, (inf vs 20) 0,
    (inf vs inf) 0.5 -> 2.5 / 4."""
    assert stats.prob_improvement([10.0, math.inf], [20.0, math.inf]).est == 0.625


# -- verdicts, written out by hand ----------------------------------------------------
@pytest.mark.parametrize(("lo", "hi", "threshold", "want"), [
    (0.1, 0.4, 0.0, stats.HOLDS),          # all above 0
    (0.0, 0.4, 0.0, stats.CANNOT_TELL),    # touches 0
    (-0.2, 0.3, 0.0, stats.CANNOT_TELL),   # straddles
    (-0.5, 0.0, 0.0, stats.DOES_NOT_HOLD),  # none above 0
    (-0.5, -0.1, 0.0, stats.DOES_NOT_HOLD),
    (0.55, 0.7, 0.5, stats.HOLDS),         # P(sooner) above one half
    (0.25, 0.40, 0.5, stats.DOES_NOT_HOLD),
    (math.nan, math.nan, 0.0, stats.CANNOT_TELL)])
def test_verdict_above_by_hand(lo, hi, threshold, want):
    assert stats.verdict_above(Interval(0.0, lo, hi), threshold) == want


@pytest.mark.parametrize(("lo", "hi", "want"), [
    (2.5, 3.5, stats.HOLDS),             # within 3 +- 1
    (2.0, 4.0, stats.HOLDS),             # the band's edges count
    (4.0, 5.0, stats.CANNOT_TELL),       # overlaps the upper edge
    (4.5, 6.0, stats.DOES_NOT_HOLD),     # wholly above
    (0.5, 1.5, stats.DOES_NOT_HOLD),     # wholly below
    (1.0, 6.0, stats.CANNOT_TELL),       # contains 3 but is wider than the band
    (math.nan, 3.0, stats.CANNOT_TELL)])
def test_verdict_near_by_hand(lo, hi, want):
    assert stats.verdict_near(Interval(3.0, lo, hi), 3.0, 1.0) == want


# -- the helpers against known values (Newcombe 1998's tables, closed forms) ----------
@pytest.mark.parametrize(("k", "n", "lo", "hi"), [
    (81, 263, 0.2553, 0.3662), (15, 148, 0.0624, 0.1605), (0, 20, 0.0, 0.1611),
    (1, 29, 0.0061, 0.1718)])
def test_wilson_matches_newcombe_1998(k, n, lo, hi):  # Table I, method 3
    iv = stats.wilson(k, n)
    assert (round(iv.lo, 4), round(iv.hi, 4)) == (lo, hi)
    assert iv.est == k / n


def test_wilson_closed_form_and_empty():
    k, n, z = 19, 20, 1.959963984540054
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    iv = stats.wilson(k, n)
    assert iv.lo == pytest.approx(centre - half) and iv.hi == pytest.approx(centre + half)
    assert not stats.wilson(0, 0).defined


@pytest.mark.parametrize(("a", "b", "lo", "hi"), [
    ((56, 70), (48, 80), 0.0524, 0.3339), ((9, 10), (3, 10), 0.1705, 0.8090)])
def test_newcombe_difference_matches_published(a, b, lo, hi):
    iv = stats.newcombe_difference(*a, *b)
    assert (round(iv.lo, 4), round(iv.hi, 4)) == (lo, hi)


def test_bootstrap_known_cases():
    assert stats.bootstrap([3.0, 3.0, 3.0]) == Interval(3.0, 3.0, 3.0, 3)
    one = stats.bootstrap([7.0])
    assert one.est == 7.0 and not one.defined  # one seed: no interval
    assert not stats.bootstrap([]).defined
    x = np.random.default_rng(1).normal(10.0, 2.0, 400)
    iv = stats.bootstrap(x, "mean")
    se = x.std(ddof=1) / math.sqrt(len(x))
    assert iv.lo == pytest.approx(x.mean() - 1.96 * se, abs=0.1 * se * 1.96)
    assert iv.hi == pytest.approx(x.mean() + 1.96 * se, abs=0.1 * se * 1.96)
    # scipy's bootstrap as the reference, to its Monte Carlo error: test_report_stats.py
    assert stats.bootstrap(x, seed=3) == stats.bootstrap(x, seed=3)  # seeded: reproducible


def test_median_with_never_converged():
    r = [2.0, 3.0, math.inf, math.inf, math.inf]
    iv = stats.bootstrap(r, "median", keep_inf=True)
    assert math.isinf(iv.est) and math.isinf(iv.hi) and iv.lo >= 2.0
    assert stats.iqr([1.0, 2.0, 3.0, math.inf]) == (2.5, 1.75, math.inf)
    assert stats.iqr([1.0, 2.0, 3.0, 4.0, 5.0]) == (3.0, 2.0, 4.0)


def test_probability_of_improvement_is_mann_whitney():
    from scipy.stats import mannwhitneyu

    rng = np.random.default_rng(2)
    a, b = rng.integers(1, 8, 15).astype(float), rng.integers(2, 10, 12).astype(float)
    u = mannwhitneyu(b, a).statistic  # U counts b > a, ties half: a lower = better
    assert stats.prob_improvement(a, b).est == pytest.approx(u / (len(a) * len(b)))
    assert stats.prob_improvement([1, 2, 3], [4, 5, 6]).est == 1.0
    assert stats.prob_improvement([1, 2], [1, 2]).est == 0.5
    never = stats.prob_improvement([5.0, math.inf], [math.inf, math.inf])
    assert never.est == 0.75  # a converged run beats a never-converged one; inf ties inf


def test_verdict_rules():
    assert stats.verdict_above(Interval(0.2, 0.05, 0.4)) == stats.HOLDS
    assert stats.verdict_above(Interval(-0.2, -0.4, -0.05)) == stats.DOES_NOT_HOLD
    assert stats.verdict_above(Interval(0.0, 0.0, 0.0)) == stats.DOES_NOT_HOLD
    assert stats.verdict_above(Interval(0.1, -0.1, 0.3)) == stats.CANNOT_TELL
    assert stats.verdict_above(stats.NAN) == stats.CANNOT_TELL
    assert stats.verdict_near(Interval(3, 2.5, 3.5), 3, 1) == stats.HOLDS
    assert stats.verdict_near(Interval(3, 1, 8), 3, 1) == stats.CANNOT_TELL  # too wide
    assert stats.verdict_near(Interval(7, 6, 9), 3, 1) == stats.DOES_NOT_HOLD
    assert stats.verdict_near(Interval(math.inf, 6, math.inf), 3, 1) == stats.DOES_NOT_HOLD
