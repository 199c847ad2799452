"""How the report writes numbers: rounds (``>10`` for never), rates with intervals,
differences in points, estimates with intervals, convergence times."""

from __future__ import annotations

import math

import pandas as pd

from hcnm_lab.report import stats
from hcnm_lab.report.stats import Interval
from hcnm_lab.report.tables import convergence_times


def fmt_round(v: float, max_rounds: int | None = None) -> str:
    """A round number; +inf (never converged) as ``>max_rounds``."""
    if isinstance(v, float) and math.isnan(v):
        return "-"
    if math.isinf(v):
        return f">{max_rounds}" if max_rounds else "never"
    return f"{v:g}"


def fmt_pct_ci(iv: Interval) -> str:
    """``95% [84, 99]``."""
    if not iv.defined:
        return "-"
    return f"{iv.est:.0%} [{iv.lo * 100:.0f}, {iv.hi * 100:.0f}]"


def fmt_pts(v: float) -> str:
    """A difference of rates in percentage points: ``+14``."""
    return "-" if math.isnan(v) else f"{v * 100:+.0f}"


def fmt_ci(est: float, lo: float, hi: float, digits: int = 1, n: int | None = None) -> str:
    """``3.1 [2.0, 4.2] (n=9)``; ``-`` for no estimate, no interval for one seed."""
    if math.isnan(est):
        return "-"
    s = f"{est:.{digits}f}"
    if not (math.isnan(lo) or math.isnan(hi)):  # one seed: no interval to show
        s += f" [{lo:.{digits}f}, {hi:.{digits}f}]"
    return s if n is None else f"{s} (n={n})"


def fmt_time(g: pd.DataFrame) -> str:
    """Mean convergence time over the converged seeds with its bootstrap interval (one
    converged seed: its time alone)."""
    iv = stats.bootstrap(convergence_times(g), "mean")
    if math.isnan(iv.est):
        return "none converged"
    if not iv.defined:  # one converged seed: its time, no interval
        return f"{iv.est:.0f} s (n={iv.n})"
    return f"{iv.est:.0f} s [{iv.lo:.0f}, {iv.hi:.0f}] (n={iv.n})"
