"""Aggregates across scenes (hcnm_lab/report/aggregate.py) against rliable's definitions,
and the power statement's two formulas against Cohen's tables.

The rliable numbers below were computed with rliable 1.2.0's own ``rliable.metrics`` (it
installs with the pinned numpy and scipy; its bootstrap module does not import on
pandas 3, see the module's docstring):

    python -m venv /tmp/rl && . /tmp/rl/bin/activate
    pip install -c constraints.txt rliable==1.2.0
    python -c "import numpy as np, rliable.metrics as m; x = np.array(X); ..."

with X and Y the runs x tasks matrices below."""

import math

import numpy as np
import pytest

from hcnm_lab.report import aggregate as ag
from hcnm_lab.report import stats

#: rliable's layout: runs x tasks (scenes).
X = np.array([[0.1, 0.9, 0.5], [0.4, 0.2, 0.7], [0.8, 0.3, 0.6], [0.2, 1.0, 0.55]])
Y = np.array([[0.3, 0.8, 0.5], [0.1, 0.4, 0.9], [0.5, 0.3, 0.2], [0.6, 0.7, 0.5]])
B = np.array([[1, 0, 1], [1, 1, 0], [0, 1, 1], [1, 1, 1], [0, 0, 1]], float)


def scenes(m: np.ndarray) -> list[np.ndarray]:
    """The project's layout: one array of runs per scene."""
    return [m[:, j] for j in range(m.shape[1])]


def test_the_point_estimates_are_rliables():
    assert ag.iqm(scenes(X)) == pytest.approx(0.5083333333333333, abs=1e-15)  # aggregate_iqm
    assert ag.iqm(scenes(Y)) == pytest.approx(0.46666666666666673, abs=1e-15)
    assert ag.mean(scenes(X)) == pytest.approx(0.5208333333333334, abs=1e-15)  # aggregate_mean
    assert ag.iqm(scenes(B)) == pytest.approx(0.7777777777777778, abs=1e-15)
    assert ag.mean(scenes(B)) == pytest.approx(0.6666666666666666, abs=1e-15)
    # probability_of_improvement(X, Y) and (Y, X)
    assert ag.prob_improvement(scenes(X), scenes(Y)) == pytest.approx(0.5625, abs=1e-15)
    assert ag.prob_improvement(scenes(Y), scenes(X)) == pytest.approx(0.4375, abs=1e-15)
    # score_distributions(X, taus): the share of every run-task score above tau
    np.testing.assert_allclose(ag.profile(scenes(X), [0.0, 0.25, 0.5, 0.75, 1.0]),
                               [1.0, 0.75, 0.5, 0.25, 0.0])


def test_superiority_is_mann_whitney_u_over_the_pairs():
    from scipy.stats import mannwhitneyu

    rng = np.random.default_rng(1)
    for _ in range(100):  # ties plenty: five values
        a = rng.integers(0, 5, rng.integers(1, 30)).astype(float)
        b = rng.integers(0, 5, rng.integers(1, 30)).astype(float)
        u = mannwhitneyu(a, b, alternative="greater").statistic / (len(a) * len(b))
        assert ag._superiority(a, b) == pytest.approx(u, abs=1e-12)


def test_the_bootstrap_is_stratified_by_scene():
    # one scene all 0, the other all 1, with different seed counts: a resample within
    # each scene keeps both the mean over scenes (0.5) and the pooled IQM; a resample of
    # the pooled runs would move both
    sc = [np.zeros(7), np.ones(13)]
    for stat in ("mean", "iqm"):
        iv = ag.interval(sc, stat)
        assert iv.lo == iv.hi == iv.est and iv.n == 20, stat
    assert ag.interval(sc, "mean").est == 0.5
    lo_hi = ag.profile_band(sc, [0.5])
    assert lo_hi[0][0] == lo_hi[1][0] == lo_hi[2][0] == 13 / 20
    # with spread in a scene the interval opens and holds the estimate
    iv = ag.interval(scenes(X), "iqm")
    assert iv.lo < iv.est < iv.hi and iv.n == 12


def test_the_intervals_are_seeded_and_say_what_they_rest_on():
    a = ag.interval(scenes(X), "iqm", seed=3)
    assert a == ag.interval(scenes(X), "iqm", seed=3)
    assert ag.interval([[math.nan], []], "iqm") == stats.NAN  # no run at all
    one = ag.interval([[0.4], [0.6]], "mean")  # one seed a scene: no spread to resample
    assert one.est == 0.5 and math.isnan(one.lo) and one.n == 2
    p = ag.prob_improvement_interval(scenes(X), scenes(Y))
    assert p.lo <= 0.5625 <= p.hi and p.n == 3
    # a scene only one learner ran is left out of P(X > Y)
    left = ag.prob_improvement_interval([X[:, 0], X[:, 1]], [Y[:, 0], []])
    assert left.n == 1 and left.est == ag.prob_improvement([X[:, 0]], [Y[:, 0]])
    with pytest.raises(ValueError, match="known: iqm, mean"):
        ag.interval(scenes(X), "median")


def test_the_report_tables_aggregate_the_paper_and_the_heldout_scenes_apart():
    from report_runs import table_of_runs

    runs = table_of_runs(10)
    across = ag.across_scenes(runs)
    assert set(across["set"]) == {ag.PAPER_SET, ag.HELDOUT_SET}
    paper = across[(across["set"] == ag.PAPER_SET) & (across["learner"] == "hcnm")
                   & (across["measure"] == "SPL")].iloc[0]
    main = runs[runs["phase"] == ""]
    spl = [main[(main["scene"] == s) & (main["learner"] == "hcnm")]["eval_spl"]
           for s in ("static", "dynamic", "mixed", "utrap")]
    assert paper["scenes"] == 4 and paper["runs"] == 40  # the transfer phases left out
    assert paper["iqm"] == ag.iqm(spl) and paper["mean"] == ag.mean(spl)
    imp = ag.improvements(runs)
    assert len(imp) == 2 * 2 * 3  # sets x measures x pairs
    row = imp[(imp["set"] == ag.PAPER_SET) & (imp["measure"] == "SPL")
              & (imp["x"] == "hcnm") & (imp["y"] == "hrlm")].iloc[0]
    hrlm = [main[(main["scene"] == s) & (main["learner"] == "hrlm")]["eval_spl"]
            for s in ("static", "dynamic", "mixed", "utrap")]
    assert row["p"] == ag.prob_improvement(spl, hrlm) and row["lo"] <= row["p"] <= row["hi"]


def test_the_smallest_detectable_differences_are_cohens():
    # Cohen (1988), Table 6.4.1: h = 0.40 needs 98 per group (two-sided 0.05, power 0.8);
    # Table 2.4.1: d = 0.50 needs 64 (63 with the normal approximation)
    up = stats.detectable_share_difference(98, 0.5)
    h = 2 * math.asin(math.sqrt(0.5 + up)) - 2 * math.asin(math.sqrt(0.5))
    assert h == pytest.approx(0.40, abs=0.002)
    assert stats.detectable_mean_difference(63, 1.0) == pytest.approx(0.50, abs=0.002)
    assert stats.detectable_mean_difference(63, 0.2) == pytest.approx(0.10, abs=0.001)
    # more seeds detect less; near a bound the nearer side (towards 1) is smaller
    assert stats.detectable_share_difference(20, 0.5) > stats.detectable_share_difference(
        100, 0.5)
    assert stats.detectable_share_difference(100, 0.9) < stats.detectable_share_difference(
        100, 0.5)
    assert math.isnan(stats.detectable_share_difference(0, 0.5))


def test_the_command_aggregates_a_csv_of_runs_and_refuses_a_bad_one_in_one_line(
        tmp_path, capsys):
    from report_runs import table_of_runs

    runs = table_of_runs(10)
    path = tmp_path / "runs.csv"
    runs.drop(columns=["config"]).to_csv(path, index=False)
    assert ag.main([str(path)]) == 0
    out = capsys.readouterr().out
    assert "## Across scenes" in out and "## How many seeds" in out
    want = ag.across_scenes(runs)
    first = want.iloc[0]
    assert (f"| paper scenes | HCNM | SPL | {first['iqm']:.2f} [{first['iqm_lo']:.2f}, "
            f"{first['iqm_hi']:.2f}]") in out
    assert "With 10 seeds per scene and learner" in out
    (tmp_path / "cols.csv").write_text("a,b\n1,2\n")
    (tmp_path / "bin.csv").write_bytes(b"scene\0learner\n")
    for bad, says in (("cols.csv", "no column scene, learner, success"),
                      ("bin.csv", "is a binary file"), ("gone.csv", "no such CSV of runs"),
                      ("", "is a directory, not a CSV of runs")):
        assert ag.main([str(tmp_path / bad)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("error: ") and says in err[0], err


def test_the_outcome_split_is_the_mean_over_scenes_and_sums_to_one():
    from report_runs import table_of_runs

    runs = table_of_runs(10)
    split = ag.outcome_split(runs).set_index(["set", "learner"])
    np.testing.assert_allclose(split[["success", "collision", "timeout"]].sum(axis=1), 1.0)
    main = runs[runs["phase"] == ""]
    per_scene = [main[(main["scene"] == s) & (main["learner"] == "cnm")]
                 ["eval_outcome_collision"].mean() for s in ("static", "dynamic", "mixed",
                                                             "utrap")]
    assert split.loc[(ag.PAPER_SET, "cnm"), "collision"] == pytest.approx(np.mean(per_scene))
    assert ag.outcome_split(runs.drop(columns="eval_outcome_timeout")).empty
