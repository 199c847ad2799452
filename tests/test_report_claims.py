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


# -- each measure's exact text on hand-built runs ------------------------------------------
# The text is the report's output: each test below builds a few runs by hand, works out
# the numbers by hand (or from a published table) and checks the words the report prints.
def hand_runs(rows: list[dict]) -> pd.DataFrame:
    """Runs shaped like load_runs' from (scene, learner, converged_round, time) rows; a
    NaN round is a run that never converged."""
    base = {"phase": "", "max_rounds": 10.0, "cooling": 0.99, "init_from": None}
    out = pd.DataFrame([{**base, **r, "run_id": f"r{i}",
                         "success": 0.0 if math.isnan(r["converged_round"]) else 1.0}
                        for i, r in enumerate(rows)])
    out.attrs["uri"] = None
    return out


def seeds(scene: str, learner: str, rounds: list[float], times: list[float] | None = None,
          **more) -> list[dict]:
    times = times if times is not None else [math.nan] * len(rounds)
    return [{"scene": scene, "learner": learner, "converged_round": r,
             "convergence_time_s": t, **more} for r, t in zip(rounds, times, strict=True)]


def claim(cid: str) -> Claim:
    return next(c for c in CLAIMS if c.id == cid)


def test_the_claims_table_is_the_papers_numbers():
    """docs/model.md §7: 3 rounds (static), 4 rounds (dynamic, lambda 0.95), 94% vs 80%,
    25 s vs HRLM's 185 s and 86.5% lower, Fig. 11's single structure slower, and the
    robotic fish; the bands are 1 round, 10 points and 25% of the paper's time."""
    got = [(c.id, c.claim, c.paper, c.scene, c.measure, c.learners, c.target, c.tolerance,
            c.paper_rates, c.runs, c.note) for c in CLAIMS]
    want = [
        ("static_rounds", "HCNM, static scene: rounds to converge", "3 rounds", "static",
         "median_rounds", ("hcnm",), 3.0, 1.0, (), "study", ""),
        ("dynamic_rounds", "HCNM with a dynamic obstacle, lambda 0.95: rounds to converge",
         "4 rounds", "dynamic", "median_rounds", ("hcnm",), 4.0, 1.0, (), "transfer", ""),
        ("success_hcnm_cnm", "success rate over 20 runs: hierarchical vs single",
         "94% vs 80% (+14 points)", "mixed", "success_difference", ("hcnm", "cnm"), 0.0,
         0.0, (0.94, 0.80), "study", ""),
        ("time_hcnm_hrlm", "convergence time: HCNM sooner than HRLM", "25 s vs 185 s",
         "utrap", "p_sooner", ("hcnm", "hrlm"), 0.5, 0.0, (), "study", ""),
        ("time_reduction", "convergence time HCNM vs HRLM: reduction", "86.5% lower",
         "utrap", "time_reduction", ("hcnm", "hrlm"), 0.865, 0.10, (), "study", ""),
        ("time_hcnm", "convergence time HCNM", "25 s", "utrap", "mean_time",
         ("hcnm", "hrlm"), 25.0, 6.25, (), "study", ""),
        ("time_hcnm_cnm", "convergence time: HCNM sooner than single CNM (Fig. 11)",
         "single structure much slower (Fig. 11)", "mixed", "p_sooner", ("hcnm", "cnm"),
         0.5, 0.0, (), "study", ""),
        ("fish_error", "robotic fish (3 m x 2 m pond): navigation error simulated < "
         "physical", "sim < physical (Fig. 18)", "fishpond", "not_measured", (), None, 0.0,
         (), "study", "needs the physical robotic fish; not part of this study"),
    ]
    assert len(got) == len(want)
    for g, w in zip(got, want, strict=True):
        if w[6] is None:  # not measured: no target
            assert math.isnan(g[6]), g
            g, w = g[:6] + g[7:], w[:6] + w[7:]
        assert g == w, g[0]
    from hcnm_lab.report.claims import TOLERANCE
    assert TOLERANCE == {"rounds": 1.0, "share": 0.10, "time_rel": 0.25}
    bare = Claim("x", "x", "x", "static", "median_rounds")  # the defaults
    assert (bare.learners, bare.tolerance, bare.paper_rates, bare.runs, bare.note) \
        == (("hcnm",), 0.0, (), "study", "")
    assert math.isnan(bare.target)


def test_median_rounds_text_basis_and_verdict():
    # four seeds all converged in round 3: every resample's median is 3
    r = evaluate(claim("static_rounds"), hand_runs(seeds("static", "hcnm", [3.0] * 4)))
    assert r.measured == "median 3 [3, 3]; 4 of 4 seeds converged"
    assert r.basis == ("median converged round over seeds (never converged = beyond "
                       "max_rounds, at least max_rounds + 1), bootstrap 95%")
    assert (r.kind, r.target, r.tolerance, r.est, r.lo, r.hi, r.n, r.note) \
        == ("near", 3.0, 1.0, 3.0, 3.0, 3.0, 4, "")
    assert r.verdict == stats.HOLDS and (r.id, r.scene, r.paper) == (
        "static_rounds", "static", "3 rounds")
    # rounds 2, never, never (max_rounds 10): the median is never (">10"); a resample
    # holding two or three 2s has median 2, chance 7/27 > 2.5%, so lo = 2 and hi = never
    r = evaluate(claim("static_rounds"),
                 hand_runs(seeds("static", "hcnm", [2.0, math.nan, math.nan])))
    assert r.measured == "median >10 [2, >10]; 1 of 3 seeds converged"
    assert (r.lo, r.hi, r.n) == (2.0, math.inf, 3) and math.isinf(r.est)
    assert r.verdict == stats.CANNOT_TELL  # [2, inf] runs over 3 +- 1


def test_censored_rounds_enter_the_verdict_as_max_rounds_plus_one():
    # five seeds never converged within 4 rounds: the interval [inf, inf] becomes [5, inf]
    g = hand_runs(seeds("static", "hcnm", [math.nan] * 5, max_rounds=4.0))
    r = evaluate(Claim("x", "x", "2 rounds", "static", "median_rounds", target=2.0,
                       tolerance=1.0), g)
    assert (r.lo, r.hi, r.n) == (5.0, math.inf, 5) and math.isinf(r.est)
    assert r.measured == "median >4 [>4, >4]; 0 of 5 seeds converged"
    assert r.verdict == stats.DOES_NOT_HOLD  # [5, inf] wholly above 2 +- 1
    # the upper edge 4 + 1 = 5 touches the band: cannot tell (5 + 1 = 6 would not)
    r = evaluate(Claim("x", "x", "4 rounds", "static", "median_rounds", target=4.0,
                       tolerance=1.0), g)
    assert r.lo == 5.0 and r.verdict == stats.CANNOT_TELL


def test_success_difference_text_and_notes():
    """9/10 vs 3/10: Wilson [0.5958, 0.9821] and [0.1078, 0.6032] (closed form, as in
    test_report_stats.py), Newcombe's published [0.1705, 0.8090] for the difference."""
    g = hand_runs(seeds("mixed", "hcnm", [2.0] * 9 + [math.nan])
                  + seeds("mixed", "cnm", [3.0] * 3 + [math.nan] * 7))
    r = evaluate(claim("success_hcnm_cnm"), g)
    assert r.measured == "90% [60, 98] vs 30% [11, 60] (Wilson); difference +60 [+17, +81]"
    assert r.basis == ("difference of success rates (HCNM - single), Newcombe 95%, over "
                       "seeds; holds if above 0")
    # the paper's 94% lies in [59.6, 98.2], its 80% above [10.8, 60.3]
    assert r.note == ("9/10 vs 3/10 seeds; paper's 94% inside the HCNM interval, 80% "
                      "outside the single-CNM interval")
    assert (r.kind, r.target, r.est, r.n) == ("above", 0.0, pytest.approx(0.6), 10)
    assert (round(r.lo, 4), round(r.hi, 4)) == (0.1705, 0.8090)
    assert r.verdict == stats.HOLDS
    # the other way round: 50% outside [59.6, 98.2], 30% inside [10.8, 60.3]; HRLM's
    # label has no space to join
    other = Claim("s", "s", "p", "mixed", "success_difference", ("hcnm", "cnm"),
                  target=0.0, paper_rates=(0.5, 0.3))
    assert evaluate(other, g).note == ("9/10 vs 3/10 seeds; paper's 50% outside the HCNM "
                                       "interval, 30% inside the single-CNM interval")
    g2 = g.assign(learner=g["learner"].replace({"cnm": "hrlm"}))
    r2 = evaluate(Claim("s", "s", "p", "mixed", "success_difference", ("hcnm", "hrlm"),
                        target=0.0, paper_rates=(0.9, 0.2)), g2)
    assert r2.basis.startswith("difference of success rates (HCNM - HRLM), ")
    assert r2.note.endswith("20% inside the HRLM interval")
    # 3/10 vs 9/10: the difference's interval lies below 0: does not hold
    r3 = evaluate(Claim("s", "s", "p", "mixed", "success_difference", ("cnm", "hcnm"),
                        target=0.0, paper_rates=(0.3, 0.9)), g)
    assert r3.measured.endswith("difference -60 [-81, -17]")
    assert r3.verdict == stats.DOES_NOT_HOLD


def test_p_sooner_text_counts_never_as_last():
    # HCNM 10, 20, 30 s against HRLM 40, 50 s and one that never converged: every HCNM
    # seed is sooner, in every resample. Three seeds' resample means: the all-10 and
    # all-30 resamples have chance 1/27 > 2.5% each, so the interval is [10, 30]; two
    # seeds': 1/4, so [40, 50]
    g = hand_runs(seeds("utrap", "hcnm", [1.0, 2.0, 3.0], [10.0, 20.0, 30.0])
                  + seeds("utrap", "hrlm", [4.0, 5.0, math.nan], [40.0, 50.0, math.nan]))
    r = evaluate(claim("time_hcnm_hrlm"), g)
    assert r.measured == ("P(HCNM sooner) 1.00 [1.00, 1.00]; mean 20 s [10, 30] (n=3) vs "
                          "45 s [40, 50] (n=2)")
    assert r.basis == ("probability a HCNM seed converges sooner than a HRLM seed (never "
                       "= last), bootstrap 95%; holds if above 0.5")
    assert (r.kind, r.target, r.est, r.lo, r.hi, r.n, r.verdict, r.note) \
        == ("above", 0.5, 1.0, 1.0, 1.0, 3, stats.HOLDS, "")
    # by hand: HCNM 10, 60 against 50, 70 and never: 10 is sooner than all three, 60
    # than 70 and never -> 5/6; dropping the never-converged seed instead would give 3/4
    g = hand_runs(seeds("mixed", "hcnm", [1.0, 6.0], [10.0, 60.0])
                  + seeds("mixed", "cnm", [5.0, 7.0, math.nan], [50.0, 70.0, math.nan]))
    r = evaluate(claim("time_hcnm_cnm"), g)
    assert r.est == pytest.approx(5 / 6) and r.n == 2
    assert r.measured.startswith("P(HCNM sooner) 0.83 [")
    assert r.measured.endswith("; mean 35 s [10, 60] (n=2) vs 60 s [50, 70] (n=2)")
    assert "than a single-CNM seed (never = last)" in r.basis
    # never counts as last on the first learner's side too: HCNM 10 and never against
    # 20 and never: (10<20) 1, (10<never) 1, (never vs 20) 0, never ties never 1/2 -> 5/8
    g = hand_runs(seeds("utrap", "hcnm", [1.0, math.nan], [10.0, math.nan])
                  + seeds("utrap", "hrlm", [2.0, math.nan], [20.0, math.nan]))
    assert evaluate(claim("time_hcnm_hrlm"), g).est == 0.625
    # every pair ties (7 s each): P(sooner) is 1/2 in every resample, and [0.5, 0.5] is
    # not above the claim's one half
    g = hand_runs(seeds("utrap", "hcnm", [1.0] * 2, [7.0] * 2)
                  + seeds("utrap", "hrlm", [1.0] * 2, [7.0] * 2))
    r = evaluate(claim("time_hcnm_hrlm"), g)
    assert (r.est, r.lo, r.hi, r.verdict) == (0.5, 0.5, 0.5, stats.DOES_NOT_HOLD)


def test_time_reduction_text_and_undefined():
    # HCNM 25 s (three seeds), HRLM 100 s (two, and one never): 1 - 25/100 = 75% in every
    # resample; 75% lies below 86.5% - 10 points: does not hold
    g = hand_runs(seeds("utrap", "hcnm", [1.0] * 3, [25.0] * 3)
                  + seeds("utrap", "hrlm", [4.0, 4.0, math.nan], [100.0, 100.0, math.nan]))
    r = evaluate(claim("time_reduction"), g)
    assert r.measured == "75% [75%, 75%]"
    assert r.basis == ("1 - mean(HCNM) / mean(HRLM) over converged seeds (n=3 vs 2), "
                       "bootstrap 95%; band +-10%")
    assert (r.kind, r.target, r.tolerance, r.est, r.lo, r.hi, r.n) \
        == ("near", 0.865, 0.10, 0.75, 0.75, 0.75, 2)
    assert r.verdict == stats.DOES_NOT_HOLD and r.note == ""
    never_a = hand_runs(seeds("utrap", "hcnm", [math.nan] * 2, [math.nan] * 2)
                        + seeds("utrap", "hrlm", [4.0, 4.0], [100.0, 100.0]))
    r = evaluate(claim("time_reduction"), never_a)
    assert r.measured == "undefined: HCNM never converged" and r.verdict == stats.CANNOT_TELL
    assert "(n=0 vs 2)" in r.basis
    never_b = hand_runs(seeds("utrap", "hcnm", [1.0] * 2, [25.0] * 2)
                        + seeds("utrap", "hrlm", [math.nan] * 2, [math.nan] * 2))
    assert evaluate(claim("time_reduction"), never_b).measured \
        == "undefined: HRLM never converged"
    # one converged HCNM seed: 1 - 25/100 = 75%, but no interval over seeds (it used to
    # say "HRLM never converged", though both had converged)
    one = hand_runs(seeds("utrap", "hcnm", [1.0, math.nan], [25.0, math.nan])
                    + seeds("utrap", "hrlm", [4.0, 4.0], [100.0, 100.0]))
    r = evaluate(claim("time_reduction"), one)
    assert r.measured == "75%, no interval: HCNM converged in one seed only"
    assert r.verdict == stats.CANNOT_TELL and "(n=1 vs 2)" in r.basis
    other = hand_runs(seeds("utrap", "hcnm", [1.0, 1.0], [25.0, 25.0])
                      + seeds("utrap", "hrlm", [4.0, math.nan], [100.0, math.nan]))
    assert evaluate(claim("time_reduction"), other).measured == \
        "75%, no interval: HRLM converged in one seed only"


def test_a_mean_time_of_one_converged_seed_is_its_time_alone():
    """(It said "none converged".)"""
    from hcnm_lab.report.format import fmt_time

    one = hand_runs(seeds("utrap", "hrlm", [4.0, math.nan], [50.0, math.nan]))
    assert fmt_time(one) == "50 s (n=1)"
    assert fmt_time(hand_runs(seeds("utrap", "hrlm", [math.nan], [math.nan]))) == \
        "none converged"
    assert fmt_time(hand_runs(seeds("utrap", "hrlm", [4.0] * 2, [50.0] * 2))) == \
        "50 s [50, 50] (n=2)"


def test_mean_time_text_and_the_shortest_path_note(monkeypatch):
    import hcnm_lab.planning
    import hcnm_lab.report.runs

    g = hand_runs(seeds("utrap", "hcnm", [1.0] * 3, [15.0] * 3)
                  + seeds("utrap", "hrlm", [2.0] * 2, [90.0] * 2))
    docs = ("docs/model.md §6 counts simulated time from the start of round 1 to the end "
            "of the converged round")
    seen = {}

    def no_store(rid, uri=None):
        raise RuntimeError("no store")

    monkeypatch.setattr(hcnm_lab.report.runs, "run_config", no_store)
    r = evaluate(claim("time_hcnm"), g)
    assert r.measured == "15 s [15, 15] (n=3)"
    assert r.basis == "mean over converged seeds, bootstrap 95%; band +-25%"
    assert r.note == docs  # no config to read: no shortest path
    assert (r.kind, r.target, r.tolerance, r.est, r.lo, r.hi, r.n) \
        == ("near", 25.0, 6.25, 15.0, 15.0, 15.0, 3)
    assert r.verdict == stats.DOES_NOT_HOLD  # [15, 15] below 25 - 6.25

    def config(rid, uri=None):
        seen["config"] = (rid, uri)
        return seen.get("cfg", {})

    def scene(rid, uri=None, cfg=None):
        seen["scene"] = (rid, uri, cfg)
        return "the scene"

    def length(sc, inflate):
        seen["length"] = (sc, inflate)
        return 10.0

    monkeypatch.setattr(hcnm_lab.report.runs, "run_config", config)
    monkeypatch.setattr(hcnm_lab.report.runs, "run_scene", scene)
    monkeypatch.setattr(hcnm_lab.planning, "shortest_path_length", length)
    g.attrs["uri"] = "file:/store"
    # no robot logged: radius 0.25 + d_s 0.1 inflate; 10 m at 0.2 m/s is 50 s
    assert evaluate(claim("time_hcnm"), g).note == (
        docs + "; the shortest path alone takes 50 s at the robot's speed")
    assert seen["config"] == ("r0", "file:/store")  # the first HCNM run, the runs' store
    assert seen["scene"] == ("r0", "file:/store", {}) and seen["length"] == ("the scene", pytest.approx(0.35))
    seen["cfg"] = {"robot": {"radius": 0.5, "d_s": 0.25, "speed": 0.4}}
    assert evaluate(claim("time_hcnm"), g).note.endswith(
        "; the shortest path alone takes 25 s at the robot's speed")  # 10 m / 0.4 m/s
    assert seen["length"][1] == pytest.approx(0.75)
    seen["cfg"] = {"robot": None}
    assert evaluate(claim("time_hcnm"), g).note.endswith("alone takes 50 s at the robot's speed")


def test_the_transfer_claims_note_says_which_runs_and_lambda():
    transfer = ("transfer runs: trained in the static scene, then the dynamic obstacle "
                "added (rounds counted from the start of that phase); cooling lambda "
                "logged: ")
    rows = seeds("dynamic", "hcnm", [4.0] * 3, phase="both/dynamic", cooling=0.95)
    r = evaluate(claim("dynamic_rounds"), hand_runs(rows))
    assert r.note == transfer + "0.95"
    assert r.measured == "median 4 [4, 4]; 3 of 3 seeds converged" and r.n == 3
    assert r.verdict == stats.HOLDS and r.target == 4.0
    mixed = rows + seeds("dynamic", "hcnm", [4.0], phase="both/dynamic", cooling=0.9)
    assert evaluate(claim("dynamic_rounds"), hand_runs(mixed)).note \
        == transfer + "0.9/0.95 (the paper's is 0.95)"
    unknown = seeds("dynamic", "hcnm", [4.0] * 2, phase="both/dynamic", cooling=math.nan)
    assert evaluate(claim("dynamic_rounds"), hand_runs(unknown)).note \
        == transfer + "unknown"
    scratch = seeds("dynamic", "hcnm", [5.0] * 2, cooling=0.99)
    assert evaluate(claim("dynamic_rounds"), hand_runs(scratch)).note == (
        "dynamic scene from scratch (no transfer runs here: the paper first trains in the "
        "static scene); cooling lambda logged: 0.99 (the paper's is 0.95)")


def test_a_claim_without_runs_or_measure_has_no_target_and_says_so():
    g = hand_runs(seeds("static", "hcnm", [3.0] * 2))
    r = evaluate(claim("success_hcnm_cnm"), g)
    assert r.measured == "no runs of HCNM and single CNM in mixed"
    assert (r.basis, r.kind, r.tolerance, r.n, r.verdict, r.note) \
        == ("", "none", 0.0, 0, stats.CANNOT_TELL, "not measured in this experiment")
    assert math.isnan(r.target) and math.isnan(r.est) and math.isnan(r.lo)
    # one learner's runs are there, the other's are not: still not measured
    one = hand_runs(seeds("mixed", "hcnm", [2.0] * 3))
    r = evaluate(claim("success_hcnm_cnm"), one)
    assert r.measured == "no runs of HCNM and single CNM in mixed" and r.kind == "none"
    r = evaluate(claim("time_reduction"), g)  # a band, dropped with the measurement
    assert (r.tolerance, r.kind) == (0.0, "none") and math.isnan(r.target)
    assert r.measured == "no runs of HCNM and HRLM in utrap"
    # a claim's own note follows the measurement's
    mine = Claim("m", "m", "p", "utrap", "mean_time", target=25.0, tolerance=5.0,
                 note="my note")
    assert evaluate(mine, g).note == "not measured in this experiment; my note"
    fish = evaluate(claim("fish_error"), g)
    assert (fish.measured, fish.basis, fish.kind, fish.verdict, fish.n) \
        == ("not measured", "", "none", stats.CANNOT_TELL, 0)
    assert fish.note == "needs the physical robotic fish; not part of this study"
    assert math.isnan(fish.target) and fish.tolerance == 0.0


def test_claims_evaluates_the_papers_table_by_default_and_frames_every_field():
    g = hand_runs(seeds("static", "hcnm", [3.0] * 2))
    assert [r.id for r in claims(g)] == [c.id for c in CLAIMS]
    mine = [Claim("a", "a", "p", "static", "median_rounds", target=3.0, tolerance=1.0)]
    res = claims(g, mine)
    assert [r.id for r in res] == ["a"] and res[0].verdict == stats.HOLDS
    f = claims_frame(res)
    assert list(f.columns) == ["id", "claim", "paper", "scene", "measured", "basis", "kind",
                               "target", "tolerance", "est", "lo", "hi", "n", "verdict",
                               "note"]
    assert f.iloc[0]["measured"] == "median 3 [3, 3]; 2 of 2 seeds converged"
