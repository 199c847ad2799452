"""The report's charts drawn from plain data (hcnm_lab.figures.charts): each draws what
it is handed, per panel and learner, and nothing for a learner without runs."""

import numpy as np
import pandas as pd
from matplotlib.collections import PathCollection
from matplotlib.container import BarContainer, ErrorbarContainer

from hcnm_lab.figures import charts

LEARNERS = [charts.Learner("hcnm", "HCNM", "tab:blue"), charts.Learner("cnm", "CNM", "tab:orange")]


def test_convergence_time_draws_each_seed_and_an_interval_only_where_defined():
    panels = {"mixed": [charts.Dots(np.array([10.0, 20.0, 30.0]), 4, (20.0, 12.0, 28.0)),
                        charts.Dots(np.array([50.0]), 3)],
              "static": [None, charts.Dots(np.array([]), 5)]}
    fig = charts.convergence_time(panels, LEARNERS)
    mixed, static = fig.axes
    assert [len(c.get_offsets()) for c in mixed.collections
            if isinstance(c, PathCollection)] == [3, 1]
    bars = [c for c in mixed.containers if isinstance(c, ErrorbarContainer)]
    assert len(bars) == 1 and bars[0].lines[0].get_ydata()[0] == 20.0
    assert [t.get_text() for t in mixed.texts] == ["3/4\nconverged", "1/3\nconverged"]
    # no runs of hcnm here: no mark for it; cnm's 5 seeds, none converged
    assert [t.get_text() for t in static.texts] == ["0/5\nconverged", "no seed converged"]


def test_success_rate_stars_the_papers_value_once_in_the_legend():
    summary = pd.DataFrame([
        {"scene": s, "learner": le.name, "success_rate": 0.5, "success_lo": 0.3,
         "success_hi": 0.7, "successes": 5, "runs": 10}
        for s in ("static", "mixed") for le in LEARNERS])
    paper = {("mixed", "hcnm"): 0.94, ("mixed", "cnm"): 0.80}
    fig = charts.success_rate(summary, ["static", "mixed"], LEARNERS, paper, "paper")
    ax = fig.axes[0]
    stars = [ln for ln in ax.lines if ln.get_marker() == "*"]
    assert sorted(float(s.get_ydata()[0]) for s in stars) == [0.8, 0.94]
    assert sorted(t.get_text() for t in ax.get_legend().get_texts()) == ["CNM", "HCNM", "paper"]
    heights = [r.get_height() for c in ax.containers if isinstance(c, BarContainer) for r in c]
    assert heights == [0.5] * 4


def test_converged_rounds_draws_the_shares_it_is_handed_and_the_never_bin():
    shares = np.array([0.25, 0.5, 0.0, 0.25])
    fig = charts.converged_rounds({"mixed": [(shares, 4), None]}, LEARNERS, 3)
    ax = fig.axes[0]
    bars = [c for c in ax.containers if isinstance(c, BarContainer)]
    assert len(bars) == 1 and [r.get_height() for r in bars[0]] == list(shares)
    assert [t.get_text() for t in ax.get_xticklabels()] == ["1", "2", "3", "never"]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["HCNM (n=4)"]


def test_profiles_and_curves_draw_a_line_and_band_per_learner_with_data():
    x = np.linspace(0, 1, 5)
    b = charts.Band(x, x, x - 0.1, x + 0.1)
    fig = charts.profiles({"paper (4)": [b, None]}, LEARNERS)
    assert len(fig.axes[0].lines) == 1 and fig.axes[0].get_title() == "paper (4)"
    rounds = charts.Band(np.array([1.0, 2.0, 5.0]), np.array([0.1, 0.2, 0.3]),
                         np.array([0.0, 0.1, 0.2]), np.array([0.2, 0.3, 0.4]))
    fig = charts.curves([("converged share", {"mixed": [rounds, rounds]}),
                         ("SPL", {"mixed": [None, rounds]})], LEARNERS, 10)
    top, bottom = fig.axes
    assert len(top.lines) == 3 and len(bottom.lines) == 2  # the learners' and the paper's
    assert top.lines[-1].get_xdata()[0] == 10
