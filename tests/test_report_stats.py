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
    (1.0, 2.0, stats.CANNOT_TELL),       # touches the lower edge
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


# -- edges, written out by hand ---------------------------------------------------------
def test_an_interval_is_defined_only_with_both_bounds_and_contains_its_ends():
    assert Interval(1.0, 0.0, 2.0).defined and Interval(1.0, 0.0, math.inf).defined
    assert not Interval(1.0, math.nan, 2.0).defined
    assert not Interval(1.0, 0.0, math.nan).defined
    iv = Interval(1.0, 0.5, 2.0)
    assert iv.contains(0.5) and iv.contains(2.0) and iv.contains(1.0)
    assert not iv.contains(0.49) and not iv.contains(2.01)
    assert not Interval(1.0, math.nan, 2.0).contains(1.0)
    assert stats.NAN.n == 0 and math.isnan(stats.NAN.est) and Interval(1, 0, 2).n == 0
    assert (stats.N_RESAMPLES, stats.LEVEL) == (10_000, 0.95)
    assert (stats.HOLDS, stats.DOES_NOT_HOLD, stats.CANNOT_TELL) \
        == ("holds", "does not hold", "cannot tell")


def wilson_closed_form(k: int, n: int, z: float) -> tuple[float, float]:
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return centre - half, centre + half


def test_wilson_and_newcombe_at_another_level():
    """A 90% interval uses z = 1.6449 (the normal's 95th percentile), not 1.96."""
    z = sps.norm.ppf(0.95)
    lo, hi = wilson_closed_form(7, 12, z)
    iv = stats.wilson(7, 12, level=0.90)
    assert iv.lo == pytest.approx(lo) and iv.hi == pytest.approx(hi)
    assert (iv.est, iv.n) == (7 / 12, 12)
    # Newcombe's method 10 from those Wilson bounds, by hand: 7/12 - 3/10
    l1, u1 = lo, hi
    l2, u2 = wilson_closed_form(3, 10, z)
    d = 7 / 12 - 3 / 10
    want_lo = d - math.sqrt((7 / 12 - l1) ** 2 + (u2 - 3 / 10) ** 2)
    want_hi = d + math.sqrt((u1 - 7 / 12) ** 2 + (3 / 10 - l2) ** 2)
    nd = stats.newcombe_difference(7, 12, 3, 10, level=0.90)
    assert nd.lo == pytest.approx(want_lo) and nd.hi == pytest.approx(want_hi)
    assert nd.est == pytest.approx(d) and nd.n == 10  # the smaller group's seeds


def test_no_runs_no_interval():
    for k1, n1, k2, n2 in [(0, 0, 3, 4), (3, 4, 0, 0), (0, -1, 3, 4), (3, 4, 0, -1)]:
        assert stats.newcombe_difference(k1, n1, k2, n2) == stats.NAN
    assert stats.wilson(0, -1) == stats.NAN and stats.wilson(0, 0) == stats.NAN
    assert stats.bootstrap([math.nan, math.inf]) == stats.NAN  # neither is a value
    assert stats.bootstrap_two([], [1.0, 2.0], lambda x, y: x.mean(axis=1)) == stats.NAN
    assert stats.bootstrap_two([1.0, 2.0], [math.nan], lambda x, y: x.mean(axis=1)) \
        == stats.NAN


def test_two_seeds_already_have_an_interval():
    # two seeds 1 and 100: a quarter of the resamples are all 1 (mean 1), a quarter all
    # 100, so the 2.5% and 97.5% points are 1 and 100 exactly
    iv = stats.bootstrap([1.0, 100.0])
    assert iv == Interval(50.5, 1.0, 100.0, 2)
    # two groups of two: each extreme pair of resamples has chance 1/16 > 2.5%
    d = stats.mean_difference([1.0, 3.0], [10.0, 20.0])
    assert d == Interval(2.0 - 15.0, 1.0 - 20.0, 3.0 - 10.0, 2)
    one = stats.mean_difference([1.0, 3.0, 5.0], [10.0])  # one seed: estimate only
    assert one.est == 3.0 - 10.0 and one.n == 1 and not one.defined
    assert math.isnan(one.lo) and math.isnan(one.hi)
    # +inf is dropped unless asked for: 1, 3 (and inf) against 10, 20
    assert stats.mean_difference([1.0, 3.0, math.inf], [10.0, 20.0]).est == 2.0 - 15.0
    # ties count half in each resample: a = 1, 2 against b = 2, 2. A resample of a that
    # is 1, 1 (chance 1/4) beats b in every pair: 1; one that is 2, 2 (1/4) ties every
    # pair: 1/2; else 3/4. So the interval is [0.5, 1] exactly
    assert stats.prob_improvement([1.0, 2.0], [2.0, 2.0]) == Interval(0.75, 0.5, 1.0, 2)
    assert stats.mean_difference([10.0], [1.0, 3.0]).n == 1


def test_bootstrap_defaults_are_the_documented_ones():
    """The default is 10,000 resamples from seed 0, at 95%: a report reproduces exactly."""
    x = np.random.default_rng(3).normal(0.0, 1.0, 30)
    y = np.random.default_rng(4).normal(1.0, 1.0, 25)
    iv = stats.bootstrap(x)
    assert iv == stats.bootstrap(x, "mean", 0.95, 10_000, 0)
    assert iv != stats.bootstrap(x, seed=1)  # the seed matters: the check can tell
    fn = stats.mean_difference
    assert fn(x, y) == fn(x, y, level=0.95, n_resamples=10_000, seed=0)
    assert fn(x, y) != fn(x, y, seed=1)
    p = stats.prob_improvement(x, y)
    assert p == stats.prob_improvement(x, y, seed=0, n_resamples=10_000, keep_inf=True)


def test_a_statistic_is_mean_median_or_a_function():
    assert stats.bootstrap([1.0, 2.0, 9.0], "median").est == 2.0
    assert stats.bootstrap([1.0, 2.0, 9.0], "mean").est == 4.0
    top = stats.bootstrap([1.0, 2.0, 9.0], np.max)  # three seeds: 1/27 > 2.5% all-1
    assert top == Interval(9.0, 1.0, 9.0, 3)
    with pytest.raises(ValueError, match=r"^unknown statistic 'mode'; known: mean, "
                                         r"median$"):
        stats.bootstrap([1.0, 2.0], "mode")
    # a statistic that is NaN in every resample: no interval, not an error
    nan_stat = stats.bootstrap([1.0, 2.0], lambda a, axis=None: np.full(
        np.shape(a)[0] if axis else (), np.nan) if axis else math.nan)
    assert math.isnan(nan_stat.est) and not nan_stat.defined and nan_stat.n == 2


def test_a_median_that_is_never_converged_has_an_infinite_upper_bound():
    # 2 and never: resample medians are 2 (a quarter), else never; percentiles by order
    # statistic, so the upper end is inf, not the NaN an interpolation of inf gives
    iv = stats.bootstrap([2.0, math.inf], "median", keep_inf=True)
    assert (iv.est, iv.lo, iv.hi, iv.n) == (math.inf, 2.0, math.inf, 2)
    assert stats.bootstrap([2.0, math.inf], "median") == Interval(2.0, math.nan, math.nan, 1)


def test_quartiles_by_hand():
    assert all(math.isnan(v) for v in stats.iqr([]))
    assert stats.iqr([3.0]) == (3.0, 3.0, 3.0)
    assert stats.iqr([math.inf, math.inf]) == (math.inf, math.inf, math.inf)
    # 1, 3, 3: the median and the 75th percentile fall on the largest finite value, 3,
    # which is a value, not beyond it
    assert stats.iqr([1.0, 3.0, 3.0]) == (3.0, 2.0, 3.0)
    assert stats.iqr([1.0, math.nan, 3.0]) == (2.0, 1.5, 2.5)


def test_one_run_has_a_wilson_interval_and_a_newcombe_difference():
    """n = 1 by the closed form: 1 of 1 gives [1 / (1 + z^2), 1], 0 of 1 [0, z^2 / (1 + z^2)];
    their Newcombe difference 1 - sqrt((1 - l1)^2 + u2^2) .. 1 + 0."""
    z2 = 1.959963984540054 ** 2
    one = stats.wilson(1, 1)
    assert one.lo == pytest.approx(1 / (1 + z2)) and one.hi == pytest.approx(1.0)
    zero = stats.wilson(0, 1)
    assert zero.lo == pytest.approx(0.0, abs=1e-12) and zero.hi == pytest.approx(z2 / (1 + z2))
    d = stats.newcombe_difference(1, 1, 0, 1)
    assert d.est == 1.0 and d.n == 1 and d.hi == pytest.approx(1.0)
    assert d.lo == pytest.approx(1 - math.sqrt((1 - 1 / (1 + z2)) ** 2 + (z2 / (1 + z2)) ** 2))
    assert stats.newcombe_difference(0, 1, 1, 1).est == -1.0


def test_the_two_group_helpers_pass_their_options_on(groups):
    x, y = groups[0][:15], groups[1][:12]
    for fn in (stats.mean_difference, stats.relative_reduction, stats.prob_improvement):
        assert fn(x, y) != fn(x, y, seed=1), fn
        narrow = fn(x, y, level=0.5)
        assert narrow.hi - narrow.lo < fn(x, y).hi - fn(x, y).lo, fn
