"""Statistics over seeds: Wilson intervals, bootstrap intervals, probability of improvement,
and the three verdicts a claim can get (holds, does not hold, cannot tell).

The unit of replication is the run (one seed). Every interval here resamples runs, never
rounds: rounds within a run share a learner and are not independent. The bootstrap is a
seeded percentile bootstrap in numpy, so a report is reproducible to the last digit.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

#: Resamples per bootstrap interval; percentile bounds move by well under 1% of the width
#: between runs of 10,000 resamples.
N_RESAMPLES = 10_000
LEVEL = 0.95

HOLDS = "holds"
DOES_NOT_HOLD = "does not hold"
CANNOT_TELL = "cannot tell"


@dataclass(frozen=True)
class Interval:
    """A point estimate with its interval; NaN everywhere when there are no data.

    Attributes:
        est: The point estimate.
        lo: Lower bound.
        hi: Upper bound.
        n: Number of runs (seeds) the estimate rests on.
    """

    est: float
    lo: float
    hi: float
    n: int = 0

    @property
    def defined(self) -> bool:
        """True when the interval has finite-or-infinite bounds, not NaN."""
        return not (math.isnan(self.lo) or math.isnan(self.hi))

    def contains(self, value: float) -> bool:
        """``lo <= value <= hi`` (False when undefined)."""
        return self.defined and self.lo <= value <= self.hi


NAN = Interval(math.nan, math.nan, math.nan, 0)


def wilson(successes: int, n: int, level: float = LEVEL) -> Interval:
    """Wilson score interval for a proportion (no continuity correction).

    Matches Newcombe (1998), method 3: 81/263 -> [0.2553, 0.3662].
    """
    if n <= 0:
        return NAN
    from scipy.stats import binomtest

    ci = binomtest(int(successes), int(n)).proportion_ci(confidence_level=level,
                                                         method="wilson")
    return Interval(successes / n, float(ci.low), float(ci.high), int(n))


def _stat_fn(stat: str | Callable) -> Callable:
    if callable(stat):
        return stat
    fns = {"mean": np.mean, "median": np.median}
    if stat not in fns:
        raise ValueError(f"unknown statistic {stat!r}; known: {', '.join(fns)}")
    return fns[stat]


def _clean(values: Sequence[float] | np.ndarray, keep_inf: bool) -> np.ndarray:
    a = np.asarray(values, dtype=float).ravel()
    a = a[~np.isnan(a)]
    return a if keep_inf else a[np.isfinite(a)]


def _bounds(boot: np.ndarray, level: float) -> tuple[float, float]:
    alpha = (1 - level) / 2
    boot = boot[~np.isnan(boot)]
    if len(boot) == 0:
        return math.nan, math.nan
    # inverted_cdf takes order statistics without interpolating, so an interval whose
    # upper end is "never converged" (inf) stays inf instead of turning into NaN.
    lo, hi = np.quantile(boot, [alpha, 1 - alpha], method="inverted_cdf")
    return float(lo), float(hi)


def bootstrap(values: Sequence[float] | np.ndarray, stat: str | Callable = "mean",
              level: float = LEVEL, n_resamples: int = N_RESAMPLES, seed: int = 0,
              keep_inf: bool = False) -> Interval:
    """Percentile bootstrap interval of ``stat`` over runs.

    Args:
        values: One value per run (seed). NaN entries are dropped.
        stat: ``"mean"``, ``"median"`` or a function ``f(array, axis=1)``.
        keep_inf: Keep +inf entries (e.g. "never converged" in a median); otherwise they
            are dropped like NaN.

    Returns:
        The statistic of the data and its interval; NaN for no data. With a single run
        the estimate is given but the bounds are NaN: one seed has no spread to resample.
    """
    a = _clean(values, keep_inf)
    if len(a) == 0:
        return NAN
    f = _stat_fn(stat)
    est = float(f(a))
    if len(a) < 2:
        return Interval(est, math.nan, math.nan, len(a))
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(a), size=(n_resamples, len(a)))
    with np.errstate(invalid="ignore"):
        boot = f(a[idx], axis=1)
    lo, hi = _bounds(np.asarray(boot, dtype=float), level)
    return Interval(est, lo, hi, len(a))


def bootstrap_two(a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray,
                  fn: Callable[[np.ndarray, np.ndarray], np.ndarray],
                  level: float = LEVEL, n_resamples: int = N_RESAMPLES, seed: int = 0,
                  keep_inf: bool = False) -> Interval:
    """Percentile bootstrap of a two-group quantity, resampling each group's runs.

    Args:
        fn: ``fn(A, B)`` with A of shape (r, n_a) and B of shape (r, n_b), returning r
            values; it is also called once on the data (r = 1) for the estimate.

    The groups are resampled independently: seed n of one learner is not paired with
    seed n of another (their random streams differ after the first decision). A group
    with a single run gives NaN bounds (see :func:`bootstrap`).
    """
    x, y = _clean(a, keep_inf), _clean(b, keep_inf)
    if len(x) == 0 or len(y) == 0:
        return NAN
    with np.errstate(invalid="ignore", divide="ignore"):
        est = float(np.asarray(fn(x[None, :], y[None, :])).ravel()[0])
        if min(len(x), len(y)) < 2:
            return Interval(est, math.nan, math.nan, min(len(x), len(y)))
        rng = np.random.default_rng(seed)
        xs = x[rng.integers(0, len(x), size=(n_resamples, len(x)))]
        ys = y[rng.integers(0, len(y), size=(n_resamples, len(y)))]
        boot = np.asarray(fn(xs, ys), dtype=float)
    lo, hi = _bounds(boot, level)
    return Interval(est, lo, hi, min(len(x), len(y)))


def mean_difference(a, b, **kw) -> Interval:
    """mean(a) - mean(b) with a bootstrap interval over runs."""
    return bootstrap_two(a, b, lambda x, y: x.mean(axis=1) - y.mean(axis=1), **kw)


def relative_reduction(a, b, **kw) -> Interval:
    """1 - mean(a) / mean(b): how much lower a is than b, as a share of b."""
    return bootstrap_two(a, b, lambda x, y: 1.0 - x.mean(axis=1) / y.mean(axis=1), **kw)


def _superiority(x: np.ndarray, y: np.ndarray, lower_is_better: bool) -> np.ndarray:
    # x (r, n_a), y (r, n_b) -> (r,): P(X better than Y) + P(tie) / 2 over all pairs.
    xa, yb = x[:, :, None], y[:, None, :]
    better = (xa < yb) if lower_is_better else (xa > yb)
    tie = xa == yb  # inf == inf: two never-converged runs tie
    return (better.mean(axis=(1, 2)) + 0.5 * tie.mean(axis=(1, 2)))


def prob_improvement(a, b, lower_is_better: bool = True, **kw) -> Interval:
    """Probability that a random run of ``a`` beats a random run of ``b`` (ties count
    half), with a bootstrap interval over runs.

    This is the Vargha-Delaney A (Mann-Whitney U / (n_a n_b)); 0.5 means no difference.
    It uses only the order of values, so "never converged" can enter as +inf and loses
    to every run that converged.
    """
    kw.setdefault("keep_inf", True)
    return bootstrap_two(a, b, lambda x, y: _superiority(x, y, lower_is_better), **kw)


def verdict_above(ci: Interval, threshold: float = 0.0) -> str:
    """A directional claim ("a is better than b") from the interval of the improvement.

    holds: the whole interval is above ``threshold``; does not hold: none of it is
    (``hi <= threshold``); cannot tell: it straddles the threshold or is undefined.
    """
    if not ci.defined:
        return CANNOT_TELL
    if ci.lo > threshold:
        return HOLDS
    if ci.hi <= threshold:
        return DOES_NOT_HOLD
    return CANNOT_TELL


def verdict_near(ci: Interval, value: float, tolerance: float) -> str:
    """A point claim ("converges in 3 rounds") against the interval of the measurement.

    holds: the whole interval lies within ``value +- tolerance``; does not hold: the
    whole interval lies outside it; cannot tell: it overlaps the band's edge or is
    undefined. An interval that merely contains the value but is wider than the band
    cannot confirm it.
    """
    if not ci.defined:
        return CANNOT_TELL
    lo_band, hi_band = value - tolerance, value + tolerance
    if lo_band <= ci.lo and ci.hi <= hi_band:
        return HOLDS
    if ci.hi < lo_band or ci.lo > hi_band:
        return DOES_NOT_HOLD
    return CANNOT_TELL


def iqr(values: Sequence[float] | np.ndarray) -> tuple[float, float, float]:
    """Median, 25th and 75th percentiles (linear, as ``np.median``); +inf entries allowed.

    A quantile that falls beyond the largest finite value lies among the censored
    (+inf, "never converged") runs and is reported as +inf. NaN entries are dropped.
    """
    a = _clean(values, keep_inf=True)
    if len(a) == 0:
        return math.nan, math.nan, math.nan
    finite = a[np.isfinite(a)]
    top = float(finite.max()) if len(finite) else -math.inf
    big = np.where(np.isfinite(a), a, 1e300)
    q = np.quantile(big, [0.5, 0.25, 0.75])
    q50, q25, q75 = (math.inf if v > top else float(v) for v in q)
    return q50, q25, q75


def newcombe_difference(k1: int, n1: int, k2: int, n2: int, level: float = LEVEL) -> Interval:
    """p1 - p2 for two independent proportions with Newcombe's hybrid score interval
    (Newcombe 1998, method 10), built from the two Wilson intervals.

    Used for success-rate differences instead of a bootstrap: with 20 runs a group that
    succeeded every time gives every bootstrap resample the same value, and the bootstrap
    interval collapses to a point; this one keeps the uncertainty of each Wilson interval.
    Newcombe's example 56/70 - 48/80 -> [0.0524, 0.3339].
    """
    if n1 <= 0 or n2 <= 0:
        return NAN
    a, b = wilson(k1, n1, level), wilson(k2, n2, level)
    d = a.est - b.est
    lo = d - math.sqrt((a.est - a.lo) ** 2 + (b.hi - b.est) ** 2)
    hi = d + math.sqrt((a.hi - a.est) ** 2 + (b.est - b.lo) ** 2)
    return Interval(d, lo, hi, min(n1, n2))


#: The power statement's test: two-sided at this alpha, with this power.
POWER_ALPHA, POWER = 0.05, 0.80


def _z_sum(alpha: float, power: float) -> float:
    from scipy.stats import norm

    return float(norm.ppf(1 - alpha / 2) + norm.ppf(power))


def detectable_share_difference(n: int, p: float, alpha: float = POWER_ALPHA,
                                power: float = POWER) -> float:
    """The smallest difference from a share ``p`` that a two-sided test of two shares
    over ``n`` runs each detects with ``power`` at ``alpha`` (Cohen's h, the arcsine
    scale: h = (z_{1-alpha/2} + z_power) * sqrt(2 / n)); the nearer of the differences
    upwards and downwards that stay within [0, 1]. NaN for no runs."""
    if n <= 0 or math.isnan(p):
        return math.nan
    h = _z_sum(alpha, power) * math.sqrt(2 / n)
    base = math.asin(math.sqrt(p))
    diffs = [abs(math.sin(base + s * h / 2) ** 2 - p) for s in (1, -1)
             if 0 <= base + s * h / 2 <= math.pi / 2]
    return min(diffs) if diffs else math.nan


def detectable_mean_difference(n: int, sd: float, alpha: float = POWER_ALPHA,
                               power: float = POWER) -> float:
    """The smallest difference of two means over ``n`` runs each, of spread ``sd``,
    that a two-sided test detects with ``power`` at ``alpha`` (normal approximation:
    (z_{1-alpha/2} + z_power) * sd * sqrt(2 / n)). NaN for no runs."""
    if n <= 0 or math.isnan(sd):
        return math.nan
    return _z_sum(alpha, power) * sd * math.sqrt(2 / n)
