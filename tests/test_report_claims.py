"""The paper's claims, the summary and the comparisons on a small in-memory table of runs
(tests/report_runs.py, shaped like what report/runs.py reads from MLflow): no store, no
simulation, so a broken statistic or claim names itself in a second."""

from __future__ import annotations

import math

import pandas as pd
import pytest
from report_runs import table_of_runs

from hcnm_lab.report import stats
from hcnm_lab.report.claims import CLAIMS, MEASURES, Claim, claims, claims_frame, evaluate
from hcnm_lab.report.markdown import claims_markdown
from hcnm_lab.report.report import analyse, report_markdown
from hcnm_lab.report.tables import comparisons, summarize

VERDICTS = {stats.HOLDS, stats.DOES_NOT_HOLD, stats.CANNOT_TELL}


@pytest.fixture(scope="module")
def runs() -> pd.DataFrame:
    return table_of_runs()


#: The verdict each claim must get on the table of tests/report_runs.py, worked out by
#: hand from its interval (printed beside it) and the claim's rule, not by the verdict
#: functions under test.
EXPECTED = {
    "static_rounds": stats.HOLDS,           # [2.0, 3.5] inside 3 +- 1
    "dynamic_rounds": stats.CANNOT_TELL,    # [2.5, inf] runs over the edge of 4 +- 1
    "success_hcnm_cnm": stats.HOLDS,        # [0.038, 0.687] all above 0
    "time_hcnm_hrlm": stats.HOLDS,          # P(sooner) [0.76, 1.0] all above 0.5
    "time_reduction": stats.HOLDS,          # [0.835, 0.910] inside 0.865 +- 0.1
    "time_hcnm": stats.CANNOT_TELL,         # [18.4, 32.6] over both edges of 25 +- 6.25
    "time_hcnm_cnm": stats.HOLDS,           # P(sooner) [1, 1]
    "fish_error": stats.CANNOT_TELL,        # not measured
}


def test_every_claim_is_data_with_a_known_measure():
    assert len({c.id for c in CLAIMS}) == len(CLAIMS)
    for c in CLAIMS:
        assert c.measure in MEASURES, c.id
        assert c.paper and c.claim and c.scene, c.id


def test_every_claim_is_measured_and_its_verdict_follows_its_interval(runs):
    results = claims(runs)
    assert [r.id for r in results] == [c.id for c in CLAIMS]
    assert {r.id: r.verdict for r in results} == EXPECTED
    for r in results:
        assert r.verdict in VERDICTS, r
        if r.kind != "none":
            assert r.lo <= r.est <= r.hi or math.isinf(r.hi), r
    by = {r.id: r for r in results}
    # the table is made so that these hold: HCNM converges in about 3 rounds in the
    # static scene, and far sooner than HRLM in the U-trap
    assert by["static_rounds"].verdict == stats.HOLDS
    assert by["time_hcnm_hrlm"].verdict == stats.HOLDS
    # what the report prints, worked out by hand from the table: HCNM's static rounds
    # 2, 2, 2, 2, 3, 3, 3, 3, 4, 4 (all ten converged); mixed, HCNM 10 of 10 against the
    # single CNM's 6 of 10, whose Wilson intervals are [72, 100] and [31, 83]
    assert by["static_rounds"].measured == "median 3 [2, 3.5]; 10 of 10 seeds converged"
    assert by["success_hcnm_cnm"].measured.startswith(
        "100% [72, 100] vs 60% [31, 83] (Wilson); difference +40")
    assert by["dynamic_rounds"].note.startswith("transfer runs")
    assert "cooling lambda logged: 0.95" in by["dynamic_rounds"].note
    assert "paper's 94%" in by["success_hcnm_cnm"].note
    assert by["fish_error"].measured == "not measured"
    assert list(claims_frame(results)["id"]) == [c.id for c in CLAIMS]


def test_a_claim_whose_runs_are_missing_is_not_measured(runs):
    part = runs[~runs["scene"].isin(["mixed", "utrap"])]
    part.attrs = dict(runs.attrs)
    for r in claims(part):
        if r.scene in ("mixed", "utrap"):
            assert r.verdict == stats.CANNOT_TELL and r.kind == "none", r
            assert r.measured.startswith("no runs of HCNM and "), r
            assert r.note == "not measured in this experiment"
    scratch = part[part["phase"] == ""]  # no transfer runs: the dynamic scene from scratch
    scratch.attrs = dict(runs.attrs)
    dyn = evaluate(next(c for c in CLAIMS if c.id == "dynamic_rounds"), scratch)
    assert dyn.note.startswith("dynamic scene from scratch") and "0.99" in dyn.note
    assert "(the paper's is 0.95)" in dyn.note


def test_a_new_claim_is_a_few_lines_of_data(runs):
    mine = Claim("cnm_static_rounds", "single CNM, static scene: rounds to converge",
                 "5 rounds", "static", "median_rounds", ("cnm",), target=5.0, tolerance=1.0)
    r = evaluate(mine, runs)
    assert r.measured.startswith("median ") and r.kind == "near"
    assert r.verdict == stats.CANNOT_TELL  # by hand: [5.5, inf] runs over 5 +- 1
    assert r.n == ((runs["scene"] == "static") & (runs["learner"] == "cnm")
                   & (runs["phase"] == "")).sum()  # the single CNM's seeds
    other = Claim("success_hcnm_hrlm", "success: HCNM vs HRLM", "more", "mixed",
                  "success_difference", ("hcnm", "hrlm"), target=0.0, paper_rates=(0.9, 0.5))
    r = evaluate(other, runs)
    assert r.kind == "above" and "HRLM interval" in r.note
    assert r.verdict == stats.HOLDS  # by hand: [0.289, 0.892] all above 0
    assert claims_markdown([r]).count("success: HCNM vs HRLM") == 1


def test_censored_rounds_do_not_overreach():
    """'Never converged within max_rounds' means 'at least max_rounds + 1': with
    max_rounds = 4 it cannot refute the paper's 4 +- 1 rounds; with 10 it can."""
    def claim(max_rounds: int):
        g = pd.DataFrame({"scene": "static", "learner": "hcnm", "phase": "",
                          "converged_round": [math.nan] * 5, "success": [0.0] * 5,
                          "max_rounds": [max_rounds] * 5})
        return evaluate(Claim("x", "x", "4 rounds", "static", "median_rounds", target=4.0,
                              tolerance=1.0), g)

    assert claim(4).verdict == stats.CANNOT_TELL and claim(4).lo == 5
    assert claim(10).verdict == stats.DOES_NOT_HOLD


def test_summary_counts_and_intervals(runs):
    study = runs[runs["phase"] == ""]
    s = summarize(study).set_index(["scene", "learner"])
    assert len(s) == study.groupby(["scene", "learner"]).ngroups
    for (scene, learner), row in s.iterrows():
        g = study[(study["scene"] == scene) & (study["learner"] == learner)]
        assert row["runs"] == len(g) and row["successes"] == int(g["success"].sum())
        conv = g["convergence_time_s"].dropna()
        assert row["converged_n"] == len(conv)
        if len(conv):
            assert row["convergence_time_mean"] == pytest.approx(conv.mean())
        for est, lo, hi in (("success_rate", "success_lo", "success_hi"),
                            ("convergence_time_mean", "convergence_time_lo",
                             "convergence_time_hi"),
                            ("converged_round_median", "converged_round_q25",
                             "converged_round_q75")):
            if not any(math.isnan(row[k]) for k in (est, lo, hi)):
                assert row[lo] <= row[est] + 1e-12 and row[est] <= row[hi] + 1e-12


def test_comparisons_verdicts_follow_their_intervals(runs):
    comp = comparisons(runs)
    assert len(comp) == 5 * 2  # HCNM against two baselines in five scenes
    for _, r in comp.iterrows():
        for q in ("success_diff", "p_fewer_rounds", "p_sooner", "time_diff"):
            if not math.isnan(r[q]):
                assert r[f"{q}_lo"] <= r[q] + 1e-12 <= r[f"{q}_hi"] + 2e-12, q
    # by hand: "more successful" holds where the difference's interval is all above 0
    # (dynamic, mixed, and clutter against HRLM: lo 0.201, 0.384, 0.038, 0.289, 0.066),
    # and cannot tell where it straddles 0; "converges sooner" holds everywhere, every
    # P(sooner) interval lying above 0.5 (lowest lo: 0.650)
    holds = {("dynamic", "cnm"), ("dynamic", "hrlm"), ("mixed", "cnm"), ("mixed", "hrlm"),
             ("heldout_clutter", "hrlm")}
    for _, r in comp.iterrows():
        want = stats.HOLDS if (r["scene"], r["versus"]) in holds else stats.CANNOT_TELL
        assert r["more_successful"] == want, (r["scene"], r["versus"])
        assert r["converges_sooner"] == stats.HOLDS, (r["scene"], r["versus"])


def test_the_markdown_report_shows_every_claim_and_table(runs):
    a = analyse(runs)
    md = report_markdown(a)
    for c in a.claims:
        assert f"| {c.claim} | {c.scene} | {c.paper} |" in md
    for heading in ("## The paper's claims", "## Per scene and learner",
                    "## HCNM against the baselines", "## Transfer, controlled",
                    "## Held-out scenes"):
        assert heading in md
